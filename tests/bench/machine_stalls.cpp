// quell_bench_machine_stalls: how often this machine stops running a thread that wants to run.
// One thread per CPU, pinned, reads the monotonic clock in a loop for SECONDS; a gap between
// two reads is time the thread did not run (hypervisor steal, interrupts, other tasks). The
// DDS latency benchmark (dds_latency.sh) prints it beside its figures: a segment's answer
// crosses ~8 thread wake-ups in two processes in ~0.5-1 ms, and a stall of the CPU it runs on
// lands in its latency whatever the service does.
//
//   quell_bench_machine_stalls [SECONDS]   (default 3)
#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

// Gap bounds in microseconds: a gap counts in the first bucket whose bound it reaches.
constexpr std::array<long, 5> kBoundsUs{2000, 1000, 500, 200, 100};

struct Stalls {
  std::array<long, kBoundsUs.size()> count{};  ///< gaps >= each bound (exclusive buckets)
  double lost_s = 0;                           ///< total time in gaps >= the smallest bound
  bool pinned = false;
};

Stalls measure(int cpu, double seconds) {
  Stalls stalls;
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  stalls.pinned = pthread_setaffinity_np(pthread_self(), sizeof set, &set) == 0;
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  auto last = Clock::now();
  for (auto now = last; now < end; last = now) {
    now = Clock::now();
    const long gap_us = std::chrono::duration_cast<std::chrono::microseconds>(now - last).count();
    if (gap_us < kBoundsUs.back()) continue;
    stalls.lost_s += std::chrono::duration<double>(now - last).count();
    for (std::size_t b = 0; b < kBoundsUs.size(); ++b) {
      if (gap_us >= kBoundsUs[b]) {
        ++stalls.count[b];
        break;
      }
    }
  }
  return stalls;
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::stod(argv[1]) : 3.0;
  // hardware_concurrency() may say 0 (unknown): then measure one CPU rather than none.
  const int cpus = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  std::vector<Stalls> results(static_cast<std::size_t>(cpus));
  std::vector<std::thread> threads;
  for (int c = 0; c < cpus; ++c)
    threads.emplace_back([&, c] { results[static_cast<std::size_t>(c)] = measure(c, seconds); });
  for (std::thread& t : threads) t.join();
  for (int c = 0; c < cpus; ++c) {
    const Stalls& s = results[static_cast<std::size_t>(c)];
    std::printf(
        "  cpu %d%s, %.0f s: stalls per second >=2 ms %.1f, 1-2 ms %.1f, 0.5-1 ms %.1f, "
        "0.2-0.5 ms %.1f, 0.1-0.2 ms %.1f; time lost %.2f %%\n",
        c, s.pinned ? "" : " (not pinned)", seconds, s.count[0] / seconds, s.count[1] / seconds,
        s.count[2] / seconds, s.count[3] / seconds, s.count[4] / seconds,
        100.0 * s.lost_s / seconds);
  }
  return 0;
}
