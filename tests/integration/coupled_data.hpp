// The coupled-axes test data shared by the REST tests of claim 11: the H-frame job of
// tests/data/coupled and the reference JSONs of tests/reference (coupled_reference.py,
// mimo_frf_reference.py).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "server_process.hpp"

namespace quell::testing {

inline nlohmann::json hframe_job() {
  return nlohmann::json::parse(read_text(kSharedTestData / "coupled" / "hframe_job.json"));
}

/// tests/reference/<name>, e.g. "coupled_reference.json".
inline nlohmann::json reference_json(const std::string& name) {
  return nlohmann::json::parse(read_text(kSharedTestData.parent_path() / "reference" / name));
}

}  // namespace quell::testing
