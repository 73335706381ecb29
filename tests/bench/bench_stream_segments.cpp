// Core cost of each segment of a stream (issue 5): the seed butterfly, both axes, in
// 100-sample segments through one StreamingCompensator per axis with the DDS defaults
// (degree 5, knots every 100 samples, W 2000, B 1000), as `quell serve` runs a stream.
// Prints the thread CPU time of the opening, of each segment's push (what the service itself
// adds to a segment's latency, independent of the DDS transport) and of the work_ahead() steps
// the service runs between segments (off the latency path), and the costliest segments.
//
//   quell_bench_stream_segments [REPEATS] [--no-ahead] [--steps]
//
// --no-ahead: no work_ahead(), every window is solved (and built, cold) inside a push.
// --steps: also print each work_ahead() step over 0.05 ms (last run).
//
// CPU time does not count time the thread waits for a core, so it holds on a loaded machine.
// Under valgrind (callgrind) it also dumps the counts after the opening and after every
// segment (`callgrind_annotate` on each dump, or tests/bench/segment_instructions.sh).
#include <valgrind/callgrind.h>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <string>
#include <vector>

#include "../core/reference.hpp"
#include "quell/streaming.hpp"

namespace {

double thread_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(i, v.size() - 1)];
}

}  // namespace

int main(int argc, char** argv) {
  int repeats = 5;
  bool ahead = true, verbose = false;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--no-ahead")
      ahead = false;
    else if (std::string(argv[i]) == "--steps")
      verbose = true;
    else
      repeats = std::stoi(argv[i]);
  }
  const quell::CompensationJob job = quell::testing::load_seed_job("seed_butterfly_job.json");
  const quell::StreamSettings settings{.sample_time_s = job.sample_time_s,
                                       .degree = 5,
                                       .knot_spacing_samples = 100,
                                       .window_samples = 2000,
                                       .commit_samples = 1000};
  const long total = job.axes.front().desired.size(), segment = 100;
  const long segments = (total + segment - 1) / segment;
  // Per segment, the smallest CPU time over the repeats (the cost without interruptions).
  std::vector<double> best(static_cast<std::size_t>(segments), 1e300);
  double best_open = 1e300, ahead_max = 0, ahead_step_max = 0, ahead_total = 0;
  for (int r = 0; r < repeats; ++r) {
    std::vector<std::vector<double>> command(job.axes.size());
    const double t0 = thread_cpu_ms();
    std::vector<quell::StreamingCompensator> axes;
    for (const auto& axis : job.axes) axes.emplace_back(axis.plant, settings);
    best_open = std::min(best_open, thread_cpu_ms() - t0);
    CALLGRIND_DUMP_STATS_AT("open");
    for (long s = 0; s < segments; ++s) {
      const long first = s * segment, n = std::min(segment, total - first);
      const double t = thread_cpu_ms();
      for (std::size_t a = 0; a < axes.size(); ++a) {
        const auto span = std::span<const double>(job.axes[a].desired.data() + first, n);
        if (axes[a].push(span, command[a]) != quell::SolverStatus::kOptimal ||
            (s + 1 == segments && axes[a].finish(command[a]) != quell::SolverStatus::kOptimal)) {
          std::fprintf(stderr, "segment %ld: %s\n", s, axes[a].message().c_str());
          return 1;
        }
      }
      best[s] = std::min(best[s], thread_cpu_ms() - t);
      CALLGRIND_DUMP_STATS_AT(("segment " + std::to_string(s)).c_str());
      // The service's idle time before the next segment (StreamSession::work_ahead): the
      // windows whose samples have arrived, then one window built ahead from segment 1 on.
      double idle = 0;
      const auto step = [&](quell::StreamingCompensator& axis, bool build) {
        const double t1 = thread_cpu_ms();
        const bool did = axis.work_ahead(build);
        const double ms = thread_cpu_ms() - t1;
        idle += ms;
        if (r + 1 == repeats) ahead_step_max = std::max(ahead_step_max, ms);
        if (verbose && r + 1 == repeats && ms > 0.05)
          std::printf("after segment %ld, axis %ld: %s %.3f ms\n", s,
                      static_cast<long>(&axis - axes.data()), build ? "build" : "solve", ms);
        return did;
      };
      for (auto& axis : axes)
        while (ahead && step(axis, false)) {
        }
      for (std::size_t i = 0; ahead && s > 0 && i < axes.size(); ++i)
        if (step(axes[(static_cast<std::size_t>(s) + i) % axes.size()], true)) break;
      if (r + 1 == repeats) ahead_max = std::max(ahead_max, idle), ahead_total += idle;
      CALLGRIND_DUMP_STATS_AT(("ahead " + std::to_string(s)).c_str());
    }
  }
  std::printf("seed butterfly, 2 axes, %ld segments of %ld samples, best of %d runs (thread CPU)\n",
              segments, segment, repeats);
  std::printf("opening (2 compensators): %.3f ms\n", best_open);
  std::printf("push per segment: p50 %.3f ms, p99 %.3f ms, max %.3f ms\n", percentile(best, 0.5),
              percentile(best, 0.99), *std::max_element(best.begin(), best.end()));
  if (ahead)
    std::printf(
        "work ahead between segments (last run): max %.3f ms per gap, %.3f ms per step, "
        "%.3f ms in all\n",
        ahead_max, ahead_step_max, ahead_total);
  std::vector<long> order(static_cast<std::size_t>(segments));
  for (long s = 0; s < segments; ++s) order[s] = s;
  std::sort(order.begin(), order.end(), [&](long a, long b) { return best[a] > best[b]; });
  std::printf("costliest:");
  for (std::size_t i = 0; i < 6 && i < order.size(); ++i)
    std::printf(" segment %ld %.3f ms%s", order[i], best[order[i]], i + 1 < 6 ? "," : "\n");
  return 0;
}
