#include "quell/dds/controller.hpp"

#include <atomic>
#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>

#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "quell/dds/match_tracker.hpp"

namespace quell::dds {

namespace fdds = eprosima::fastdds::dds;

namespace {

// Counts matched writers of a reader, and hands received samples to a callback.
template <typename T>
class Inbound : public fdds::DataReaderListener {
 public:
  explicit Inbound(std::function<void(T)> deliver) : deliver_(std::move(deliver)) {}

  void on_data_available(fdds::DataReader* reader) override {
    T sample;
    fdds::SampleInfo info;
    while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) {
        ++taken_;
        deliver_(std::move(sample));
      }
      sample = T();
    }
  }
  std::uint64_t taken() const { return taken_; }
  void on_subscription_matched(fdds::DataReader*,
                               const fdds::SubscriptionMatchedStatus& info) override {
    {
      const std::lock_guard lock(mutex_);
      matched_ = info.current_count;
    }
    changed_.notify_all();
  }
  bool wait_matched(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    return changed_.wait_for(lock, timeout, [&] { return matched_ > 0; });
  }

 private:
  std::function<void(T)> deliver_;
  std::atomic<std::uint64_t> taken_{0};
  std::mutex mutex_;
  std::condition_variable changed_;
  int matched_ = 0;
};

}  // namespace

struct Controller::Impl {
  std::mutex mutex;
  std::condition_variable arrived;
  std::map<std::string, CompensationResult> results;
  struct Arrived {
    CommandSegment segment;
    std::chrono::steady_clock::time_point at;
  };
  std::map<std::string, std::deque<Arrived>> commands;

  Inbound<CompensationResult> result_listener{[this](CompensationResult result) {
    {
      const std::lock_guard lock(mutex);
      const std::string id = result.request_id();
      results[id] = std::move(result);
    }
    arrived.notify_all();
  }};
  Inbound<CommandSegment> command_listener{[this](CommandSegment segment) {
    const auto now = std::chrono::steady_clock::now();
    {
      const std::lock_guard lock(mutex);
      const std::string id = segment.stream_id();
      commands[id].push_back({std::move(segment), now});
    }
    arrived.notify_all();
  }};
  std::map<std::string, std::deque<MeasurementStatus>> statuses;
  Inbound<MeasurementStatus> status_listener{[this](MeasurementStatus status) {
    {
      const std::lock_guard lock(mutex);
      const std::string id = status.stream_id();
      statuses[id].push_back(std::move(status));
    }
    arrived.notify_all();
  }};
  MatchTracker plant_matches, request_matches, segment_matches, measurement_matches;

  Impl(const DdsConfig& config, ControllerOptions options) : participant(config) {
    requester = guid_prefix_hex(participant.guid_prefix());
    // One fixed filter for all of this controller's requests and streams: nothing to update
    // (and race) as streams open.
    const auto answers = [&](Topic topic, fdds::DataReaderListener* listener) {
      if (options.content_filter) {
        participant.filtered_reader(topic, listener, "requester = %0", {"'" + requester + "'"});
      } else {
        participant.reader(topic, listener);
      }
    };
    answers(Topic::kResults, &result_listener);
    answers(Topic::kCommands, &command_listener);
    plant_writer = participant.writer(Topic::kPlants, &plant_matches);
    request_writer = participant.writer(Topic::kRequests, &request_matches);
    segment_writer = participant.writer(Topic::kTrajectory, &segment_matches);
    answers(Topic::kMeasurementStatus, &status_listener);
    measurement_writer = participant.writer(Topic::kMeasurements, &measurement_matches);
  }

  Participant participant;  // after the listeners: deleted before them
  fdds::DataWriter* plant_writer = nullptr;
  fdds::DataWriter* request_writer = nullptr;
  fdds::DataWriter* segment_writer = nullptr;
  fdds::DataWriter* measurement_writer = nullptr;
  std::string requester;
};

Controller::Controller(const DdsConfig& config, ControllerOptions options)
    : impl_(std::make_unique<Impl>(config, options)) {}
Controller::~Controller() = default;

std::string Controller::requester_id() const {
  return impl_->requester;
}

Controller::Deliveries Controller::deliveries() const {
  return {.results = impl_->result_listener.taken(),
          .commands = impl_->command_listener.taken(),
          .measurement_statuses = impl_->status_listener.taken()};
}

bool Controller::wait_for_service(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  const auto left = [&] {
    return std::chrono::duration_cast<std::chrono::milliseconds>(std::max(
        deadline - std::chrono::steady_clock::now(), std::chrono::steady_clock::duration{}));
  };
  return impl_->result_listener.wait_matched(left()) &&
         impl_->command_listener.wait_matched(left()) &&
         impl_->plant_matches.wait_for_count(1, left()) &&
         impl_->request_matches.wait_for_count(1, left()) &&
         impl_->segment_matches.wait_for_count(1, left()) &&
         impl_->status_listener.wait_matched(left()) &&
         impl_->measurement_matches.wait_for_count(1, left());
}

bool Controller::publish_plant(const PlantModel& plant, std::chrono::milliseconds timeout) {
  // write() does not modify the sample; a copy of a large one would cost latency.
  if (!impl_->plant_writer->write(const_cast<PlantModel*>(&plant))) return false;
  const auto ms = timeout.count();
  return impl_->plant_writer->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(
             static_cast<int32_t>(ms / 1000), static_cast<uint32_t>((ms % 1000) * 1'000'000))) ==
         ReturnCode_t::RETCODE_OK;
}

bool Controller::send_request(const CompensationRequest& request) {
  return impl_->request_writer->write(const_cast<CompensationRequest*>(&request));
}

std::optional<CompensationResult> Controller::wait_for_result(const std::string& request_id,
                                                              std::chrono::milliseconds timeout) {
  std::unique_lock lock(impl_->mutex);
  if (!impl_->arrived.wait_for(lock, timeout,
                               [&] { return impl_->results.count(request_id) != 0; })) {
    return std::nullopt;
  }
  CompensationResult result = std::move(impl_->results[request_id]);
  impl_->results.erase(request_id);
  return result;
}

bool Controller::send_segment(const TrajectorySegment& segment) {
  return impl_->segment_writer->write(const_cast<TrajectorySegment*>(&segment));
}

std::optional<CommandSegment> Controller::next_command(
    const std::string& stream_id, std::chrono::milliseconds timeout,
    std::chrono::steady_clock::time_point* arrived) {
  std::unique_lock lock(impl_->mutex);
  auto& queue = impl_->commands[stream_id];
  if (!impl_->arrived.wait_for(lock, timeout, [&] { return !queue.empty(); })) return std::nullopt;
  CommandSegment segment = std::move(queue.front().segment);
  if (arrived) *arrived = queue.front().at;
  queue.pop_front();
  return segment;
}

bool Controller::send_measurement(const MeasurementSegment& segment) {
  return impl_->measurement_writer->write(const_cast<MeasurementSegment*>(&segment));
}

std::optional<MeasurementStatus> Controller::next_measurement_status(
    const std::string& stream_id, std::chrono::milliseconds timeout) {
  std::unique_lock lock(impl_->mutex);
  auto& queue = impl_->statuses[stream_id];
  if (!impl_->arrived.wait_for(lock, timeout, [&] { return !queue.empty(); })) return std::nullopt;
  MeasurementStatus status = std::move(queue.front());
  queue.pop_front();
  return status;
}

}  // namespace quell::dds
