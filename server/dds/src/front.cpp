#include "quell/dds/front.hpp"

#include <atomic>
#include <condition_variable>
#include <functional>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "quell.h"
#include "quell/codec/json_codec.hpp"
#include "quell/dds/convert.hpp"
#include "quell/dds/match_tracker.hpp"
#include "quell/error.hpp"
#include "quell/service/log.hpp"
#include "stream_session.hpp"
#include "task_queue.hpp"

namespace quell::dds {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

std::string prefix_text(const rtps::GuidPrefix_t& prefix) {
  std::ostringstream text;
  text << prefix;
  return text.str();
}

// Calls `on_sample` for every valid sample the reader holds.
template <typename T, typename F>
void take_all(fdds::DataReader* reader, F&& on_sample) {
  T sample;
  fdds::SampleInfo info;
  while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
    if (info.valid_data) on_sample(std::move(sample), info);
    sample = T();
  }
}

// A DataReaderListener from lambdas.
class Listener : public fdds::DataReaderListener {
 public:
  std::function<void(fdds::DataReader*)> data;
  std::function<void(const fdds::SubscriptionMatchedStatus&)> matched;

  void on_data_available(fdds::DataReader* reader) override {
    if (data) data(reader);
  }
  void on_subscription_matched(fdds::DataReader*,
                               const fdds::SubscriptionMatchedStatus& info) override {
    if (matched) matched(info);
  }
};

}  // namespace

struct DdsFront::Impl {
  struct PendingRequest {
    std::string request_id;
    rtps::GuidPrefix_t requester;
  };
  struct Stream {
    std::shared_ptr<StreamSession> session;
    TaskQueue* worker = nullptr;
    rtps::GUID_t writer;  ///< the controller's trajectory writer
    Clock::time_point last_segment;
    bool replied = false;  ///< a reply went out, so the controller's reader is matched
  };
  // Shared with the job manager's finish listener, which may outlive this front.
  struct Inbox {
    std::mutex mutex;
    Impl* impl = nullptr;
  };

  Impl(const DdsConfig& config, service::Service& service_in, DdsFrontOptions options_in)
      : service(service_in), options(options_in), participant(config) {}

  ~Impl() { stop(); }

  void start();
  void stop();

  void on_request(CompensationRequest request, const rtps::GuidPrefix_t& requester);
  void on_job_finished(const std::string& job_id);
  void publish_result(CompensationResult& result, const rtps::GuidPrefix_t& requester);
  void on_plant(PlantModel plant);
  void on_segment(TrajectorySegment segment, const rtps::GUID_t& writer);
  void on_writer_gone(const rtps::GUID_t& writer);
  void close_stream(const std::string& id, const std::string& why);
  void publish_command(CommandSegment& reply, const rtps::GuidPrefix_t& controller, bool wait);
  void sweep();

  service::Service& service;
  const DdsFrontOptions options;
  std::shared_ptr<Inbox> inbox = std::make_shared<Inbox>();

  // Listeners before the participant: entities are deleted before their listeners.
  MatchTracker result_matches;
  MatchTracker command_matches;
  Listener request_listener;
  Listener plant_listener;
  Listener trajectory_listener;
  Participant participant;
  fdds::DataWriter* result_writer = nullptr;
  fdds::DataWriter* command_writer = nullptr;

  std::mutex pending_mutex;
  std::map<std::string, PendingRequest> pending;  ///< by job id

  mutable std::mutex streams_mutex;
  std::map<std::string, Stream> streams;
  std::size_t next_worker = 0;

  std::atomic<bool> stopping{false};
  std::mutex sweep_mutex;
  std::condition_variable sweep_wake;
  std::thread sweeper;
  // Threads last: destroyed (joined) first.
  std::vector<std::unique_ptr<TaskQueue>> stream_workers;
  std::unique_ptr<TaskQueue> requests;
};

void DdsFront::Impl::start() {
  requests = std::make_unique<TaskQueue>();
  for (int i = 0; i < std::max(1, options.stream_threads); ++i) {
    stream_workers.push_back(std::make_unique<TaskQueue>());
  }
  result_writer = participant.writer(Topic::kResults, &result_matches);
  command_writer = participant.writer(Topic::kCommands, &command_matches);

  request_listener.data = [this](fdds::DataReader* reader) {
    take_all<CompensationRequest>(reader, [this](CompensationRequest request,
                                                 const fdds::SampleInfo& info) {
      const rtps::GuidPrefix_t requester = writer_participant(info.publication_handle);
      auto shared = std::make_shared<CompensationRequest>(std::move(request));
      requests->post([this, shared, requester] { on_request(std::move(*shared), requester); });
    });
  };
  // Plants are stored on the listener thread, before the reader acknowledges the sample, so
  // a controller that waited for the acknowledgement can refer to the plant at once.
  plant_listener.data = [this](fdds::DataReader* reader) {
    take_all<PlantModel>(reader, [this](PlantModel plant, const fdds::SampleInfo&) {
      on_plant(std::move(plant));
    });
  };
  trajectory_listener.data = [this](fdds::DataReader* reader) {
    take_all<TrajectorySegment>(reader, [this](TrajectorySegment segment,
                                               const fdds::SampleInfo& info) {
      on_segment(std::move(segment), rtps::iHandle2GUID(info.publication_handle));
    });
  };
  trajectory_listener.matched = [this](const fdds::SubscriptionMatchedStatus& info) {
    if (info.current_count_change < 0) {
      on_writer_gone(rtps::iHandle2GUID(info.last_publication_handle));
    }
  };
  participant.reader(Topic::kPlants, &plant_listener);
  participant.reader(Topic::kRequests, &request_listener);
  participant.reader(Topic::kTrajectory, &trajectory_listener);

  inbox->impl = this;
  service.jobs().add_finish_listener(
      [weak = std::weak_ptr<Inbox>(inbox)](const std::string& id, codec::JobStatus) {
        const auto box = weak.lock();
        if (!box) return;
        const std::lock_guard lock(box->mutex);
        if (box->impl) box->impl->on_job_finished(id);
      });
  sweeper = std::thread([this] { sweep(); });
}

void DdsFront::Impl::stop() {
  {
    const std::lock_guard lock(inbox->mutex);
    inbox->impl = nullptr;
  }
  stopping = true;
  sweep_wake.notify_all();
  if (sweeper.joinable()) sweeper.join();
  // Listeners may still call post(): ignored from now on. The participant (and with it the
  // writers the workers use) goes after the threads, in ~Impl.
  if (requests) requests->stop();
  for (auto& worker : stream_workers) worker->stop();
}

// --- request / reply -------------------------------------------------------------------

void DdsFront::Impl::on_request(CompensationRequest request, const rtps::GuidPrefix_t& requester) {
  const std::string request_id = request.request_id();
  CompensationResult rejected;
  rejected.request_id(request_id);
  rejected.status("rejected");
  rejected.sample_time_s(request.sample_time_s());
  json body;
  try {
    body = request_to_c2(request);
  } catch (const InvalidInput& error) {
    rejected.error_code("invalid_field");
    rejected.error_field(error.field());
    rejected.error_message(error.problem());
    publish_result(rejected, requester);
    return;
  }
  request = CompensationRequest();  // the samples now live in `body`
  // Registered before the job can finish: the finish notice is handled on this same thread.
  const std::lock_guard lock(pending_mutex);
  const service::HttpResponse response = service.submit_job(body);
  if (response.status != 202) {
    const json error = json::parse(response.body, nullptr, false);
    const json& detail = error.is_object() && error.contains("error") ? error["error"] : json();
    rejected.error_code(detail.is_object() ? detail.value("code", "") : "internal");
    rejected.error_field(detail.is_object() ? detail.value("field", "") : "");
    rejected.error_message(detail.is_object() ? detail.value("message", "") : response.body);
    service::log_line("info", {{"event", "dds_request_rejected"},
                               {"request", request_id},
                               {"code", rejected.error_code()},
                               {"field", rejected.error_field()}});
    publish_result(rejected, requester);
    return;
  }
  const std::string job_id = json::parse(response.body).at("id").get<std::string>();
  pending[job_id] = {request_id, requester};
  service::log_line("info", {{"event", "dds_request"}, {"request", request_id}, {"job", job_id}});
}

void DdsFront::Impl::on_job_finished(const std::string& job_id) {
  requests->post([this, job_id] {
    PendingRequest request;
    {
      const std::lock_guard lock(pending_mutex);
      const auto found = pending.find(job_id);
      if (found == pending.end()) return;  // a REST job
      request = found->second;
      pending.erase(found);
    }
    CompensationResult result;
    if (const auto c3 = service.jobs().result(job_id)) {
      result = result_from_c3(*c3, request.request_id);
    } else {
      const json view = service.jobs().view(job_id).value_or(json::object());
      result.request_id(request.request_id);
      result.job_id(job_id);
      result.status(view.value("status", "failed"));
      if (view.contains("error") && view["error"].is_object()) {
        result.error_code(view["error"].value("code", ""));
        result.error_message(view["error"].value("message", ""));
      }
    }
    publish_result(result, request.requester);
  });
}

void DdsFront::Impl::publish_result(CompensationResult& result,
                                    const rtps::GuidPrefix_t& requester) {
  if (!result_matches.wait_for(requester, options.match_wait)) {
    service::log_line("warning", {{"event", "dds_reader_missing"},
                                  {"request", result.request_id()},
                                  {"participant", prefix_text(requester)}});
  }
  if (!result_writer->write(&result)) {
    service::log_line("error", {{"event", "dds_write_failed"}, {"request", result.request_id()}});
  }
}

// --- plants ----------------------------------------------------------------------------

void DdsFront::Impl::on_plant(PlantModel plant) {
  const std::string id = plant.plant_id();
  try {
    if (id.empty()) throw InvalidInput("plant_id", "is required");
    if (id.size() > 256) throw InvalidInput("plant_id", "is longer than 256 bytes");
    codec::PlantRecord record = codec::plant_from_json(plant_to_c1(plant, ""));
    service.plants().add(std::move(record), id);
    service::log_line("info", {{"event", "dds_plant_stored"}, {"plant", id}});
  } catch (const InvalidInput& error) {
    // Plants have no reply topic: the log says why it was not stored.
    service::log_line("warning", {{"event", "dds_plant_refused"},
                                  {"plant", id},
                                  {"field", error.field()},
                                  {"message", error.problem()}});
  } catch (const std::exception& error) {
    service::log_line("error",
                      {{"event", "dds_plant_failed"}, {"plant", id}, {"message", error.what()}});
  }
}

// --- streams ---------------------------------------------------------------------------

void DdsFront::Impl::on_segment(TrajectorySegment segment, const rtps::GUID_t& writer) {
  const std::string id = segment.stream_id();
  std::shared_ptr<StreamSession> session;
  TaskQueue* worker = nullptr;
  bool replied = false;
  {
    const std::lock_guard lock(streams_mutex);
    auto found = streams.find(id);
    if (found == streams.end()) {
      worker = stream_workers[next_worker++ % stream_workers.size()].get();
      if (segment.sequence_number() != 0 || streams.size() >= options.max_streams) {
        // No session: answer and forget.
        const bool full = segment.sequence_number() == 0;
        const std::size_t max_streams = options.max_streams;
        auto shared = std::make_shared<TrajectorySegment>(std::move(segment));
        worker->post([this, shared, writer, full, max_streams] {
          CommandSegment reply;
          reply.stream_id(shared->stream_id());
          reply.sequence_number(shared->sequence_number());
          reply.status(full ? "invalid" : "unknown_stream");
          reply.error_field(full ? "stream_id" : "sequence_number");
          reply.message(full ? "the service already serves " + std::to_string(max_streams) +
                                   " streams"
                             : "no open stream with this id: a stream starts with segment 0");
          publish_command(reply, writer.guidPrefix, true);
        });
        return;
      }
      Stream stream{std::make_shared<StreamSession>(id), worker, writer, Clock::now(), false};
      found = streams.emplace(id, std::move(stream)).first;
      service::log_line("info", {{"event", "stream_opened"}, {"stream", id}});
    }
    found->second.last_segment = Clock::now();
    session = found->second.session;
    worker = found->second.worker;
    replied = found->second.replied;
    found->second.replied = true;
  }
  auto shared = std::make_shared<TrajectorySegment>(std::move(segment));
  worker->post([this, shared, session, writer, replied, id] {
    CommandSegment reply = session->process(*shared, service.plants().resolver());
    publish_command(reply, writer.guidPrefix, !replied);
    if (session->ended()) {
      {
        const std::lock_guard lock(streams_mutex);
        const auto found = streams.find(id);
        if (found != streams.end() && found->second.session == session) streams.erase(found);
      }
      service::log_line("info", {{"event", "stream_closed"},
                                 {"stream", id},
                                 {"reason", reply.status()},
                                 {"samples", reply.first_sample() +
                                                 (reply.commands().empty()
                                                      ? 0
                                                      : reply.commands().front().size())}});
    }
  });
}

void DdsFront::Impl::close_stream(const std::string& id, const std::string& why) {
  Stream stream;
  {
    const std::lock_guard lock(streams_mutex);
    const auto found = streams.find(id);
    if (found == streams.end()) return;
    stream = found->second;
    streams.erase(found);
  }
  stream.worker->post([this, stream, id, why] {
    CommandSegment reply = stream.session->close(why);
    publish_command(reply, stream.writer.guidPrefix, false);
    service::log_line("info", {{"event", "stream_closed"}, {"stream", id}, {"reason", why}});
  });
}

void DdsFront::Impl::on_writer_gone(const rtps::GUID_t& writer) {
  std::vector<std::string> gone;
  {
    const std::lock_guard lock(streams_mutex);
    for (const auto& [id, stream] : streams) {
      if (stream.writer == writer) gone.push_back(id);
    }
  }
  for (const std::string& id : gone) close_stream(id, "controller_left");
}

void DdsFront::Impl::sweep() {
  std::unique_lock lock(sweep_mutex);
  while (!stopping) {
    sweep_wake.wait_for(lock, std::chrono::milliseconds(100));
    if (stopping) return;
    std::vector<std::string> silent;
    {
      const std::lock_guard streams_lock(streams_mutex);
      const Clock::time_point now = Clock::now();
      for (const auto& [id, stream] : streams) {
        if (now - stream.last_segment > options.stream_timeout) silent.push_back(id);
      }
    }
    for (const std::string& id : silent) close_stream(id, "timeout");
  }
}

void DdsFront::Impl::publish_command(CommandSegment& reply, const rtps::GuidPrefix_t& controller,
                                     bool wait) {
  if (wait && !command_matches.wait_for(controller, options.match_wait)) {
    service::log_line("warning", {{"event", "dds_reader_missing"},
                                  {"stream", reply.stream_id()},
                                  {"participant", prefix_text(controller)}});
  }
  if (!command_writer->write(&reply)) {
    service::log_line("error", {{"event", "dds_write_failed"}, {"stream", reply.stream_id()}});
  }
}

// --- DdsFront --------------------------------------------------------------------------

DdsFront::DdsFront(const DdsConfig& config, service::Service& service, DdsFrontOptions options)
    : impl_(std::make_unique<Impl>(config, service, options)) {
  impl_->start();
}

DdsFront::~DdsFront() { impl_->stop(); }

std::size_t DdsFront::open_streams() const {
  const std::lock_guard lock(impl_->streams_mutex);
  return impl_->streams.size();
}

}  // namespace quell::dds
