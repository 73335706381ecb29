// The H-frame job of tests/data/coupled (coupled_reference.py wrote it), as a core job.
#pragma once

#include <string>

#include "quell/job.hpp"
#include "quell/mimo.hpp"
#include "reference.hpp"

namespace quell::testing {

/// The job file the script wrote, as a core job (no codec).
inline CompensationJob hframe_job() {
  const nlohmann::json j = read_json(std::string(QUELL_TEST_DATA_DIR) + "/coupled/hframe_job.json");
  CompensationJob job;
  job.sample_time_s = j.at("sample_time_s");
  for (const auto& a : j.at("axes"))
    job.axes.push_back({a.at("name"), to_vector(a.at("desired")), {}, {}});
  const auto& model = j.at("coupled")[0].at("plant").at("model");
  MimoStateSpaceModel ss{to_matrix(model.at("a")), to_matrix(model.at("b")),
                         to_matrix(model.at("c")), to_matrix(model.at("d")), std::nullopt};
  job.coupled.push_back({{"x", "y"}, ss});
  job.spline.degree = j.at("spline").at("degree");
  job.spline.control_points = j.at("spline").at("control_points").get<int>();
  return job;
}

}  // namespace quell::testing
