// The service side of contract C6: `quell serve --dds-domain N`.
//
// Requests go through the same job queue as REST (Service::submit_job), so a DDS job and a
// REST job with the same content give the same result; each result is published once its
// requester's reader is matched. Streams run on a few stream threads (never behind batch
// jobs), one core StreamingCompensator per axis. Plants published on quell/plants are stored
// like REST plants, under their plant_id. A stream that opted into online learning takes
// measured outputs on quell/measurements (refusals answered on quell/measurement_status); its
// model fits run on one low-priority thread.
#pragma once

#include <chrono>
#include <cstddef>
#include <memory>

#include "quell/dds/participant.hpp"
#include "quell/service/service.hpp"

namespace quell::dds {

struct DdsFrontOptions {
  std::chrono::milliseconds stream_timeout{10'000};  ///< a silent stream is closed after this
  int stream_threads = 2;                            ///< streams are spread over these
  std::size_t max_streams = 64;                      ///< open at once
  std::chrono::milliseconds match_wait{2'000};       ///< a reply waits this long for the reader
};

class DdsFront {
 public:
  /// Joins the domain and starts serving; throws std::runtime_error when DDS cannot start.
  DdsFront(const DdsConfig& config, service::Service& service, DdsFrontOptions options = {});
  /// Stops the threads and deletes the participant and all its entities.
  ~DdsFront();
  DdsFront(const DdsFront&) = delete;
  DdsFront& operator=(const DdsFront&) = delete;

  std::size_t open_streams() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace quell::dds
