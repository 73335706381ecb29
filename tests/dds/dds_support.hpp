// Shared by the DDS tests: child programs, domain ids, controller configuration, jobs.
#pragma once

#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "quell/dds/controller.hpp"
#include "run_program.hpp"
#include "server_process.hpp"

namespace quell::testing {

/// The loopback-only participant of proto/quell_qos.xml on `domain`.
dds::DdsConfig controller_config(int domain);

/// `quell serve` with DDS on `domain` (plus `args`).
std::vector<std::string> dds_serve_args(int domain, std::vector<std::string> args = {});

nlohmann::json load_job(const std::string& name);  ///< tests/data/<name>

/// Samples of a JSON array of numbers.
std::vector<double> doubles(const nlohmann::json& array);

/// fastrtps_* entries in /dev/shm now.
std::vector<std::string> shm_entries();

}  // namespace quell::testing
