// quell-serve: the REST (C5) and DDS (C6) service; `quell serve ARGS` runs `quell-serve ARGS`.
#include <malloc.h>

#include <iostream>
#include <string>
#include <vector>

#include "serve_command.hpp"

int main(int argc, char** argv) {
  // Solves allocate and free large Eigen matrices; glibc's defaults return them to the kernel
  // (munmap, heap trim) every time, and the page faults of getting them back dominated a
  // 400-point FRF fit on a loaded machine (65-90 ms instead of 3 ms). Up to 64 MB stay cached.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 64 << 20);
  std::ios::sync_with_stdio(false);
  const std::vector<std::string> args(argv + (argc > 0 ? 1 : 0), argv + argc);
  return quell::cli::run_serve(args, std::cout, std::cerr);
}
