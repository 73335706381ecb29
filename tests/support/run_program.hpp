// Runs a program as a child process, the way a user would: exit code, standard output and
// standard error (for tests of the quell and quell-controller programs).
#pragma once

#include <chrono>
#include <string>
#include <vector>

namespace quell::testing {

struct ProgramRun {
  int exit_code = -1;  ///< 128 + signal when killed by one; -1 when it could not start
  std::string out;
  std::string err;
};

/// `program args...` with standard input from `stdin_path`; killed (SIGTERM) after `timeout`.
ProgramRun run_program(const std::string& program, const std::vector<std::string>& args,
                       const std::string& stdin_path = "/dev/null",
                       std::chrono::seconds timeout = std::chrono::seconds(120));

}  // namespace quell::testing
