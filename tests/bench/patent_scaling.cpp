#include "patent_scaling.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <utility>

#include "../test_plants.hpp"
#include "patent_methods.hpp"
#include "patent_path.hpp"
#include "quell/job.hpp"

namespace quell::bench {
namespace {

/// The peak resident set of this process image, MB (VmHWM of /proc/self/status). Not
/// getrusage's ru_maxrss: Linux carries the parent's high-water mark over fork and exec into
/// it, so a child of a large parent would report the parent's size.
double self_peak_rss_mb() {
  std::ifstream in("/proc/self/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;  // kB
  return -1;
}

}  // namespace

int run_scaling_child(const ScalingCase& c) {
  const double base = self_peak_rss_mb();
  constexpr double ts = 1e-4;
  // Turns = duration / 1 s: the seed's angular speed profile at every length.
  CompensationJob job;
  job.sample_time_s = ts;
  {  // only x is the job's: y is freed before the solve, so peak RSS holds no generator data
    PlanarPath path = butterfly(c.samples, static_cast<double>(c.samples - 1) * ts, seed_scale());
    job.axes.push_back({"x", std::move(path.x), testing::seed_x()});
  }
  job.spline = {.degree = 5, .knot_spacing_samples = c.knot_spacing_samples};
  if (c.velocity_limit > 0) job.limits.command.velocity() = c.velocity_limit;
  if (c.acceleration_limit > 0) job.limits.command.acceleration() = c.acceleration_limit;
  if (c.window_samples > 0)
    job.lookahead = {LookaheadMode::kLimited, static_cast<int>(c.window_samples),
                     static_cast<int>(c.commit_samples)};
  const double start = process_cpu_ms();
  const CompensationResult r = compensate(job);
  const double cpu = process_cpu_ms() - start;
  if (!r.succeeded()) {
    std::printf("fail %s: %s\n", to_string(r.solver.status), r.solver.message.c_str());
    return 1;
  }
  std::printf("ok %ld %.3f %.3f %.3f %.3f %.6g %d\n",
              static_cast<long>(r.axes[0].control_points.size()), cpu, r.solver.solve_ms, base,
              self_peak_rss_mb(), r.axes[0].metrics.rms_error, r.solver.iterations);
  return 0;
}

ScalingResult run_scaling_case(const std::string& self, const ScalingCase& c, int timeout_s) {
  ScalingResult out{.c = c};
  int fds[2];
  if (pipe(fds) != 0) {
    out.message = std::string("pipe: ") + std::strerror(errno);
    return out;
  }
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) {
    out.message = std::string("fork: ") + std::strerror(errno);
    return out;
  }
  if (pid == 0) {
    dup2(fds[1], STDOUT_FILENO);
    close(fds[0]);
    close(fds[1]);
    alarm(static_cast<unsigned>(timeout_s));  // survives exec: SIGALRM ends a runaway case
    const std::string args[] = {self,
                                "--child",
                                std::to_string(c.samples),
                                std::to_string(c.knot_spacing_samples),
                                std::to_string(c.window_samples),
                                std::to_string(c.commit_samples),
                                std::to_string(c.velocity_limit),
                                std::to_string(c.acceleration_limit)};
    char* argv[9];
    for (int i = 0; i < 8; ++i) argv[i] = const_cast<char*>(args[i].c_str());
    argv[8] = nullptr;
    execv(self.c_str(), argv);
    _exit(127);
  }
  close(fds[1]);
  std::string text;
  char buf[512];
  for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) > 0;) text.append(buf, buf + n);
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (WIFSIGNALED(status)) {
    out.message = WTERMSIG(status) == SIGALRM
                      ? "timeout after " + std::to_string(timeout_s) + " s"
                      : std::string("killed by signal ") + strsignal(WTERMSIG(status));
    return out;
  }
  std::istringstream in(text);
  std::string word;
  in >> word;
  if (word != "ok" || WEXITSTATUS(status) != 0) {
    out.message = text.empty() ? "child exited " + std::to_string(WEXITSTATUS(status)) : text;
    while (!out.message.empty() && out.message.back() == '\n') out.message.pop_back();
    return out;
  }
  double rms_error = 0;
  in >> out.control_points >> out.cpu_ms >> out.solve_ms >> out.base_rss_mb >> out.peak_rss_mb >>
      rms_error >> out.iterations;
  out.ok = static_cast<bool>(in);
  if (!out.ok) out.message = "unreadable child output: " + text;
  return out;
}

}  // namespace quell::bench
