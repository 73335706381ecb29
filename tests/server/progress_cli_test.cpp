// The progress bar of `quell compensate` and `quell identify`: drawn on standard error when it
// is a terminal (a pseudo-terminal here), absent when it is a pipe, never on standard output.
#include <fcntl.h>
#include <pty.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <complex>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "progress_bar.hpp"

namespace {

namespace fs = std::filesystem;
using ::testing::EndsWith;
using ::testing::HasSubstr;

const fs::path kSharedData = QUELL_TEST_DATA_DIR;

struct Captured {
  int exit_code = -1;
  std::string out;  ///< standard output
  std::string err;  ///< standard error as the pipe or terminal saw it
  double seconds = 0;
};

// `quell args...` with standard output to a file and standard error to a pipe or to an
// 80-column pseudo-terminal (which turns "\n" into "\r\n", as a terminal does).
Captured run_quell(const std::vector<std::string>& args, bool terminal) {
  Captured run;
  int read_fd = -1, write_fd = -1;
  if (terminal) {
    winsize size{};
    size.ws_row = 24;
    size.ws_col = 80;
    if (openpty(&read_fd, &write_fd, nullptr, nullptr, &size) != 0) return run;
  } else {
    int fds[2];
    if (pipe(fds) != 0) return run;
    read_fd = fds[0];
    write_fd = fds[1];
  }
  const fs::path out_path =
      fs::path(::testing::TempDir()) / ("quell_progress_" + std::to_string(getpid()) + ".out");
  std::vector<std::string> words{QUELL_CLI_PATH};
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& word : words) argv.push_back(word.data());
  argv.push_back(nullptr);
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    const int in = open("/dev/null", O_RDONLY);
    const int out = open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (in < 0 || out < 0 || dup2(in, 0) < 0 || dup2(out, 1) < 0 || dup2(write_fd, 2) < 0)
      _exit(127);
    close(read_fd);
    execv(argv[0], argv.data());
    _exit(127);
  }
  close(write_fd);
  char buffer[4096];
  ssize_t got = 0;
  // A pseudo-terminal reports EIO once the child has closed its side.
  while ((got = read(read_fd, buffer, sizeof buffer)) > 0) run.err.append(buffer, got);
  close(read_fd);
  int status = 0;
  waitpid(pid, &status, 0);
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  std::ifstream file(out_path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  run.out = text.str();
  fs::remove(out_path);
  return run;
}

std::size_t count(const std::string& text, const std::string& part) {
  std::size_t n = 0;
  for (auto at = text.find(part); at != std::string::npos; at = text.find(part, at + 1)) ++n;
  return n;
}

// The finished bar on an 80-column terminal: the bar is 40 characters wide.
std::string finished_bar(const std::string& label) {
  return "\r" + label + " [" + std::string(40, '#') + "] 100 %\r\n";
}

// Redraws are limited to 10 a second (plus the first and the last).
void expect_rate_limited(const Captured& run, const std::string& label) {
  const std::size_t draws = count(run.err, "\r" + label + " [");
  EXPECT_LE(static_cast<double>(draws), 2 + 10 * run.seconds) << run.err;
}

const std::vector<std::string> kCompensate{"compensate",
                                           (kSharedData / "seed_butterfly_job.json").string()};

TEST(CliProgress, CompensateWithStderrAPipePrintsNoProgress) {
  const Captured run = run_quell(kCompensate, false);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(run.err, "");
  EXPECT_THAT(run.out, HasSubstr("\"status\":\"succeeded\""));
}

TEST(CliProgress, CompensateOnATerminalDrawsABarThatEndsAt100Percent) {
  const Captured run = run_quell(kCompensate, true);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.err, HasSubstr("\rcompensate ["));
  EXPECT_THAT(run.err, EndsWith(finished_bar("compensate")));
  expect_rate_limited(run, "compensate");
  // Standard output is the same result as without a terminal (but for the solve time).
  const auto result = [](const std::string& out) {
    nlohmann::json parsed = nlohmann::json::parse(out);
    parsed["solver"].erase("solve_ms");
    return parsed;
  };
  EXPECT_TRUE(result(run.out) == result(run_quell(kCompensate, false).out));
  EXPECT_EQ(count(run.out, "\r"), 0u);
}

// One mode at 20 Hz, zeta 0.1, unity DC gain, at 200 log-spaced points over 1..200 Hz.
fs::path write_frf_csv() {
  const fs::path path =
      fs::path(::testing::TempDir()) / ("quell_progress_" + std::to_string(getpid()) + ".csv");
  std::ofstream csv(path);
  csv.precision(17);
  const double w = 2 * std::numbers::pi * 20;
  for (int i = 0; i < 200; ++i) {
    const double f = std::pow(200.0, i / 199.0);
    const std::complex<double> s(0, 2 * std::numbers::pi * f);
    const std::complex<double> g = w * w / (s * s + 2 * 0.1 * w * s + w * w);
    csv << f << ',' << g.real() << ',' << g.imag() << '\n';
  }
  return path;
}

TEST(CliProgress, IdentifyDrawsABarOnATerminalOnly) {
  const fs::path csv = write_frf_csv();
  const std::vector<std::string> args{"identify", csv.string(), "--modes", "1"};
  const Captured piped = run_quell(args, false);
  ASSERT_EQ(piped.exit_code, 0) << piped.err;
  EXPECT_EQ(piped.err, "");
  const Captured shown = run_quell(args, true);
  ASSERT_EQ(shown.exit_code, 0) << shown.err;
  EXPECT_THAT(shown.err, EndsWith(finished_bar("identify")));
  expect_rate_limited(shown, "identify");
  EXPECT_EQ(shown.out, piped.out);
  fs::remove(csv);
}

TEST(CliProgress, AnErrorOnATerminalPrintsNoBar) {
  // Invalid input is refused before any work: the message alone, on its own line.
  const Captured run = run_quell({"compensate", "/nonexistent/job.json"}, true);
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.err, ::testing::StartsWith("error: /nonexistent/job.json: cannot open"));
  EXPECT_EQ(count(run.err, "["), 0u) << run.err;
}

// The bar itself, on a string stream: rate limit, end of line, erasure.
TEST(ProgressBar, ManyUpdatesInAMomentDrawTheFirstAndTheLast) {
  std::ostringstream out;
  {
    quell::cli::ProgressBar bar(out, "work", true);
    for (int i = 0; i <= 10'000; ++i) bar.update(i / 10'000.0);
  }
  EXPECT_EQ(count(out.str(), "\rwork ["), 2u) << out.str();
  EXPECT_THAT(out.str(), ::testing::StartsWith("\rwork [."));
  EXPECT_THAT(out.str(), EndsWith("] 100 %\n"));
}

TEST(ProgressBar, UpdatesAreRedrawnAtMostTenTimesASecond) {
  std::ostringstream out;
  quell::cli::ProgressBar bar(out, "work", true);
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < 50; ++i) {
    bar.update(i / 100.0);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::size_t draws = count(out.str(), "\rwork [");
  EXPECT_GE(draws, 3u) << out.str();
  EXPECT_LE(static_cast<double>(draws), 1 + 10 * seconds) << out.str();
}

TEST(ProgressBar, AnUnfinishedBarIsErasedAndADisabledOneDrawsNothing) {
  std::ostringstream out;
  {
    quell::cli::ProgressBar bar(out, "work", true);
    bar.update(0.3);
  }
  EXPECT_THAT(out.str(), EndsWith("\r\033[K"));
  std::ostringstream off;
  {
    quell::cli::ProgressBar bar(off, "work", false);
    bar.update(0.3);
    bar.update(1.0);
  }
  EXPECT_EQ(off.str(), "");
}

}  // namespace
