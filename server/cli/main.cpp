// quell: the command-line front end of the compensation service (contract C4).
#include <iostream>
#include <string>
#include <vector>

#include "heap_tuning.hpp"
#include "run.hpp"

int main(int argc, char** argv) {
  quell::cli::tune_heap_for_short_run();
  std::ios::sync_with_stdio(false);
  const std::vector<std::string> args(argv + (argc > 0 ? 1 : 0), argv + argc);
  return quell::cli::run(args, std::cin, std::cout, std::cerr);
}
