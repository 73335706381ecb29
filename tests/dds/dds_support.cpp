#include "dds_support.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <thread>

extern char** environ;

namespace quell::testing {

ProgramRun run_program(const std::string& program, const std::vector<std::string>& args,
                       std::chrono::seconds timeout) {
  const TempDir dir;
  const std::string out_path = (dir.path() / "out").string();
  const std::string err_path = (dir.path() / "err").string();
  std::vector<std::string> words{program};
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& word : words) argv.push_back(word.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  posix_spawn_file_actions_addopen(&actions, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  pid_t pid = -1;
  const int spawned =
      posix_spawn(&pid, program.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ProgramRun run;
  if (spawned != 0) {
    run.err = "cannot start " + program;
    return run;
  }
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  int status = 0;
  while (waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      kill(pid, SIGTERM);
      waitpid(pid, &status, 0);
      run.out = read_text(out_path);
      run.err = read_text(err_path) + "\n(killed after the timeout)";
      return run;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  run.out = read_text(out_path);
  run.err = read_text(err_path);
  return run;
}

dds::DdsConfig controller_config(int domain) {
  return {.domain = domain, .qos_file = QUELL_QOS_FILE, .name = "quell-test-controller"};
}

std::vector<std::string> dds_serve_args(int domain, std::vector<std::string> args) {
  std::vector<std::string> all{"--dds-domain", std::to_string(domain), "--dds-qos",
                               QUELL_QOS_FILE};
  all.insert(all.end(), args.begin(), args.end());
  return all;
}

nlohmann::json load_job(const std::string& name) {
  return nlohmann::json::parse(read_text(kSharedTestData / name));
}

std::vector<double> doubles(const nlohmann::json& array) {
  return array.get<std::vector<double>>();
}

std::vector<std::string> shm_entries() {
  std::vector<std::string> entries;
  std::error_code error;
  for (const auto& entry : fs::directory_iterator("/dev/shm", error)) {
    const std::string name = entry.path().filename().string();
    if (name.find("fastrtps") != std::string::npos) entries.push_back(name);
  }
  return entries;
}

}  // namespace quell::testing
