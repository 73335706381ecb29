#include "run_program.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "spawn_child.hpp"

namespace quell::testing {

namespace {

std::string take_file(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  file.close();
  std::error_code ignored;
  std::filesystem::remove(path, ignored);
  return text.str();
}

}  // namespace

ProgramRun run_program(const std::string& program, const std::vector<std::string>& args,
                       const std::string& stdin_path, std::chrono::seconds timeout) {
  static std::atomic<int> counter{0};
  const std::string stem =
      (std::filesystem::path(::testing::TempDir()) /
       ("quell_run_" + std::to_string(getpid()) + "_" + std::to_string(counter++)))
          .string();
  const std::string out_path = stem + ".out";
  const std::string err_path = stem + ".err";
  std::vector<std::string> argv{program};
  argv.insert(argv.end(), args.begin(), args.end());
  const pid_t pid = spawn_child(argv, {.path = stdin_path, .flags = O_RDONLY},
                                {.path = out_path, .flags = O_WRONLY | O_CREAT | O_TRUNC},
                                {.path = err_path, .flags = O_WRONLY | O_CREAT | O_TRUNC});
  ProgramRun run;
  if (pid < 0) {
    run.err = "cannot start " + program;
    return run;
  }
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  int status = 0;
  bool killed = false;
  while (waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      kill(pid, SIGTERM);
      waitpid(pid, &status, 0);
      killed = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  run.out = take_file(out_path);
  run.err = take_file(err_path);
  if (killed) run.err += "\n(killed after " + std::to_string(timeout.count()) + " s)";
  return run;
}

}  // namespace quell::testing
