// Full look-ahead at any length (issue 20): the dense/structured crossover and the scaling of
// one axis (seed X plant, knot spacing 200) from 10^4 to 10^7 samples, unconstrained and with
// binding command limits. Markdown tables on stdout (tests/bench/README.md).
// Usage: quell_bench_full_lookahead [--max-samples N] [--max-limited-samples N]
//                                   [--no-crossover] [--no-scaling]
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "../test_plants.hpp"
#include "limits_ipm.hpp"
#include "patent_methods.hpp"
#include "patent_path.hpp"
#include "patent_scaling.hpp"
#include "quell/filter.hpp"
#include "quell/job.hpp"
#include "quell/least_squares.hpp"
#include "structured_normal.hpp"

namespace {

using quell::CompensationJob;
using quell::bench::ScalingCase;

CompensationJob one_axis_job(long samples) {
  const auto path = quell::bench::butterfly(samples, static_cast<double>(samples - 1) * 1e-4,
                                            quell::bench::seed_scale());
  CompensationJob job;
  job.sample_time_s = 1e-4;
  job.axes.push_back({"x", path.x, quell::testing::seed_x()});
  job.spline = {.degree = 5, .knot_spacing_samples = 200};
  return job;
}

/// Best of `runs` CPU times of compensate() with the crossover at `structured_from`.
double best_cpu_ms(const CompensationJob& job, int structured_from, int runs) {
  int& threshold = quell::detail::structured_min_control_points();
  const int saved = threshold;
  threshold = structured_from;
  double best = 1e300;
  for (int i = 0; i < runs; ++i) {
    const double t0 = quell::bench::process_cpu_ms();
    const auto r = quell::compensate(job);
    const double t = quell::bench::process_cpu_ms() - t0;
    if (!r.succeeded()) std::printf("(failed: %s) ", r.solver.message.c_str());
    best = std::min(best, t);
  }
  threshold = saved;
  return best;
}

/// CPU of the normal-equation solve alone, best of `runs`: dense (Gramian + Cholesky) or the
/// stage form (factor + solve).
std::pair<double, double> solver_cpu_ms(const CompensationJob& job, int runs) {
  const quell::Spline spline =
      quell::make_spline(job.spline, static_cast<int>(job.axes[0].desired.size()));
  const quell::SampledBasis basis =
      quell::sample_basis(spline, static_cast<int>(job.axes[0].desired.size()), 1e-4, 0);
  const quell::LinearSystem g =
      quell::discretize_zoh(quell::to_state_space(job.axes[0].plant), 1e-4);
  const std::vector<quell::TrackingTerm> terms{
      {&basis.N(0), job.axes[0].desired.array() - job.axes[0].desired(0), 1.0}};
  double dense = 1e300, structured = 1e300;
  for (int i = 0; i < runs; ++i) {
    double t0 = quell::bench::process_cpu_ms();
    const quell::NormalEquations ne = quell::build_normal_equations(g, terms);
    const quell::LeastSquaresSolution a = quell::solve_equality_constrained(ne, {});
    dense = std::min(dense, quell::bench::process_cpu_ms() - t0);
    t0 = quell::bench::process_cpu_ms();
    const quell::detail::StructuredNormal f(g, terms);
    const quell::LeastSquaresSolution b =
        quell::solve_equality_constrained(f, quell::normal_right_hand_side(g, terms), {});
    structured = std::min(structured, quell::bench::process_cpu_ms() - t0);
    if (!a.ok || !b.ok) std::printf("(solve failed) ");
  }
  return {dense, structured};
}

void crossover() {
  std::printf("### Crossover: dense against stage-form factor (compensate CPU, best of 5)\n\n");
  std::printf(
      "| control points | samples | compensate, dense [ms] | compensate, structured [ms] | "
      "solve alone, dense [ms] | solve alone, structured [ms] |\n");
  std::printf("|---:|---:|---:|---:|---:|---:|\n");
  for (const int n : {30, 50, 70, 100, 150, 200, 300, 500, 800}) {
    const long samples = 200L * (n - 5) + 1;
    const CompensationJob job = one_axis_job(samples);
    const double dense = best_cpu_ms(job, 1 << 30, 5), structured = best_cpu_ms(job, 0, 5);
    const auto [solve_dense, solve_structured] = solver_cpu_ms(job, 5);
    std::printf("| %d | %ld | %.2f | %.2f | %.2f | %.2f |\n", n, samples, dense, structured,
                solve_dense, solve_structured);
    std::fflush(stdout);
  }
  std::printf("\n");
}

/// The limits' method: dual active set against the interior-point method on the stage form.
void limits_crossover() {
  std::printf(
      "### Limits on the stage form: dual active set against interior point (compensate CPU, "
      "v 60, a 2000)\n\n");
  std::printf("| control points | samples | dual active set [ms] | interior point [ms] |\n");
  std::printf("|---:|---:|---:|---:|\n");
  int& threshold = quell::detail::ipm_min_control_points();
  const int saved = threshold;
  for (const long samples : {50001L, 100001L, 200001L, 300001L}) {
    CompensationJob job = one_axis_job(samples);
    job.limits.command.velocity() = 60;
    job.limits.command.acceleration() = 2000;
    threshold = 1 << 30;
    const double active = best_cpu_ms(job, 0, 2);
    threshold = 0;
    const double ipm = best_cpu_ms(job, 0, 2);
    std::printf("| %ld | %ld | %.1f | %.1f |\n", (samples - 1) / 200 + 5, samples, active, ipm);
    std::fflush(stdout);
  }
  threshold = saved;
  std::printf("\n");
}

void scaling(const std::string& self, long max_samples, long max_limited_samples) {
  std::printf(
      "### Full look-ahead scaling (one axis, seed X, spacing 200, degree 5, child processes)\n\n");
  std::printf(
      "| samples | limits | control points | QP iterations | compensate CPU [ms] | CPU per "
      "sample [ns] | solve [ms, wall] | peak RSS [MB] | job in+out [MB] | sampled basis [MB] | "
      "rest [MB] |\n");
  std::printf("|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (long samples = 10000; samples <= max_samples; samples *= 10) {
    for (const bool limits : {false, true}) {
      if (limits && samples > max_limited_samples) continue;
      ScalingCase c{.samples = samples, .knot_spacing_samples = 200};
      if (limits) c.velocity_limit = 60, c.acceleration_limit = 2000;
      const auto r = quell::bench::run_scaling_case(self, c, 900);
      const char* what = limits ? "v 60, a 2000" : "none";
      if (!r.ok) {
        std::printf("| %ld | %s | %s ||||||||| \n", samples, what, r.message.c_str());
        continue;
      }
      // Input desired + the result's desired, command, predicted and uncompensated output;
      // the basis holds (degree + 1) doubles and one int per sample and sampled order.
      const double mb = 1.0 / (1024.0 * 1024.0);
      const double io = 5.0 * 8.0 * static_cast<double>(samples) * mb;
      // N, and N_1, N_2 for the velocity and acceleration limits.
      const double basis = (limits ? 3.0 : 1.0) * (6 * 8 + 4) * static_cast<double>(samples) * mb;
      const double peak = r.peak_rss_mb - r.base_rss_mb;
      std::printf("| %ld | %s | %d | %d | %.1f | %.0f | %.1f | %.1f | %.1f | %.1f | %.1f |\n",
                  samples, what, r.control_points, r.iterations, r.cpu_ms,
                  1e6 * r.cpu_ms / static_cast<double>(samples), r.solve_ms, peak, io, basis,
                  peak - io - basis);
      std::fflush(stdout);
    }
  }
  std::printf(
      "\nPeak RSS is the child's VmHWM after the solve less its VmHWM before the job was "
      "built; \"rest\" is that less the job's input and output and the sampled basis.\n\n");
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (!args.empty() && args[0] == "--child" && args.size() == 7)
    return quell::bench::run_scaling_child({std::stol(args[1]), std::stod(args[2]),
                                            std::stol(args[3]), std::stol(args[4]),
                                            std::stod(args[5]), std::stod(args[6])});
  long max_samples = 10000000, max_limited_samples = 10000000;
  bool run_crossover = true, run_scaling = true;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--max-samples" && i + 1 < args.size()) {
      max_samples = std::stol(args[++i]);
    } else if (args[i] == "--max-limited-samples" && i + 1 < args.size()) {
      max_limited_samples = std::stol(args[++i]);
    } else if (args[i] == "--no-crossover") {
      run_crossover = false;
    } else if (args[i] == "--no-scaling") {
      run_scaling = false;
    } else {
      std::fprintf(stderr,
                   "usage: %s [--max-samples N] [--max-limited-samples N] [--no-crossover] "
                   "[--no-scaling]\n",
                   argv[0]);
      return 2;
    }
  }
  if (run_crossover) crossover();
  if (run_crossover) limits_crossover();
  if (run_scaling) scaling("/proc/self/exe", max_samples, max_limited_samples);
  return 0;
}
