// Loads the bundled seed jobs and the reference values of tests/reference/fbs_reference.py.
// Deliberately independent of the server's JSON codec: core tests must not trust it.
#pragma once

#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "quell/job.hpp"

namespace quell::testing {

inline nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  return nlohmann::json::parse(in);
}

inline const nlohmann::json& reference() {
  static const nlohmann::json ref =
      read_json(std::string(QUELL_REFERENCE_DIR) + "/fbs_reference.json");
  return ref;
}

inline Eigen::VectorXd to_vector(const nlohmann::json& a) {
  Eigen::VectorXd v(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) v(static_cast<Eigen::Index>(i)) = a[i].get<double>();
  return v;
}

/// Row-major nested arrays [[a00, a01], ...] (the C1 state-space matrices).
inline Eigen::MatrixXd to_matrix(const nlohmann::json& rows) {
  Eigen::MatrixXd m(rows.size(), rows.at(0).size());
  for (std::size_t r = 0; r < rows.size(); ++r)
    for (std::size_t c = 0; c < rows[r].size(); ++c)
      m(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = rows[r][c].get<double>();
  return m;
}

inline ModalModel modal_from(const nlohmann::json& model) {
  ModalModel m;
  for (const auto& mode : model.at("modes"))
    m.modes.push_back(
        {mode.at("frequency_hz"), mode.at("damping_ratio"), mode.at("alpha"), mode.at("beta")});
  return m;
}

/// A seed job file (modal plants inlined, uniform spline) as a core job.
inline CompensationJob load_seed_job(const std::string& file) {
  const nlohmann::json j = read_json(std::string(QUELL_TEST_DATA_DIR) + "/" + file);
  CompensationJob job;
  job.sample_time_s = j.at("sample_time_s");
  for (const auto& a : j.at("axes"))
    job.axes.push_back(
        {a.at("name"), to_vector(a.at("desired")), modal_from(a.at("plant").at("model"))});
  job.spline.degree = j.at("spline").at("degree");
  job.spline.control_points = j.at("spline").at("control_points").get<int>();
  if (j.contains("limits")) {
    const char* names[] = {"velocity", "acceleration", "jerk"};
    for (int r = 0; r < 3; ++r) {
      const auto& c = j.at("limits").at("command").at(names[r]);
      const auto& o = j.at("limits").at("output").at(names[r]);
      if (!c.is_null()) job.limits.command.by_order[r] = c.get<double>();
      if (!o.is_null()) job.limits.output.by_order[r] = o.get<double>();
    }
  }
  return job;
}

}  // namespace quell::testing
