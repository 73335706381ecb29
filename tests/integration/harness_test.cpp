// The test harness itself: servers started by a test process die with it.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "run_program.hpp"
#include "server_process.hpp"

namespace quell::testing {
namespace {

using namespace std::chrono_literals;

/// Running (or sleeping, stopped...), i.e. neither gone nor a zombie waiting for its reaper.
bool process_alive(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(stat, line)) return false;
  // "pid (comm) S ...": the state follows the last ')'.
  const std::size_t close = line.rfind(')');
  if (close == std::string::npos || close + 2 >= line.size()) return false;
  const char state = line[close + 2];
  return state != 'Z' && state != 'X';
}

bool accepts_connections(int port) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const bool connected =
      connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) == 0;
  close(fd);
  return connected;
}

TEST(HarnessTest, ServerDiesWhenTheTestProcessIsKilled) {
  TempDir dir;
  const ProgramRun run = run_program(QUELL_CRASHING_PARENT_PATH, {(dir.path() / "data").string()});
  ASSERT_EQ(run.exit_code, 128 + SIGKILL) << run.out << run.err;
  std::istringstream out(run.out);
  int pid = 0;
  int port = 0;
  ASSERT_TRUE(out >> pid >> port) << run.out;
  ASSERT_GT(pid, 1);
  // SIGTERM from the kernel: the server shuts down as on Ctrl-C (sanitized builds are slower).
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (process_alive(pid) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(20ms);
  EXPECT_FALSE(process_alive(pid)) << "quell serve (pid " << pid << ") outlived its parent";
  EXPECT_FALSE(accepts_connections(port)) << "port " << port << " still served";
  if (process_alive(pid)) kill(pid, SIGKILL);
}

}  // namespace
}  // namespace quell::testing
