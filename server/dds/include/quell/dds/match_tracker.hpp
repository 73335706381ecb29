// Which remote participants a writer has matched a reader of. A reply is only useful once the
// requester's reader is matched (volatile writers drop samples for readers not yet matched),
// and "matched" on the requester's side does not mean matched on ours.
#pragma once

#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <string>

#include <fastdds/rtps/common/Guid.h>
#include <fastdds/dds/publisher/DataWriterListener.hpp>

namespace quell::dds {

class MatchTracker : public eprosima::fastdds::dds::DataWriterListener {
 public:
  void on_publication_matched(
      eprosima::fastdds::dds::DataWriter* writer,
      const eprosima::fastdds::dds::PublicationMatchedStatus& info) override;

  /// Waits until a reader of participant `prefix` is matched; false at the timeout.
  bool wait_for(const eprosima::fastrtps::rtps::GuidPrefix_t& prefix,
                std::chrono::milliseconds timeout);
  /// Waits until at least `count` readers are matched; false at the timeout.
  bool wait_for_count(int count, std::chrono::milliseconds timeout);

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  std::map<eprosima::fastrtps::rtps::GuidPrefix_t, int> readers_;  ///< per participant
  int total_ = 0;
};

/// A GUID prefix as 24 lowercase hex digits, as answers carry it in `requester`.
std::string guid_prefix_hex(const eprosima::fastrtps::rtps::GuidPrefix_t& prefix);

/// The participant (GUID prefix) of the writer of a received sample.
eprosima::fastrtps::rtps::GuidPrefix_t writer_participant(
    const eprosima::fastrtps::rtps::InstanceHandle_t& publication_handle);

}  // namespace quell::dds
