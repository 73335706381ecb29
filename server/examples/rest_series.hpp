// quell-controller --rest: a learning series over REST on a simulated machine. Each run posts
// a job (run 0: the job file; run k: {"learn_from": run k-1 and its measurement}), executes the
// returned command on the true plants (SimulatedMachine), and posts the measured output back
// as a C7 measurement.
#pragma once

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "simulated_machine.hpp"

namespace quell::examples {

struct RestSeriesOptions {
  std::string host = "127.0.0.1";
  std::uint16_t port = 8080;
  std::filesystem::path job;  ///< C2 job of run 0
  /// Stored plants for run 0's axes, in order (replacing their inline plants): refined models
  /// then become new versions of them.
  std::vector<std::string> plant_ids;
  std::filesystem::path true_plants;  ///< --simulate-plant
  SimulationOptions simulation;       ///< noise, delay, seed
  int runs = 5;                       ///< learning runs after run 0
  bool send_delay = false;            ///< --report-delay: the measurement says its delay
  std::optional<std::filesystem::path> report_json;  ///< per run: ids and errors
  double wait_s = 120;                               ///< for each job to finish
  std::string token;  ///< bearer token of a tenant with read and submit ($QUELL_TOKEN)
};

/// Runs the series; prints one line per run to `log`. Returns 0, or 1 when a job or a
/// measurement was refused or failed (the reason is printed).
int run_rest_series(const RestSeriesOptions& options, std::ostream& log);

}  // namespace quell::examples
