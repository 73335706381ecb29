// Starts a program as a child process that dies with the test process: a test binary that
// crashes or is killed by ctest's timeout must not leave `quell serve` children behind, still
// holding ports, DDS domains and /dev/shm segments for the next run.
#pragma once

#include <sys/types.h>

#include <string>
#include <vector>

namespace quell::testing {

/// Where one of the child's standard streams goes: a file opened with `flags` (mode 0644),
/// or, when `fd` >= 0, a descriptor of this process.
struct ChildStream {
  std::string path;
  int flags = 0;
  int fd = -1;
};

/// Forks and executes `argv[0]` (a path) with `argv`, this process's environment and the three
/// streams. The child gets SIGTERM when the thread that started it dies (PR_SET_PDEATHSIG):
/// start children from the test's own thread, not from a short-lived helper thread.
/// Returns the child's pid, or -1 when fork failed; a failed open or exec makes the child
/// exit with 127 (after "spawn_child: cannot execute PATH" on `err` when exec failed).
pid_t spawn_child(const std::vector<std::string>& argv, const ChildStream& in,
                  const ChildStream& out, const ChildStream& err);

}  // namespace quell::testing
