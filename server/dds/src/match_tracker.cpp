#include "quell/dds/match_tracker.hpp"

#include <fastdds/rtps/common/InstanceHandle.h>

namespace quell::dds {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;

void MatchTracker::on_publication_matched(fdds::DataWriter*,
                                          const fdds::PublicationMatchedStatus& info) {
  const rtps::GuidPrefix_t prefix = rtps::iHandle2GUID(info.last_subscription_handle).guidPrefix;
  {
    const std::lock_guard lock(mutex_);
    if (info.current_count_change > 0) {
      ++readers_[prefix];
      ++total_;
    } else if (info.current_count_change < 0) {
      if (--readers_[prefix] <= 0) readers_.erase(prefix);
      --total_;
    }
  }
  changed_.notify_all();
}

bool MatchTracker::wait_for(const rtps::GuidPrefix_t& prefix, std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  return changed_.wait_for(lock, timeout, [&] { return readers_.count(prefix) != 0; });
}

bool MatchTracker::wait_for_count(int count, std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  return changed_.wait_for(lock, timeout, [&] { return total_ >= count; });
}

std::string guid_prefix_hex(const rtps::GuidPrefix_t& prefix) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string hex;
  hex.reserve(2 * rtps::GuidPrefix_t::size);
  for (const rtps::octet byte : prefix.value) {
    hex.push_back(kDigits[byte >> 4]);
    hex.push_back(kDigits[byte & 0xF]);
  }
  return hex;
}

rtps::GuidPrefix_t writer_participant(const rtps::InstanceHandle_t& publication_handle) {
  return rtps::iHandle2GUID(publication_handle).guidPrefix;
}

}  // namespace quell::dds
