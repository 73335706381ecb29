// Command line of quell-controller.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "quell/dds/participant.hpp"

namespace quell::examples {

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct ControllerOptions {
  dds::DdsConfig dds;
  std::filesystem::path job;  ///< C2 job: its axes, plants and sample time
  std::optional<std::filesystem::path> request_output;  ///< --request: one request, C3 here
  std::filesystem::path csv;         ///< stream mode: sample, t, desired and command per axis
  std::filesystem::path stats_json;  ///< stream mode: latency statistics as JSON
  std::string stream_id = "quell-controller";
  std::string options_json;  ///< stream settings (TrajectorySegment.options_json)
  long degree = 0;           ///< typed look-ahead (0: the service's default)
  long knot_spacing_samples = 0;
  long window_samples = 0;
  long commit_samples = 0;
  long segment_samples = 100;
  double rate_hz = 10'000;        ///< pacing of the samples; 0: as fast as possible
  int streams = 1;                ///< concurrent streams of the same path
  long stop_after_segments = -1;  ///< leave without the end segment after this many
  double wait_s = 10;             ///< for the service and for each reply
  /// --simulate-plant: true plants (C1, or {"plants": [...]} by axis) that execute the command.
  std::optional<std::filesystem::path> simulate_plant;
  double noise_std = 0;          ///< --noise: measurement noise, position units
  long delay_samples = 0;        ///< --delay-samples: measurement delay
  std::uint64_t noise_seed = 1;  ///< --noise-seed
  /// --rest HOST:PORT: a learning series over REST instead of DDS (needs --simulate-plant).
  std::optional<std::string> rest;
  int runs = 5;                        ///< --runs: learning runs after run 0 (REST)
  bool report_delay = false;           ///< --report-delay: measurements give --delay-samples
  std::vector<std::string> plant_ids;  ///< --plant-ids A,B: run 0 uses these stored plants
  std::optional<std::filesystem::path> series_json;  ///< --series-json: per-run report
};

/// Throws UsageError.
ControllerOptions parse_controller_options(std::span<const std::string> args);
std::string controller_usage();

}  // namespace quell::examples
