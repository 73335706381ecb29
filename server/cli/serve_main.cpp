// quell-serve: the REST (C5) and DDS (C6) service; `quell serve ARGS` runs `quell-serve ARGS`.
#include <iostream>
#include <string>
#include <vector>

#include "serve_command.hpp"

int main(int argc, char** argv) {
  std::ios::sync_with_stdio(false);
  const std::vector<std::string> args(argv + (argc > 0 ? 1 : 0), argv + argc);
  return quell::cli::run_serve(args, std::cout, std::cerr);
}
