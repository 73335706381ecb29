// Shared by the DDS tests: child programs, domain ids, controller configuration, jobs.
#pragma once

#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "quell/dds/controller.hpp"
#include "server_process.hpp"

namespace quell::testing {

struct ProgramRun {
  int exit_code = -1;  ///< -1: did not finish in time (killed)
  std::string out;
  std::string err;
};

/// Runs `program args...` to completion (killed after `timeout`).
ProgramRun run_program(const std::string& program, const std::vector<std::string>& args,
                       std::chrono::seconds timeout = std::chrono::seconds(60));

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
