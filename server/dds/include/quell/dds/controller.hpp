// The controller side of contract C6: what a machine controller links to talk to Quell over
// DDS (used by server/examples and the tests). Thread-safe.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "quell.h"
#include "quell/dds/participant.hpp"

namespace quell::dds {

struct ControllerOptions {
  /// Read the answer topics through the content filter "requester = <own GUID prefix>" (see
  /// quell.idl): only this controller's answers arrive. false: every answer on the domain
  /// arrives (as for a client without filters) and is sorted by key here.
  bool content_filter = true;
};

class Controller {
 public:
  /// Joins the domain with readers for results and commands and writers for the rest.
  explicit Controller(const DdsConfig& config, ControllerOptions options = {});
  ~Controller();
  Controller(const Controller&) = delete;
  Controller& operator=(const Controller&) = delete;

  /// The GUID prefix of this controller's participant as answers carry it in `requester`.
  std::string requester_id() const;

  /// Samples the answer readers took so far (valid ones, whoever they were for).
  struct Deliveries {
    std::uint64_t results = 0;
    std::uint64_t commands = 0;
    std::uint64_t measurement_statuses = 0;
  };
  Deliveries deliveries() const;

  /// Waits until a service's readers and writers are matched (all the topics a controller
  /// talks on): false at the timeout.
  bool wait_for_service(std::chrono::milliseconds timeout);

  /// Publishes a plant and waits until the service has acknowledged it (then it is stored,
  /// or refused with a log line): false at the timeout.
  bool publish_plant(const PlantModel& plant, std::chrono::milliseconds timeout);

  /// Publishes a request (false if the write failed).
  bool send_request(const CompensationRequest& request);
  /// The result for `request_id`, waiting up to `timeout`.
  std::optional<CompensationResult> wait_for_result(const std::string& request_id,
                                                    std::chrono::milliseconds timeout);

  bool send_segment(const TrajectorySegment& segment);
  /// The next command segment of `stream_id` in arrival order, waiting up to `timeout`;
  /// `arrived` (if given) is set to when its sample reached this process's DDS listener.
  std::optional<CommandSegment> next_command(
      const std::string& stream_id, std::chrono::milliseconds timeout,
      std::chrono::steady_clock::time_point* arrived = nullptr);

  /// Publishes measured outputs of a learning stream (false if the write failed).
  bool send_measurement(const MeasurementSegment& segment);
  /// The next refusal of a measurement of `stream_id` (the service answers refusals only).
  std::optional<MeasurementStatus> next_measurement_status(const std::string& stream_id,
                                                           std::chrono::milliseconds timeout);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace quell::dds
