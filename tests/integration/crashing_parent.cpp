// A test process that crashes while its server runs: starts `quell serve` (ServerProcess, as
// every integration test does) on the data directory argv[1], prints "<server pid> <port>",
// and kills itself with SIGKILL (no destructor runs, as with a crash or ctest's timeout).
// harness_test.cpp checks that the server does not outlive it.
#include <signal.h>

#include <cstdio>

#include "server_process.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: quell_crashing_parent DATA_DIR\n");
    return 2;
  }
  quell::testing::ServerProcess server(argv[1]);
  if (!server.started()) {
    std::fprintf(stderr, "server did not start: %s\n", server.banner().c_str());
    return 1;
  }
  std::printf("%d %d\n", static_cast<int>(server.pid()), static_cast<int>(server.port()));
  std::fflush(stdout);
  raise(SIGKILL);
  return 1;
}
