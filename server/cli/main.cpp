// quell: the command-line front end of the compensation service (contract C4).
#include <malloc.h>

#include <iostream>
#include <string>
#include <vector>

#include "run.hpp"

int main(int argc, char** argv) {
  // A run is short: keep freed memory in the heap instead of returning it to the kernel at
  // every free of a large Eigen matrix (glibc's defaults mmap blocks >= 128 kB and trim the heap
  // top; on the seed job that meant thousands of brk/mmap calls and their page faults).
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  std::ios::sync_with_stdio(false);
  const std::vector<std::string> args(argv + (argc > 0 ? 1 : 0), argv + argc);
  return quell::cli::run(args, std::cin, std::cout, std::cerr);
}
