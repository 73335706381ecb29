#include "spawn_child.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <unistd.h>

extern char** environ;

namespace quell::testing {

namespace {

// Between fork and exec only async-signal-safe calls (open, dup2, close, write, _exit): the
// test process has other threads, whose locks a forked child must not touch.
void redirect(const ChildStream& stream, int target) {
  int fd = stream.fd;
  if (fd < 0) {
    fd = open(stream.path.c_str(), stream.flags, 0644);
    if (fd < 0) _exit(127);
  }
  if (fd != target) {
    if (dup2(fd, target) < 0) _exit(127);
    if (stream.fd < 0) close(fd);
  }
}

}  // namespace

pid_t spawn_child(const std::vector<std::string>& argv, const ChildStream& in,
                  const ChildStream& out, const ChildStream& err) {
  std::vector<char*> words;
  for (const std::string& word : argv) words.push_back(const_cast<char*>(word.c_str()));
  words.push_back(nullptr);
  const std::string failure = "spawn_child: cannot execute " + argv.at(0) + "\n";
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid != 0) return pid;  // the parent (or -1)
  // The child. If the parent died before prctl took effect, no signal will come: the parent
  // is then no longer ours (getppid changed), so give up now.
  if (prctl(PR_SET_PDEATHSIG, SIGTERM) != 0 || getppid() != parent) _exit(127);
  redirect(in, 0);
  redirect(out, 1);
  redirect(err, 2);
  execve(words[0], words.data(), environ);
  if (write(2, failure.data(), failure.size()) < 0) _exit(127);
  _exit(127);
}

}  // namespace quell::testing
