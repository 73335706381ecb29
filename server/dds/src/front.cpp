#include "quell/dds/front.hpp"

#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <shared_mutex>
#include <string>

#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "dds_metrics.hpp"
#include "quell.h"
#include "quell/codec/json_codec.hpp"
#include "quell/dds/convert.hpp"
#include "quell/dds/match_tracker.hpp"
#include "quell/error.hpp"
#include "quell/service/log.hpp"
#include "reply_writer.hpp"
#include "request_handler.hpp"
#include "stream_router.hpp"

namespace quell::dds {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;

namespace {

// At shutdown: how long the last answers may take to be written, then to be acknowledged.
constexpr std::chrono::milliseconds kShutdownAnswers{3'000};
constexpr std::chrono::milliseconds kShutdownAcknowledgement{1'000};

// The next valid sample the reader holds, if any.
template <typename T>
bool take_valid(fdds::DataReader* reader, T& sample, fdds::SampleInfo& info) {
  while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
    if (info.valid_data) return true;
  }
  return false;
}

// Calls `on_sample` for every valid sample the reader holds.
template <typename T, typename F>
void take_all(fdds::DataReader* reader, F&& on_sample) {
  T sample;
  fdds::SampleInfo info;
  while (take_valid(reader, sample, info)) {
    on_sample(std::move(sample), info);
    sample = T();
  }
}

// A DataReaderListener from lambdas, with a gate: the handlers they call (the stream router,
// the request handler) are destroyed before the participant whose threads call back.
class Listener : public fdds::DataReaderListener {
 public:
  std::function<void(fdds::DataReader*)> data;
  std::function<void(const fdds::SubscriptionMatchedStatus&)> matched;

  void on_data_available(fdds::DataReader* reader) override {
    const std::shared_lock lock(gate_);
    if (open_ && data) data(reader);
  }
  void on_subscription_matched(fdds::DataReader*,
                               const fdds::SubscriptionMatchedStatus& info) override {
    const std::shared_lock lock(gate_);
    if (open_ && matched) matched(info);
  }

  /// Waits for a callback in progress; none runs after it returns.
  void close() {
    const std::unique_lock lock(gate_);
    open_ = false;
  }

 private:
  std::shared_mutex gate_;
  bool open_ = true;
};

// Stores a plant published on quell/plants, or logs why not (plants have no reply topic).
void store_plant(service::Service& service, const PlantModel& plant) {
  const std::string& id = plant.plant_id();
  try {
    if (id.empty()) throw InvalidInput("plant_id", "is required");
    if (id.size() > 256) throw InvalidInput("plant_id", "is longer than 256 bytes");
    service.plants().add(codec::plant_from_json(plant_to_c1(plant, "")), id);
    service::log_line("info", {{"event", "dds_plant_stored"}, {"plant", id}});
  } catch (const InvalidInput& error) {
    service::log_line("warning", {{"event", "dds_plant_refused"},
                                  {"plant", id},
                                  {"field", error.field()},
                                  {"message", error.problem()}});
  } catch (const std::exception& error) {
    service::log_line("error",
                      {{"event", "dds_plant_failed"}, {"plant", id}, {"message", error.what()}});
  }
}

}  // namespace

struct DdsFront::Impl {
  // Shared with the job manager's finish listener, which outlives this front.
  struct Inbox {
    std::mutex mutex;
    RequestHandler* requests = nullptr;
    Impl* front = nullptr;  ///< for /metrics
  };

  Impl(const DdsConfig& config, service::Service& service_in, DdsFrontOptions options)
      : service(service_in),
        participant(config),
        results(participant.writer(Topic::kResults, &result_matches), result_matches,
                options.match_wait),
        commands(participant.writer(Topic::kCommands, &command_matches), command_matches,
                 options.match_wait),
        measurement_status(participant.writer(Topic::kMeasurementStatus, &status_matches),
                           status_matches, options.match_wait),
        requests(service, results, metrics),
        streams(service, commands, measurement_status, metrics,
                {.stream_timeout = options.stream_timeout,
                 .threads = options.stream_threads,
                 .max_streams = options.max_streams}) {}

  void start();
  void stop();

  service::Service& service;
  std::shared_ptr<Inbox> inbox = std::make_shared<Inbox>();
  DdsMetrics metrics;
  // Listeners before the participant: its entities are deleted before their listeners.
  MatchTracker result_matches;
  MatchTracker command_matches;
  MatchTracker status_matches;
  Listener request_listener;
  Listener plant_listener;
  Listener trajectory_listener;
  Listener measurement_listener;
  Participant participant;
  ReplyWriter results;
  ReplyWriter commands;
  ReplyWriter measurement_status;
  // After the participant: stopped (joined) before the writers they use are deleted.
  RequestHandler requests;
  StreamRouter streams;
};

void DdsFront::Impl::start() {
  request_listener.data = [this](fdds::DataReader* reader) {
    take_all<CompensationRequest>(
        reader, [this](CompensationRequest request, const fdds::SampleInfo& info) {
          requests.on_request(std::move(request), writer_participant(info.publication_handle));
        });
  };
  // Plants are stored on the listener thread, before the reader acknowledges the sample, so a
  // controller that waited for the acknowledgement can refer to the plant at once.
  plant_listener.data = [this](fdds::DataReader* reader) {
    take_all<PlantModel>(
        reader, [this](PlantModel plant, const fdds::SampleInfo&) { store_plant(service, plant); });
  };
  // One sample ahead: the router answers a segment on this thread only when no other waits.
  trajectory_listener.data = [this](fdds::DataReader* reader) {
    TrajectorySegment segment, next;
    fdds::SampleInfo info, next_info;
    for (bool have = take_valid(reader, segment, info); have;) {
      const bool more = take_valid(reader, next, next_info);
      streams.on_segment(std::move(segment), rtps::iHandle2GUID(info.publication_handle), more);
      segment = std::move(next);
      next = TrajectorySegment();
      info = next_info;
      have = more;
    }
  };
  trajectory_listener.matched = [this](const fdds::SubscriptionMatchedStatus& info) {
    if (info.current_count_change < 0) {
      streams.on_writer_gone(rtps::iHandle2GUID(info.last_publication_handle));
    }
  };
  measurement_listener.data = [this](fdds::DataReader* reader) {
    take_all<MeasurementSegment>(
        reader, [this](MeasurementSegment segment, const fdds::SampleInfo& info) {
          streams.on_measurement(std::move(segment), rtps::iHandle2GUID(info.publication_handle));
        });
  };
  participant.reader(Topic::kPlants, &plant_listener);
  participant.reader(Topic::kMeasurements, &measurement_listener);
  participant.reader(Topic::kRequests, &request_listener);
  participant.reader(Topic::kTrajectory, &trajectory_listener);

  {
    const std::lock_guard lock(inbox->mutex);
    inbox->requests = &requests;
    inbox->front = this;
  }
  service.metrics().add_source(
      [weak = std::weak_ptr<Inbox>(inbox)]() -> std::optional<std::string> {
        const auto box = weak.lock();
        if (!box) return std::nullopt;
        const std::lock_guard lock(box->mutex);
        if (!box->front) return std::nullopt;
        return box->front->metrics.render(box->front->streams.open_streams());
      });
  service.jobs().add_finish_listener(
      [weak = std::weak_ptr<Inbox>(inbox)](const std::string& id, codec::JobStatus) {
        const auto box = weak.lock();
        if (!box) return;
        const std::lock_guard lock(box->mutex);
        if (box->requests) box->requests->on_job_finished(id);
      });
}

void DdsFront::Impl::stop() {
  {
    const std::lock_guard lock(inbox->mutex);
    inbox->requests = nullptr;
    inbox->front = nullptr;
  }
  // The participant's threads may still call back until Impl is destroyed: from here on the
  // listeners drop what arrives, and no callback is inside the router or the request handler
  // when they stop (a segment answered on the listener thread, a writer that left).
  for (Listener* listener :
       {&request_listener, &plant_listener, &trajectory_listener, &measurement_listener})
    listener->close();
  // Controllers are told before the participant goes: each open stream gets "closed"
  // ("shutdown"), each unfinished request "interrupted"; then a bounded wait for their
  // acknowledgement (a deleted writer's unacknowledged samples are lost).
  streams.close_all("shutdown", kShutdownAnswers);
  requests.interrupt_pending(kShutdownAnswers);
  const bool acknowledged = commands.wait_acknowledged(kShutdownAcknowledgement) &&
                            results.wait_acknowledged(kShutdownAcknowledgement);
  service::log_line(acknowledged ? "info" : "warning",
                    {{"event", "dds_stopping"}, {"acknowledged", acknowledged}});
  requests.stop();
  streams.stop();
}

DdsFront::DdsFront(const DdsConfig& config, service::Service& service, DdsFrontOptions options)
    : impl_(std::make_unique<Impl>(config, service, options)) {
  impl_->start();
}

DdsFront::~DdsFront() {
  impl_->stop();
}

std::size_t DdsFront::open_streams() const {
  return impl_->streams.open_streams();
}

}  // namespace quell::dds
