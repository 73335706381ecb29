// The streaming compensator's steady-state windows allocate nothing (issue 3). Every heap
// allocation of the process is counted by replacing malloc and friends (glibc forwards them
// to __libc_*): this also sees Eigen temporaries and std::vector growth inside quell::core,
// which EIGEN_RUNTIME_NO_MALLOC in this file alone would not.
#include <cerrno>
#include <cmath>
#include <cstddef>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "quell/streaming.hpp"
#include "test_plants.hpp"

#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(memory_sanitizer)
#define QUELL_SANITIZED_MALLOC 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define QUELL_SANITIZED_MALLOC 1
#endif
#if defined(__GLIBC__) && !defined(QUELL_SANITIZED_MALLOC)
#define QUELL_COUNT_MALLOC 1
#endif

namespace {
long g_allocations = 0;  // the test is single-threaded
}  // namespace

#ifdef QUELL_COUNT_MALLOC
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);

void* malloc(std::size_t n) noexcept {
  ++g_allocations;
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) noexcept {
  ++g_allocations;
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) noexcept {
  ++g_allocations;
  return __libc_realloc(p, n);
}
void* aligned_alloc(std::size_t alignment, std::size_t n) noexcept {
  ++g_allocations;
  return __libc_memalign(alignment, n);
}
void* memalign(std::size_t alignment, std::size_t n) noexcept {
  ++g_allocations;
  return __libc_memalign(alignment, n);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t n) noexcept {
  ++g_allocations;
  *out = __libc_memalign(alignment, n);
  return *out ? 0 : ENOMEM;
}
}
#endif

namespace quell {
namespace {

/// A smooth multi-sine path at rest at t = 0, in mm (peaks near 30 mm/s and 240 mm/s^2).
std::vector<double> path(long samples) {
  std::vector<double> x(samples);
  for (long k = 0; k < samples; ++k) {
    const double t = k * 1e-4, ramp = std::min(1.0, t * t);
    x[k] = ramp * (3 * std::sin(2 * std::numbers::pi * 1.3 * t) +
                   2 * std::sin(2 * std::numbers::pi * 0.7 * t));
  }
  return x;
}

/// Allocations while streaming samples [warm_up, total) in pushes of 100, after `warm_up`
/// samples have filled the layout cache and sized every workspace; with `ahead`, the windows
/// are solved by work_ahead() between the pushes (as `quell serve` does).
long steady_state_allocations(const StreamSettings& settings, long warm_up, long total,
                              bool ahead = false) {
  const std::vector<double> x = path(total);
  std::vector<double> command;
  command.reserve(static_cast<std::size_t>(total));
  const long start = g_allocations;
  StreamingCompensator c(testing::seed_x(), settings);
  long before = 0;
  for (long k = 0; k < total; k += 100) {
    if (k == warm_up) before = g_allocations;
    const SolverStatus status = c.push(std::span<const double>(x.data() + k, 100), command);
    if (status != SolverStatus::kOptimal) {
      ADD_FAILURE() << "sample " << k << ": " << c.message();
      return -1;
    }
    while (ahead && c.work_ahead()) {
    }
  }
  const long counted = g_allocations - before;
  // The counter sees core's own allocations: the compensator and its first windows allocate.
  EXPECT_GT(before - start, 10);
  EXPECT_GT(command.size(), static_cast<std::size_t>(total - settings.window_samples - 100));
  return counted;
}

StreamSettings bench_settings() {
  return {.sample_time_s = 1e-4,
          .degree = 5,
          .knot_spacing_samples = 100,
          .window_samples = 2000,
          .commit_samples = 1000};
}

TEST(Allocation, CountingSeesAnAllocation) {
#ifndef QUELL_COUNT_MALLOC
  GTEST_SKIP() << "malloc is not replaceable in this build (sanitizer or not glibc)";
#endif
  const long before = g_allocations;
  std::vector<double>* v = new std::vector<double>(1000);
  Eigen::VectorXd e(1000);
  e.setZero();
  EXPECT_GE(g_allocations - before, 3);  // the new, the vector's buffer, Eigen's buffer
  delete v;
}

TEST(Allocation, UnconstrainedStreamingWindowsAllocateNothing) {
#ifndef QUELL_COUNT_MALLOC
  GTEST_SKIP() << "malloc is not replaceable in this build (sanitizer or not glibc)";
#endif
  // 100 windows of 1000 samples after a warm-up of 30.
  EXPECT_EQ(steady_state_allocations(bench_settings(), 30'000, 130'000), 0);
}

TEST(Allocation, StreamingWindowsWithBindingLimitsAllocateNothing) {
#ifndef QUELL_COUNT_MALLOC
  GTEST_SKIP() << "malloc is not replaceable in this build (sanitizer or not glibc)";
#endif
  StreamSettings s = bench_settings();
  s.limits.command.velocity() = 28.0;
  s.limits.command.acceleration() = 230.0;
  EXPECT_EQ(steady_state_allocations(s, 30'000, 130'000), 0);
}

TEST(Allocation, StreamingWindowsWorkedAheadAllocateNothing) {
#ifndef QUELL_COUNT_MALLOC
  GTEST_SKIP() << "malloc is not replaceable in this build (sanitizer or not glibc)";
#endif
  StreamSettings s = bench_settings();
  EXPECT_EQ(steady_state_allocations(s, 30'000, 130'000, true), 0);
  s.limits.command.velocity() = 28.0;
  s.limits.command.acceleration() = 230.0;
  EXPECT_EQ(steady_state_allocations(s, 30'000, 130'000, true), 0);
}

}  // namespace
}  // namespace quell
