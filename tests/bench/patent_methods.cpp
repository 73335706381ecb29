#include "patent_methods.hpp"

#include <ctime>

#include "quell/filter.hpp"
#include "quell/metrics.hpp"

namespace quell::bench {

double process_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

std::vector<Method> standard_methods(const Lookahead& limited) {
  std::vector<Method> out;
  out.push_back({.name = "uncompensated", .kind = Method::Kind::kUncompensated});
  for (const auto& [type, name] : kShaperTypeNames)
    out.push_back({.name = std::string(name), .kind = Method::Kind::kShaper, .shaper = type});
  out.push_back({.name = "zpetc", .kind = Method::Kind::kZpetc});
  out.push_back({.name = "FBS full", .kind = Method::Kind::kFbs, .lookahead = {}});
  out.push_back({.name = "FBS limited", .kind = Method::Kind::kFbs, .lookahead = limited});
  return out;
}

ModalModel perturbed(const ModalModel& model, double frequency_factor, double damping_factor) {
  ModalModel out = model;
  for (Mode& m : out.modes) {
    m.frequency_hz *= frequency_factor;
    m.damping_ratio *= damping_factor;
    m.alpha *= frequency_factor * frequency_factor;
    m.beta *= frequency_factor;
  }
  return out;
}

Outcome run_method(const Method& method, const CompensationJob& model_job,
                   const std::vector<PlantModel>& truth) {
  const double ts = model_job.sample_time_s;
  const std::size_t axes = model_job.axes.size();
  Outcome out;
  out.axes.resize(axes);
  std::vector<Eigen::VectorXd> desired(axes);
  for (std::size_t a = 0; a < axes; ++a) desired[a] = model_job.axes[a].desired;

  const double start = process_cpu_ms();
  if (method.kind == Method::Kind::kFbs) {
    CompensationJob job = model_job;
    job.lookahead = method.lookahead;
    job.compare.clear();
    if (!method.limits) job.limits = {};
    const CompensationResult result = compensate(job);
    out.command_cpu_ms = process_cpu_ms() - start;
    out.solve_ms = result.solver.solve_ms;
    if (!result.succeeded()) {
      out.ok = false;
      out.message = std::string(to_string(result.solver.status)) + ": " + result.solver.message;
      return out;
    }
    for (std::size_t a = 0; a < axes; ++a) {
      out.commands.push_back(result.axes[a].command);
      desired[a] = result.axes[a].desired;  // with the settle hold, if any
      out.axes[a].command_peak = result.axes[a].metrics.command_peak;
    }
  } else {
    for (std::size_t a = 0; a < axes; ++a) {
      const LinearSystem model = to_state_space(model_job.axes[a].plant);
      switch (method.kind) {
        case Method::Kind::kUncompensated:
          out.commands.push_back(desired[a]);
          break;
        case Method::Kind::kShaper:
          out.commands.push_back(
              apply_shaper(shaper_for_plant(method.shaper, model), desired[a], ts));
          break;
        case Method::Kind::kZpetc:
          out.commands.push_back(zpetc_command(discretize_zoh(model, ts), desired[a]));
          break;
        case Method::Kind::kFbs:
          break;  // handled above
      }
    }
    out.command_cpu_ms = process_cpu_ms() - start;
    for (std::size_t a = 0; a < axes; ++a)
      out.axes[a].command_peak = finite_difference_peaks(out.commands[a], ts);
  }

  // The truth simulates the command.
  Eigen::MatrixXd path(desired[0].size(), static_cast<Eigen::Index>(axes));
  Eigen::MatrixXd points(path.rows(), path.cols());
  for (std::size_t a = 0; a < axes; ++a) {
    const PlantModel& plant = truth.empty() ? model_job.axes[a].plant : truth[a];
    const LinearSystem g = discretize_zoh(to_state_space(plant), ts);
    const Eigen::VectorXd y = baseline_output(g, desired[a], out.commands[a]);
    out.axes[a].rms_error = rms(desired[a] - y);
    out.axes[a].max_error = max_abs(desired[a] - y);
    path.col(static_cast<Eigen::Index>(a)) = desired[a];
    points.col(static_cast<Eigen::Index>(a)) = y;
  }
  if (axes >= 2) {
    const Eigen::VectorXd c = contour_errors(path, points);
    out.contour_rms = rms(c);
    out.contour_max = max_abs(c);
  }
  return out;
}

}  // namespace quell::bench
