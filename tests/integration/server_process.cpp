#include "server_process.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "spawn_child.hpp"

namespace quell::testing {

std::string read_text(const fs::path& path) {
  std::ifstream file(path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

TempDir::TempDir() {
  static std::atomic<int> counter{0};
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  path_ =
      fs::path(::testing::TempDir()) / ("quell_it_" + std::string(info ? info->name() : "x") + "_" +
                                        std::to_string(getpid()) + "_" + std::to_string(counter++));
  fs::remove_all(path_);
  fs::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ignored;
  fs::remove_all(path_, ignored);
}

ServerProcess::ServerProcess(const fs::path& data, std::vector<std::string> args) {
  log_path_ = data.parent_path() / (data.filename().string() + ".log");
  int out_pipe[2];
  if (pipe2(out_pipe, O_CLOEXEC) != 0) {
    ADD_FAILURE() << "pipe failed";
    return;
  }
  // QUELL_TEST_SERVER runs the tests against another build's quell (e.g. a sanitized one).
  const char* other = std::getenv("QUELL_TEST_SERVER");
  const std::string program = other != nullptr && *other != '\0' ? other : QUELL_CLI_PATH;
  std::vector<std::string> words{program,  "serve",       "--listen",  "127.0.0.1:0",
                                 "--data", data.string(), "--workers", "1"};
  // An empty web root unless the test gives one: the placeholder page.
  bool has_web_root = false;
  for (const auto& arg : args) has_web_root |= arg == "--web-root";
  if (!has_web_root) {
    words.push_back("--web-root");
    words.push_back((data.parent_path() / "no-web-root").string());
  }
  words.insert(words.end(), args.begin(), args.end());
  pid_ = spawn_child(words, {.path = "/dev/null", .flags = O_RDONLY}, {.fd = out_pipe[1]},
                     {.path = log_path_.string(), .flags = O_WRONLY | O_CREAT | O_APPEND});
  close(out_pipe[1]);
  if (pid_ < 0) {
    ADD_FAILURE() << "cannot start " << program;
    close(out_pipe[0]);
    return;
  }
  // The first line says where it listens: "quell: listening on http(s)://127.0.0.1:PORT".
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (banner_.find('\n') == std::string::npos && std::chrono::steady_clock::now() < deadline) {
    pollfd fd{out_pipe[0], POLLIN, 0};
    if (poll(&fd, 1, 200) <= 0) continue;
    char chunk[256];
    const ssize_t got = read(out_pipe[0], chunk, sizeof chunk);
    if (got <= 0) break;  // exited
    banner_.append(chunk, static_cast<std::size_t>(got));
  }
  close(out_pipe[0]);
  for (const std::string marker :
       {"listening on http://127.0.0.1:", "listening on https://127.0.0.1:"}) {  // --tls-cert
    const std::size_t at = banner_.find(marker);
    if (at != std::string::npos)
      port_ = static_cast<std::uint16_t>(std::stoi(banner_.substr(at + marker.size())));
  }
}

ServerProcess::~ServerProcess() {
  if (pid_ > 0) stop(SIGKILL);
  // A failed test shows what the server said: a sanitizer report or an error of the server
  // is otherwise lost with the temp directory.
  if (::testing::Test::HasFailure()) {
    const std::string text = log();
    constexpr std::size_t kTail = 16000;
    if (!text.empty()) {
      std::cout << "-- quell serve's standard error" << (text.size() > kTail ? " (its end)" : "")
                << ":\n"
                << text.substr(text.size() > kTail ? text.size() - kTail : 0) << "-- end\n";
    }
  }
}

std::optional<int> ServerProcess::stop(int signal, std::chrono::milliseconds timeout) {
  if (pid_ <= 0) return std::nullopt;
  kill(pid_, signal);
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    int status = 0;
    const pid_t done = waitpid(pid_, &status, WNOHANG);
    if (done == pid_) {
      pid_ = -1;
      if (WIFEXITED(status)) return WEXITSTATUS(status);
      return 128 + WTERMSIG(status);
    }
    if (std::chrono::steady_clock::now() > deadline) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

std::string ServerProcess::log() const {
  return read_text(log_path_);
}

client::Response ServerProcess::request(const std::string& method, const std::string& target,
                                        const std::string& body,
                                        const client::Headers& headers) const {
  return client::request("127.0.0.1", port_, method, target, body, headers);
}

client::Response ServerProcess::get(const std::string& target,
                                    const client::Headers& headers) const {
  return request("GET", target, {}, headers);
}

client::Response ServerProcess::post(const std::string& target, const std::string& body,
                                     const client::Headers& headers) const {
  return request("POST", target, body, headers);
}

client::Response ServerProcess::del(const std::string& target,
                                    const client::Headers& headers) const {
  return request("DELETE", target, {}, headers);
}

nlohmann::json ServerProcess::wait_for_job(const std::string& id,
                                           std::chrono::milliseconds timeout) const {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  nlohmann::json view;
  while (std::chrono::steady_clock::now() < deadline) {
    const client::Response response = get("/api/v1/jobs/" + id);
    if (response.status != 200) return nlohmann::json{{"http_status", response.status}};
    view = nlohmann::json::parse(response.body);
    const std::string status = view.value("status", "");
    if (status == "succeeded" || status == "failed" || status == "cancelled") return view;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return view;
}

nlohmann::json tiny_job() {
  return nlohmann::json::parse(read_text(kServerData / "tiny_valid_job.json"));
}

}  // namespace quell::testing
