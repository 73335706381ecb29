// Publishes replies (results, command segments) once the requester's reader is matched.
#pragma once

#include <chrono>
#include <mutex>
#include <set>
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
  /// A participant whose reader did not appear within the wait is not waited for again: a
  /// publisher without a reply reader must not hold up the replies to everyone else.
  template <typename Sample>
  void publish(Sample& sample, const eprosima::fastrtps::rtps::GuidPrefix_t& to, bool wait,
               const char* what, const std::string& key) {
    if (wait && !gave_up_on(to) && !matches_.wait_for(to, match_wait_)) {
      {
        const std::lock_guard lock(mutex_);
        gave_up_.insert(to);
      }
      service::log_line("warning", {{"event", "dds_reader_missing"}, {what, key}});
    }
    sample.requester(guid_prefix_hex(to));  // what the requester's content filter selects
    if (!writer_->write(&sample)) {
      service::log_line("error", {{"event", "dds_write_failed"}, {what, key}});
    }
  }

  /// Waits up to `timeout` until every matched reader has acknowledged every sample written
  /// (before the participant is deleted, so that the last answers are not lost with it).
  bool wait_acknowledged(std::chrono::milliseconds timeout) {
    const auto ms = timeout.count();
    return writer_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(
               static_cast<int32_t>(ms / 1000), static_cast<uint32_t>((ms % 1000) * 1'000'000))) ==
           ReturnCode_t::RETCODE_OK;
  }

  /// Whether publish(..., wait = true, ...) to `to` would not wait.
  bool matched(const eprosima::fastrtps::rtps::GuidPrefix_t& to) {
    return gave_up_on(to) || matches_.wait_for(to, std::chrono::milliseconds(0));
  }

 private:
  bool gave_up_on(const eprosima::fastrtps::rtps::GuidPrefix_t& to) {
    const std::lock_guard lock(mutex_);
    return gave_up_.count(to) != 0;
  }

  eprosima::fastdds::dds::DataWriter* writer_;
  MatchTracker& matches_;
  std::chrono::milliseconds match_wait_;
  std::mutex mutex_;
  std::set<eprosima::fastrtps::rtps::GuidPrefix_t> gave_up_;
};

}  // namespace quell::dds
