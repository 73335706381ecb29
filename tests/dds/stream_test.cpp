// Streaming over DDS: the limited look-ahead result, concurrency, disconnects, shutdown.
#include <gtest/gtest.h>

#include <signal.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include "dds_support.hpp"
#include "quell/dds/convert.hpp"

namespace quell::testing {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

// The stream settings and the batch job settings that describe the same computation: uniform
// knots every 200 samples from t = 0, windows of 2000 samples committing 1000.
const char* const kStreamOptions =
    R"({"spline": {"degree": 5, "knot_spacing_samples": 200},
        "lookahead": {"mode": "limited", "window_samples": 2000, "commit_samples": 1000}})";

std::vector<std::vector<double>> read_command_columns(const fs::path& csv, std::size_t axes) {
  std::ifstream file(csv);
  std::string line;
  std::getline(file, line);  // header: sample,t_s,<a>_desired,<a>_command,...
  std::vector<std::vector<double>> commands(axes);
  while (std::getline(file, line)) {
    std::stringstream row(line);
    std::vector<double> cells;
    std::string cell;
    while (std::getline(row, cell, ',')) cells.push_back(std::stod(cell));
    for (std::size_t a = 0; a < axes; ++a) commands[a].push_back(cells.at(3 + 2 * a));
  }
  return commands;
}

// Streams `job`'s desired samples in segments; returns the command per axis.
std::vector<std::vector<double>> stream_job(dds::Controller& controller, const json& job,
                                            const std::string& id, std::size_t segment_samples) {
  const std::size_t total = job["axes"][0]["desired"].size();
  std::vector<std::vector<double>> commands(job["axes"].size());
  std::uint64_t sequence = 0;
  for (std::size_t first = 0; first < total; first += segment_samples, ++sequence) {
    dds::TrajectorySegment segment;
    segment.stream_id(id);
    segment.sequence_number(sequence);
    segment.sample_time_s(job["sample_time_s"]);
    if (sequence == 0) {
      for (const json& axis : job["axes"]) {
        dds::StreamAxis declared;
        declared.name(axis["name"]);
        declared.plant().push_back(dds::plant_from_c1(axis["plant"], ""));
        segment.axes().push_back(declared);
      }
      // The same settings as kStreamOptions, typed.
      segment.lookahead().degree(5);
      segment.lookahead().knot_spacing_samples(200);
      segment.lookahead().window_samples(2000);
      segment.lookahead().commit_samples(1000);
    }
    const std::size_t count = std::min(segment_samples, total - first);
    for (const json& axis : job["axes"]) {
      const std::vector<double> desired = doubles(axis["desired"]);
      segment.samples().emplace_back(desired.begin() + first, desired.begin() + first + count);
    }
    segment.end(first + count == total);
    EXPECT_TRUE(controller.send_segment(segment));
  }
  for (std::uint64_t s = 0; s < sequence; ++s) {
    const auto reply = controller.next_command(id, 60s);
    if (!reply) {
      ADD_FAILURE() << id << ": no reply to segment " << s;
      break;
    }
    EXPECT_EQ(reply->sequence_number(), s);
    EXPECT_EQ(reply->first_sample(), commands[0].size()) << "commands follow on without gaps";
    EXPECT_EQ(reply->status(), s + 1 == sequence ? "finished" : "ok") << reply->message();
    for (std::size_t a = 0; a < commands.size() && a < reply->commands().size(); ++a) {
      commands[a].insert(commands[a].end(), reply->commands()[a].begin(),
                         reply->commands()[a].end());
    }
  }
  return commands;
}

TEST(DdsStream, SeedButterflyReproducesTheLimitedLookaheadCli) {
  const int domain = 44;
  TempDir dir;
  ServerProcess server(dir.path() / "data", dds_serve_args(domain));
  ASSERT_TRUE(server.started()) << server.banner();

  // The example controller streams the seed butterfly (10 kHz, 100-sample segments).
  const fs::path csv = dir.path() / "command.csv";
  const fs::path stats = dir.path() / "stats.json";
  const ProgramRun controller = run_program(
      QUELL_CONTROLLER_PATH,
      {"--dds-domain", std::to_string(domain), "--dds-qos", QUELL_QOS_FILE, "--options",
       kStreamOptions, "--csv", csv.string(), "--stats-json", stats.string(), "--rate-hz", "0"});
  ASSERT_EQ(controller.exit_code, 0) << controller.out << controller.err;
  const json stream_stats = json::parse(read_text(stats));
  EXPECT_EQ(stream_stats["streams"][0]["delay_samples"], 2000);  // W: the fixed preview delay
  EXPECT_EQ(stream_stats["latency_ms"]["count"], 101);           // every segment answered

  // The CLI on the same job with the same spline and windows.
  json job = load_job("seed_butterfly_job.json");
  job["spline"] = {{"degree", 5}, {"knot_spacing_samples", 200}};
  job["lookahead"] = {{"mode", "limited"}, {"window_samples", 2000}, {"commit_samples", 1000}};
  const fs::path job_path = dir.path() / "job.json";
  std::ofstream(job_path) << job.dump();
  const fs::path cli_path = dir.path() / "cli.json";
  const ProgramRun cli =
      run_program(QUELL_CLI_PATH, {"compensate", job_path.string(), "-o", cli_path.string()});
  ASSERT_EQ(cli.exit_code, 0) << cli.err;
  const json batch = json::parse(read_text(cli_path));

  const auto streamed = read_command_columns(csv, 2);
  for (std::size_t a = 0; a < 2; ++a) {
    const std::vector<double> expected = doubles(batch["axes"][a]["command"]);
    ASSERT_EQ(streamed[a].size(), expected.size());
    double peak = 0, worst = 0;
    for (double v : expected) peak = std::max(peak, std::abs(v));
    // Equal until the batch job's clamped end changes its last windows (the stream has no
    // end to clamp to); tests/core/streaming_test.cpp shows the same bound on the core alone.
    for (std::size_t k = 0; k < 7000; ++k)
      worst = std::max(worst, std::abs(streamed[a][k] - expected[k]));
    EXPECT_LE(worst, 1e-9 * peak) << "axis " << a;
  }
}

TEST(DdsStream, EightConcurrentStreamsGiveTheSameCommand) {
  const int domain = 45;
  TempDir dir;
  ServerProcess server(dir.path() / "data", dds_serve_args(domain));
  ASSERT_TRUE(server.started()) << server.banner();
  dds::Controller controller(controller_config(domain));
  ASSERT_TRUE(controller.wait_for_service(20s));
  const json job = load_job("seed_butterfly_job.json");

  std::vector<std::vector<std::vector<double>>> results(8);
  std::vector<std::thread> threads;
  for (std::size_t s = 0; s < results.size(); ++s) {
    threads.emplace_back([&, s] {
      results[s] = stream_job(controller, job, "concurrent-" + std::to_string(s), 100);
    });
  }
  for (std::thread& t : threads) t.join();
  // The reference: the same stream's limited look-ahead through the CLI's batch solver is
  // checked in SeedButterflyReproducesTheLimitedLookaheadCli; here the streams agree.
  for (std::size_t s = 0; s < results.size(); ++s) {
    ASSERT_EQ(results[s].size(), 2u);
    EXPECT_EQ(results[s][0].size(), 10001u) << s;
    // Streams do not share state: each gives exactly the first one's command.
    EXPECT_EQ(results[s], results[0]) << s;
  }
}

TEST(DdsStream, AControllerThatLeavesHasItsStreamClosed) {
  const int domain = 46;
  TempDir dir;
  ServerProcess server(dir.path() / "data", dds_serve_args(domain));
  ASSERT_TRUE(server.started()) << server.banner();
  const ProgramRun controller = run_program(
      QUELL_CONTROLLER_PATH, {"--dds-domain", std::to_string(domain), "--dds-qos", QUELL_QOS_FILE,
                              "--stream-id", "leaver", "--stop-after", "5", "--rate-hz", "0"});
  ASSERT_EQ(controller.exit_code, 0) << controller.out << controller.err;
  // Its participant is gone: the service notices the writer leave and closes the stream.
  const auto deadline = std::chrono::steady_clock::now() + 15s;
  while (server.log().find("\"reason\":\"controller_left\"") == std::string::npos &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(50ms);
  }
  EXPECT_NE(server.log().find("\"reason\":\"controller_left\""), std::string::npos) << server.log();
  EXPECT_NE(server.log().find("\"stream\":\"leaver\""), std::string::npos);
}

TEST(DdsStream, ASilentStreamIsClosedAfterTheTimeout) {
  const int domain = 47;
  TempDir dir;
  ServerProcess server(dir.path() / "data",
                       dds_serve_args(domain, {"--dds-stream-timeout", "0.5"}));
  ASSERT_TRUE(server.started()) << server.banner();
  dds::Controller controller(controller_config(domain));
  ASSERT_TRUE(controller.wait_for_service(20s));
  const json job = load_job("seed_butterfly_job.json");

  dds::TrajectorySegment first;
  first.stream_id("silent");
  first.sample_time_s(1e-4);
  for (const json& axis : job["axes"]) {
    dds::StreamAxis declared;
    declared.plant().push_back(dds::plant_from_c1(axis["plant"], ""));
    first.axes().push_back(declared);
    first.samples().push_back(std::vector<double>(100, 0.0));
  }
  ASSERT_TRUE(controller.send_segment(first));
  const auto ok = controller.next_command("silent", 20s);
  ASSERT_TRUE(ok.has_value());
  EXPECT_EQ(ok->status(), "ok") << ok->message();
  const auto closed = controller.next_command("silent", 10s);
  ASSERT_TRUE(closed.has_value()) << "no close notice";
  EXPECT_EQ(closed->status(), "closed");
  EXPECT_EQ(closed->message(), "timeout");
  EXPECT_EQ(closed->sequence_number(), 1u);  // the segment it was waiting for
}

TEST(DdsStream, SigtermAndSigintDeleteTheParticipant) {
  // Fast DDS names its shared-memory port files after the ports of the domain (7400 + 250 d
  // + offsets, RTPS port mapping): the ones of this test's domains are the server's alone.
  for (const auto& [domain, signal] : {std::pair{48, SIGTERM}, std::pair{49, SIGINT}}) {
    const auto of_domain = [domain = domain] {
      std::vector<std::string> mine;
      for (const std::string& name : shm_entries()) {
        const auto at = name.find("port");
        if (at == std::string::npos) continue;
        const int port = std::atoi(name.c_str() + at + 4);
        if (port >= 7400 + 250 * domain && port < 7400 + 250 * (domain + 1)) mine.push_back(name);
      }
      return mine;
    };
    // Files of earlier processes that were killed (not ours to judge) are left out.
    const std::vector<std::string> before = of_domain();
    TempDir dir;
    ServerProcess server(dir.path() / "data", dds_serve_args(domain));
    ASSERT_TRUE(server.started()) << server.banner();
    {
      dds::Controller controller(controller_config(domain));
      ASSERT_TRUE(controller.wait_for_service(20s));
    }
    const auto new_files = [&] {
      std::vector<std::string> added;
      for (const std::string& name : of_domain()) {
        if (std::find(before.begin(), before.end(), name) == before.end()) added.push_back(name);
      }
      return added;
    };
    EXPECT_FALSE(new_files().empty()) << "the server's shared-memory files exist while it runs";
    EXPECT_EQ(server.stop(signal), 0) << server.log();
    EXPECT_EQ(new_files(), std::vector<std::string>{}) << "left in /dev/shm";
  }
}

// The UDP sockets of a process as "address:port" (hex, as in /proc/net/udp), from its file
// descriptors' socket inodes.
std::vector<std::string> udp_sockets_of(pid_t pid) {
  std::set<std::string> inodes;
  std::error_code error;
  for (const auto& fd : fs::directory_iterator("/proc/" + std::to_string(pid) + "/fd", error)) {
    const std::string target = fs::read_symlink(fd.path(), error).string();
    if (target.rfind("socket:[", 0) == 0) inodes.insert(target.substr(8, target.size() - 9));
  }
  std::vector<std::string> sockets;
  for (const char* table : {"/proc/net/udp", "/proc/net/udp6"}) {
    std::ifstream file(table);
    std::string line;
    std::getline(file, line);  // header
    while (std::getline(file, line)) {
      std::istringstream row(line);
      std::vector<std::string> cells;
      for (std::string cell; row >> cell;) cells.push_back(cell);
      if (cells.size() > 9 && inodes.count(cells[9]) != 0) sockets.push_back(cells[1]);
    }
  }
  return sockets;
}

TEST(DdsNetwork, TheLoopbackProfileBindsOnlyToLoopback) {
  const int domain = 51;
  TempDir dir;
  ServerProcess server(dir.path() / "data", dds_serve_args(domain));
  ASSERT_TRUE(server.started()) << server.banner();
  dds::Controller controller(controller_config(domain));
  ASSERT_TRUE(controller.wait_for_service(20s));
  const std::vector<std::string> sockets = udp_sockets_of(server.pid());
  ASSERT_FALSE(sockets.empty()) << "DDS uses UDP for discovery";
  for (const std::string& socket : sockets) {
    // 0100007F is 127.0.0.1 in /proc/net/udp's byte order; an IPv6 socket would be longer.
    EXPECT_EQ(socket.substr(0, 9), "0100007F:") << socket << " is not bound to 127.0.0.1";
  }
}

}  // namespace
}  // namespace quell::testing
