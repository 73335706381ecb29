// Issue 18: a large result is streamed from its file, not held in memory per reader. Before,
// six slow readers of a 158 MB result pinned 940 MB of the server (each reader's response was
// built whole in memory); here six readers that stop reading cost less than two copies.
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <fstream>
#include <iostream>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server_process.hpp"

namespace quell::testing {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

// VmRSS of `pid` in bytes (/proc/<pid>/status, "VmRSS:  1234 kB").
std::uint64_t rss_bytes(pid_t pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stoull(line.substr(6)) * 1024;
  }
  return 0;
}

// A reader that asks for `target` and then reads only its first bytes: with a small receive
// buffer the server's writes stall, as for a client on a slow link.
class SlowReader {
 public:
  SlowReader(std::uint16_t port, const std::string& target) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    const int small = 4096;
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(port);
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0;
    const std::string request = "GET " + target + " HTTP/1.1\r\nHost: q\r\n\r\n";
    connected_ = connected_ && ::send(fd_, request.data(), request.size(), 0) ==
                                   static_cast<ssize_t>(request.size());
    char first[1024];
    connected_ = connected_ && ::recv(fd_, first, sizeof first, 0) > 0;
  }
  ~SlowReader() { ::close(fd_); }
  SlowReader(const SlowReader&) = delete;
  SlowReader& operator=(const SlowReader&) = delete;
  bool ok() const { return connected_; }

 private:
  int fd_ = -1;
  bool connected_ = false;
};

TEST(ResultStreamingTest, SlowReadersOfALargeResultDoNotPinIt) {
  TempDir dir;
  ServerProcess server(dir.path() / "data");
  ASSERT_TRUE(server.started());
  // The tiny job held at its end for 400,000 samples: a result of some 30 MB as served.
  json job = tiny_job();
  json& desired = job["axes"][0]["desired"];
  const double last = desired.back().get<double>();
  while (desired.size() < 400'000) desired.push_back(last);
  const auto posted = server.post("/api/v1/jobs", job.dump());
  ASSERT_EQ(posted.status, 202) << posted.body;
  const std::string id = json::parse(posted.body)["id"];
  ASSERT_EQ(server.wait_for_job(id, 120s)["status"], "succeeded");

  // Served from the file: the same C3 as before (no desired, no uncompensated output).
  const std::string target = "/api/v1/jobs/" + id + "/result";
  const auto whole = server.get(target);
  ASSERT_EQ(whole.status, 200);
  const json result = json::parse(whole.body);
  EXPECT_FALSE(result["axes"][0].contains("desired"));
  EXPECT_EQ(result["axes"][0]["command"].size(), 400'000u);
  const auto all = server.get(target + "?series=all");
  EXPECT_EQ(json::parse(all.body)["axes"][0]["desired"].size(), 400'000u);
  const auto head = server.request("HEAD", target);
  EXPECT_EQ(head.header("content-length").value_or(""), std::to_string(whole.body.size()));

  const std::uint64_t served = whole.body.size();
  const std::uint64_t before = rss_bytes(server.pid());
  std::vector<std::unique_ptr<SlowReader>> readers;
  for (int i = 0; i < 6; ++i) {
    readers.push_back(std::make_unique<SlowReader>(server.port(), target));
    ASSERT_TRUE(readers.back()->ok());
  }
  std::this_thread::sleep_for(1500ms);  // time to build six bodies in memory, had it done so
  const std::uint64_t after = rss_bytes(server.pid());
  const double growth = static_cast<double>(after) - static_cast<double>(before);
  std::cout << "six slow readers: RSS " << before / 1e6 << " -> " << after / 1e6
            << " MB; result as served " << served / 1e6 << " MB\n";
  // Held in memory, six readers would add six copies of `served` bytes.
  EXPECT_LT(growth, 2.0 * static_cast<double>(served))
      << "RSS " << before / 1e6 << " MB -> " << after / 1e6 << " MB; result " << served / 1e6
      << " MB";
  EXPECT_EQ(server.get("/api/v1/health").status, 200);  // still answering meanwhile
}

}  // namespace
}  // namespace quell::testing
