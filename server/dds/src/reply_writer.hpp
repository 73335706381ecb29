// Publishes replies (results, command segments) once the requester's reader is matched.
#pragma once

#include <chrono>
#include <string>

#include <fastdds/dds/publisher/DataWriter.hpp>

#include "quell/dds/match_tracker.hpp"
#include "quell/service/log.hpp"

namespace quell::dds {

class ReplyWriter {
 public:
  ReplyWriter(eprosima::fastdds::dds::DataWriter* writer, MatchTracker& matches,
              std::chrono::milliseconds match_wait)
      : writer_(writer), matches_(matches), match_wait_(match_wait) {}

  /// Writes `sample`; with `wait`, first waits (bounded) until a reader of participant `to`
  /// is matched, since a volatile writer drops samples for readers it has not matched yet.
  /// `what` and `key` name the reply in log lines.
  template <typename Sample>
  void publish(Sample& sample, const eprosima::fastrtps::rtps::GuidPrefix_t& to, bool wait,
               const char* what, const std::string& key) {
    if (wait && !matches_.wait_for(to, match_wait_)) {
      service::log_line("warning", {{"event", "dds_reader_missing"}, {what, key}});
    }
    if (!writer_->write(&sample)) {
      service::log_line("error", {{"event", "dds_write_failed"}, {what, key}});
    }
  }

 private:
  eprosima::fastdds::dds::DataWriter* writer_;
  MatchTracker& matches_;
  std::chrono::milliseconds match_wait_;
};

}  // namespace quell::dds
