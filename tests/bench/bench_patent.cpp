// The patent's experiment (US 10,585,414 B2) reproduced in simulation, as Markdown tables:
//   1  Table 1 plants, the seed butterfly (1 s at 10 kHz, degree 5, 51 control points) under
//      L1 = 100 mm/s and L2 = 8000 mm/s^2: tracking and contour error of every method, peak
//      command velocity / acceleration and whether the limits held (1a seed path, 1b the path
//      traversed further so the desired itself peaks at the limits);
//   2  as the patent's Table 2: full against limited look-ahead, errors and solve times;
//   3  robustness: the controller's model off by +-5 % in frequency and +-30 % in damping
//      (3b: FBS against each error alone, by size);
//   4  scaling with trajectory length and control points (child processes, peak RSS).
// Usage: quell_bench_patent [--quick] [--check] [--csv FILE] [--no-scaling]
//   --quick  one timing run, small scaling sizes (the ctest smoke run)
//   --check  assert the claims below (exit 1 on any failure, each with its source)
//   --csv    write the scaling rows for tests/bench/plot_scaling.py
#include <sys/utsname.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../core/reference.hpp"
#include "patent_methods.hpp"
#include "patent_path.hpp"
#include "patent_scaling.hpp"

namespace {

using quell::CompensationJob;
using quell::Lookahead;
using quell::LookaheadMode;
using quell::bench::Method;
using quell::bench::Outcome;

constexpr double kL1 = 100, kL2 = 8000;  // the patent's limits, mm/s and mm/s^2
const Lookahead kLimited{LookaheadMode::kLimited, 2000, 1000};  // W 0.2 s, B 0.1 s

// --------------------------------------------------------------------------------------------
// Checks: each names its source; a failure is printed and makes the exit code 1.

int failures = 0;
void check(bool ok, const std::string& what, const std::string& source) {
  std::printf("%s %s  [source: %s]\n", ok ? "check ok:  " : "CHECK FAIL:", what.c_str(),
              source.c_str());
  if (!ok) ++failures;
}

template <class... Args>
std::string fmt(const char* f, Args... args) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, args...);
  return buf;
}

// --------------------------------------------------------------------------------------------

std::string read_first(const std::string& file, const std::string& key) {
  std::ifstream in(file);
  for (std::string line; std::getline(in, line);)
    if (line.rfind(key, 0) == 0) return line.substr(line.find(':') + 2);
  return "?";
}

void print_machine() {
  std::ifstream load("/proc/loadavg");
  std::string l1, l5, l15;
  load >> l1 >> l5 >> l15;
  utsname u{};
  uname(&u);
  std::printf(
      "Machine: %s, %u hardware threads, Linux %s; load average at start %s / %s / %s "
      "(1 / 5 / 15 min). Times are process CPU time unless marked wall; the machine is "
      "shared, so they are indicative.\n\n",
      read_first("/proc/cpuinfo", "model name").c_str(), std::thread::hardware_concurrency(),
      u.release, l1.c_str(), l5.c_str(), l15.c_str());
}

CompensationJob seed_job_with_limits() {
  CompensationJob job = quell::testing::load_seed_job("seed_butterfly_job.json");
  job.limits.command.velocity() = kL1;
  job.limits.command.acceleration() = kL2;
  return job;
}

std::string limits_held(const Outcome& o) {
  double v = 0, a = 0;
  for (const auto& ax : o.axes)
    v = std::max(v, ax.command_peak.velocity), a = std::max(a, ax.command_peak.acceleration);
  const bool vok = v <= kL1 * (1 + 1e-6), aok = a <= kL2 * (1 + 1e-6);
  if (vok && aok) return "yes";
  std::string s = "no:";
  if (!vok) s += fmt(" v %.2f×", v / kL1);
  if (!aok) s += fmt(" a %.2f×", a / kL2);
  return s;
}

double peak(const Outcome& o, bool velocity) {
  double p = 0;
  for (const auto& ax : o.axes)
    p = std::max(p, velocity ? ax.command_peak.velocity : ax.command_peak.acceleration);
  return p;
}

/// Table 1: every method on `job` (exact model), in µm.
std::vector<Outcome> table1(const char* title, const CompensationJob& job) {
  std::printf("%s\n\n", title);
  std::printf(
      "| method | X RMS | X max | Y RMS | Y max | contour RMS | contour max | "
      "peak v [mm/s] | peak a [mm/s²] | limits held |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|---|\n");
  std::vector<Outcome> rows;
  for (const Method& m : quell::bench::standard_methods(kLimited)) {
    const Outcome o = quell::bench::run_method(m, job);
    if (!o.ok) {
      std::printf("| %s | failed: %s |||||||||\n", m.name.c_str(), o.message.c_str());
    } else {
      std::printf("| %s | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.1f | %.0f | %s |\n",
                  m.name.c_str(), 1e3 * o.axes[0].rms_error, 1e3 * o.axes[0].max_error,
                  1e3 * o.axes[1].rms_error, 1e3 * o.axes[1].max_error, 1e3 * o.contour_rms,
                  1e3 * o.contour_max, peak(o, true), peak(o, false), limits_held(o).c_str());
    }
    rows.push_back(o);
  }
  std::printf(
      "\nErrors in µm, on the Table 1 plants (exact model). Peaks: max over both axes; "
      "FBS from the spline (exact), the others by central differences. FBS limited: "
      "W = %d, B = %d samples.\n\n",
      kLimited.window_samples, kLimited.commit_samples);
  return rows;
}

struct Timed {
  Outcome o;
  double cpu_ms = 0, solve_ms = 0;  // medians
};

Timed timed_fbs(const CompensationJob& job, const Lookahead& la, int runs) {
  const Method m{.name = "FBS", .kind = Method::Kind::kFbs, .lookahead = la};
  std::vector<double> cpu, wall;
  Timed t;
  for (int i = 0; i < runs; ++i) {
    t.o = quell::bench::run_method(m, job);
    cpu.push_back(t.o.command_cpu_ms);
    wall.push_back(t.o.solve_ms);
  }
  std::sort(cpu.begin(), cpu.end());
  std::sort(wall.begin(), wall.end());
  t.cpu_ms = cpu[cpu.size() / 2];
  t.solve_ms = wall[wall.size() / 2];
  return t;
}

/// Table 2: full vs limited look-ahead on both jobs. Returns {full, limited W2000} of the seed.
std::pair<Timed, Timed> table2(const CompensationJob& seed, const CompensationJob& at_limits,
                               int runs) {
  std::printf("### Table 2: full against limited look-ahead (patent Table 2)\n\n");
  std::printf(
      "| path | look-ahead | X RMS [µm] | Y RMS [µm] | X max [µm] | Y max [µm] | "
      "compensate CPU [ms] | solve [ms, wall] |\n");
  std::printf("|---|---|---:|---:|---:|---:|---:|---:|\n");
  std::printf(
      "| patent (its FIG. 10 path, its Table 2) | complete | 6.8 | 2.5 | "
      "44.5 | 14.3 | — | 65,150 |\n");
  std::printf(
      "| patent (its FIG. 10 path, its Table 2) | limited (window not given) | 6.8 | 2.5 | 44.5 | "
      "14.3 | "
      "— | 3,747 |\n");
  const Lookahead settings[] = {
      {}, kLimited, {LookaheadMode::kLimited, 1500, 500}, {LookaheadMode::kLimited, 4000, 2000}};
  std::pair<Timed, Timed> out;
  for (const auto& [name, job] : {std::pair<const char*, const CompensationJob*>{"seed", &seed},
                                  {"at the limits", &at_limits}}) {
    for (const Lookahead& la : settings) {
      const Timed t = timed_fbs(*job, la, runs);
      const std::string label = la.mode == LookaheadMode::kFull
                                    ? std::string("full")
                                    : "limited W " + std::to_string(la.window_samples) + ", B " +
                                          std::to_string(la.commit_samples);
      if (!t.o.ok) {
        std::printf("| %s | %s | failed: %s ||||||\n", name, label.c_str(), t.o.message.c_str());
        continue;
      }
      std::printf("| %s | %s | %.2f | %.2f | %.2f | %.2f | %.1f | %.1f |\n", name, label.c_str(),
                  1e3 * t.o.axes[0].rms_error, 1e3 * t.o.axes[1].rms_error,
                  1e3 * t.o.axes[0].max_error, 1e3 * t.o.axes[1].max_error, t.cpu_ms, t.solve_ms);
      if (job == &seed && la.mode == LookaheadMode::kFull) out.first = t;
      if (job == &seed && la.window_samples == kLimited.window_samples &&
          la.commit_samples == kLimited.commit_samples)
        out.second = t;
    }
  }
  std::printf(
      "\nBoth paths under L1 = 100 mm/s, L2 = 8000 mm/s² (command). Times: median of "
      "%d runs, 2 axes; CPU of the whole compensate() call (basis, solve, metrics, "
      "contour), wall of solver.solve_ms. The patent's times are from its own "
      "(unstated) implementation and machine.\n\n",
      runs);
  return out;
}

/// Table 3: the controller's model perturbed, the truth unchanged.
void table3(const CompensationJob& seed) {
  struct Case {
    const char* label;
    double f, z;
  };
  const Case cases[] = {{"exact", 1, 1},
                        {"f −5 %, ζ −30 %", 0.95, 0.7},
                        {"f −5 %, ζ +30 %", 0.95, 1.3},
                        {"f +5 %, ζ −30 %", 1.05, 0.7},
                        {"f +5 %, ζ +30 %", 1.05, 1.3}};
  std::vector<quell::PlantModel> truth;
  for (const auto& a : seed.axes) truth.push_back(a.plant);
  std::printf("### Table 3: robustness to model error\n\n");
  double uncompensated = 0;
  std::printf("| method (model →) |");
  for (const Case& c : cases) std::printf(" %s |", c.label);
  std::printf(" worst / exact | worst / uncompensated |\n|---|");
  for (std::size_t i = 0; i <= std::size(cases) + 1; ++i) std::printf("---:|");
  std::printf("\n");
  for (const Method& m : quell::bench::standard_methods(kLimited)) {
    std::printf("| %s |", m.name.c_str());
    double exact = 0, worst = 0;
    for (const Case& c : cases) {
      CompensationJob model = seed;
      for (auto& a : model.axes)
        a.plant = quell::bench::perturbed(std::get<quell::ModalModel>(a.plant), c.f, c.z);
      const Outcome o = quell::bench::run_method(m, model, truth);
      if (!o.ok) {
        std::printf(" failed |");
        continue;
      }
      std::printf(" %.1f / %.1f / %.1f |", 1e3 * o.axes[0].rms_error, 1e3 * o.axes[1].rms_error,
                  1e3 * o.contour_rms);
      if (c.f == 1 && c.z == 1) exact = o.contour_rms;
      worst = std::max(worst, o.contour_rms);
    }
    if (m.kind == Method::Kind::kUncompensated) uncompensated = exact;
    std::printf(" %.1f× | %.2f |\n", worst / exact, worst / uncompensated);
  }
  std::printf(
      "\nCells: X RMS / Y RMS / contour RMS, µm, on the true (Table 1) plants; the "
      "commands come from the model in the column: every mode's natural frequency "
      "scaled (residues scaled with it, so each mode keeps its static gain) and every "
      "damping ratio scaled. Seed path, L1 = 100 mm/s, L2 = 8000 mm/s²; last column: "
      "worst contour RMS over the four wrong models / exact model, and / uncompensated "
      "contour RMS.\n\n");
}

/// Table 3b: FBS alone against the size of each model error separately.
void table3b(const CompensationJob& seed) {
  std::vector<quell::PlantModel> truth;
  for (const auto& a : seed.axes) truth.push_back(a.plant);
  std::printf("### Table 3b: FBS (full look-ahead) against one model error at a time\n\n");
  std::printf("| model | X RMS [µm] | Y RMS [µm] | contour RMS [µm] |\n|---|---:|---:|---:|\n");
  const Method fbs{.name = "FBS", .kind = Method::Kind::kFbs};
  const std::pair<double, double> cases[] = {{0.95, 1},  {0.98, 1}, {0.99, 1}, {0.995, 1},
                                             {1.005, 1}, {1.01, 1}, {1.02, 1}, {1.05, 1},
                                             {1, 0.7},   {1, 0.9},  {1, 1.1},  {1, 1.3}};
  for (const auto& [f, z] : cases) {
    CompensationJob model = seed;
    for (auto& a : model.axes)
      a.plant = quell::bench::perturbed(std::get<quell::ModalModel>(a.plant), f, z);
    const Outcome o = quell::bench::run_method(fbs, model, truth);
    const std::string label =
        f != 1 ? fmt("f %+.1f %%", 100 * (f - 1)) : fmt("ζ %+.0f %%", 100 * (z - 1));
    if (!o.ok) {
      std::printf("| %s | failed: %s |||\n", label.c_str(), o.message.c_str());
      continue;
    }
    std::printf("| %s | %.2f | %.2f | %.2f |\n", label.c_str(), 1e3 * o.axes[0].rms_error,
                1e3 * o.axes[1].rms_error, 1e3 * o.contour_rms);
  }
  std::printf(
      "\nSame setting as table 3: every mode of both axes changed the same way, the "
      "truth is Table 1.\n\n");
}

/// Table 4 and the CSV for the plot.
std::vector<quell::bench::ScalingResult> table4(const std::string& self, bool quick,
                                                const std::string& csv) {
  using quell::bench::ScalingCase;
  std::vector<ScalingCase> cases;
  const std::vector<long> lengths =
      quick ? std::vector<long>{1000, 10000}
            : std::vector<long>{1000, 3000, 10000, 30000, 100000, 300000, 1000000};
  for (long n : lengths) {
    cases.push_back({n, 200, 0, 0});
    cases.push_back({n, 200, kLimited.window_samples, kLimited.commit_samples});
  }
  const long cp_samples = quick ? 10000 : 100000;
  const std::vector<double> spacings =
      quick ? std::vector<double>{500, 100} : std::vector<double>{1000, 500, 200, 100, 50, 20};
  for (double h : spacings) {
    if (h == 200 && !quick) continue;  // already in the length sweep
    const long w = std::max<long>(2000, static_cast<long>(10 * h));
    cases.push_back({cp_samples, h, 0, 0});
    cases.push_back({cp_samples, h, w, w / 2});
  }
  std::printf("### Table 4: scaling (one axis, seed X plant, no limits)\n\n");
  std::printf(
      "| samples | knot spacing | control points | look-ahead | compensate CPU [ms] | "
      "solve [ms, wall] | peak RSS [MB] |\n");
  std::printf("|---:|---:|---:|---|---:|---:|---:|\n");
  std::vector<quell::bench::ScalingResult> results;
  std::ofstream out;
  if (!csv.empty()) {
    out.open(csv);
    out << "samples,knot_spacing,control_points,lookahead,window,commit,ok,cpu_ms,solve_ms,"
           "base_rss_mb,peak_rss_mb\n";
  }
  double base = 0;
  for (const ScalingCase& c : cases) {
    const auto r = quell::bench::run_scaling_case(self, c, quick ? 120 : 900);
    const std::string la = c.window_samples == 0 ? "full"
                                                 : "limited W " + std::to_string(c.window_samples) +
                                                       ", B " + std::to_string(c.commit_samples);
    if (r.ok) {
      std::printf("| %ld | %g | %d | %s | %.1f | %.1f | %.1f |\n", c.samples,
                  c.knot_spacing_samples, r.control_points, la.c_str(), r.cpu_ms, r.solve_ms,
                  r.peak_rss_mb);
      base = r.base_rss_mb;
    } else {
      std::printf("| %ld | %g | — | %s | %s ||| \n", c.samples, c.knot_spacing_samples, la.c_str(),
                  r.message.c_str());
    }
    if (out)
      out << c.samples << ',' << c.knot_spacing_samples << ',' << r.control_points << ','
          << (c.window_samples == 0 ? "full" : "limited") << ',' << c.window_samples << ','
          << c.commit_samples << ',' << (r.ok ? 1 : 0) << ',' << r.cpu_ms << ',' << r.solve_ms
          << ',' << r.base_rss_mb << ',' << r.peak_rss_mb << '\n';
    results.push_back(r);
  }
  std::printf(
      "\nEach row is one child process (peak RSS: its VmHWM after the solve; the program "
      "itself "
      "accounts for %.1f MB before the job is built). Path: the seed butterfly "
      "formula with one turn per second of trajectory (same angular speed profile), "
      "10 kHz. Limited look-ahead W = max(2000, 10 × spacing), B = W / 2.\n\n",
      base);
  return results;
}

void run_checks(const CompensationJob& seed, const std::vector<Outcome>& t1a,
                const std::vector<Outcome>& t1b, const std::pair<Timed, Timed>& t2,
                const std::vector<quell::bench::ScalingResult>& t4) {
  std::printf("### Checks\n\n");
  // The C++ path is the script's path.
  const auto p = quell::bench::butterfly(10001, 1.0, quell::bench::seed_scale());
  const double dx = (p.x - seed.axes[0].desired).cwiseAbs().maxCoeff();
  const double dy = (p.y - seed.axes[1].desired).cwiseAbs().maxCoeff();
  check(std::max(dx, dy) < 1e-9,
        fmt("C++ butterfly = seed_butterfly_job.json (max diff %.2g mm)", std::max(dx, dy)),
        "tests/data/make_seed_job.py wrote the JSON from the same formula");
  // FBS without limits against the independent dense reference.
  const Method nolim{.name = "FBS", .kind = Method::Kind::kFbs, .limits = false};
  const Outcome free = quell::bench::run_method(nolim, seed);
  const double ref = quell::testing::reference()["seed_butterfly"]["contour"]["rms_error"];
  check(free.ok && std::abs(free.contour_rms - ref) <= 1e-6 * ref,
        fmt("FBS full, no limits: contour RMS %.9g mm vs reference %.9g mm", free.contour_rms, ref),
        "tests/reference/fbs_reference.json (numpy/scipy, fbs_reference.py)");
  // Reduction factors.
  const Outcome& none = t1a.front();
  const Outcome& fbs = t1a[t1a.size() - 2];
  for (int a = 0; a < 2; ++a)
    check(fbs.ok && none.axes[a].rms_error >= 100 * fbs.axes[a].rms_error,
          fmt("axis %s: FBS full reduces RMS %.0f×, at least 100×", seed.axes[a].name.c_str(),
              none.axes[a].rms_error / fbs.axes[a].rms_error),
          "README 'Results on the seed' (176× X, 375× Y, 213× contour)");
  check(
      fbs.ok && none.contour_rms >= 100 * fbs.contour_rms,
      fmt("contour: FBS full reduces RMS %.0f×, at least 100×", none.contour_rms / fbs.contour_rms),
      "README 'Results on the seed'");
  // Every baseline tracks worse than FBS on the exact model.
  for (std::size_t i = 1; i + 2 < t1a.size(); ++i)
    check(t1a[i].contour_rms > fbs.contour_rms,
          fmt("table 1a %s: contour RMS %.3g mm > FBS %.3g mm",
              quell::bench::standard_methods(kLimited)[i].name.c_str(), t1a[i].contour_rms,
              fbs.contour_rms),
          "compare_test AllBaselinesOnTheSmallSeedJobTrackWorseThanFbs (same claim)");
  // Limits hold for FBS on both paths.
  for (const auto* t : {&t1a, &t1b})
    for (std::size_t i = t->size() - 2; i < t->size(); ++i)
      check((*t)[i].ok && limits_held((*t)[i]) == "yes",
            std::string("table 1") + (t == &t1a ? "a " : "b ") +
                (i + 1 == t->size() ? "FBS limited" : "FBS full") +
                fmt(" holds L1, L2: peak v %.6g mm/s, a %.6g mm/s²", peak((*t)[i], true),
                    peak((*t)[i], false)),
            "patent: L1 = 100 mm/s, L2 = 8000 mm/s²; core guarantees 1e-9 relative");
  // Limited look-ahead tracks as full look-ahead.
  for (int a = 0; a < 2; ++a) {
    const double full = t2.first.o.axes[a].rms_error, lim = t2.second.o.axes[a].rms_error;
    check(t2.second.o.ok && std::abs(lim - full) <= 0.02 * full,
          fmt("axis %s: limited RMS %.4g within 2 %% of full %.4g", seed.axes[a].name.c_str(), lim,
              full),
          "patent Table 2 (identical errors); README 'Benchmarks' (within 0.6 %)");
  }
  // Every scaling case ran, or the core refused it with its clear ill-conditioning error (knot
  // spans so short that the plant filters the basis to rank deficiency); never a crash,
  // timeout or other failure.
  for (const auto& r : t4)
    check(r.ok || r.message.rfind("fail ill_conditioned", 0) == 0,
          "scaling " + std::to_string(r.c.samples) + " samples, spacing " +
              fmt("%g", r.c.knot_spacing_samples) + (r.c.window_samples ? ", limited" : ", full") +
              ": " + (r.ok ? "ran" : r.message),
          "table 4; ARCHITECTURE: bad input gets a clear error");
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (!args.empty() && args[0] == "--child" && args.size() == 7)
    return quell::bench::run_scaling_child({std::stol(args[1]), std::stod(args[2]),
                                            std::stol(args[3]), std::stol(args[4]),
                                            std::stod(args[5]), std::stod(args[6])});
  bool quick = false, checks = false, scaling = true;
  std::string csv;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--quick") {
      quick = true;
    } else if (args[i] == "--check") {
      checks = true;
    } else if (args[i] == "--no-scaling") {
      scaling = false;
    } else if (args[i] == "--csv" && i + 1 < args.size()) {
      csv = args[++i];
    } else {
      std::fprintf(stderr, "usage: %s [--quick] [--check] [--csv FILE] [--no-scaling]\n", argv[0]);
      return 2;
    }
  }
  print_machine();
  const CompensationJob seed = seed_job_with_limits();
  const CompensationJob at_limits = quell::testing::load_seed_job("seed_butterfly_limits_job.json");
  const auto t1a = table1(
      "### Table 1a: the seed butterfly (tests/data/seed_butterfly_job.json) under the patent's "
      "limits",
      seed);
  const auto t1b = table1(
      "### Table 1b: the butterfly traversed further, the desired at the limits "
      "(tests/data/seed_butterfly_limits_job.json)",
      at_limits);
  const auto t2 = table2(seed, at_limits, quick ? 1 : 5);
  table3(seed);
  table3b(seed);
  std::vector<quell::bench::ScalingResult> t4;
  if (scaling) t4 = table4("/proc/self/exe", quick, csv);
  if (checks) run_checks(seed, t1a, t1b, t2, t4);
  if (checks && failures > 0) {
    std::printf("\n%d check(s) failed\n", failures);
    return 1;
  }
  return 0;
}
