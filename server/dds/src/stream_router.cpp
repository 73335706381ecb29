#include "stream_router.hpp"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include "quell/service/log.hpp"

namespace quell::dds {

namespace rtps = eprosima::fastrtps::rtps;

StreamRouter::StreamRouter(service::Service& service, ReplyWriter& commands,
                           ReplyWriter& measurement_status, DdsMetrics& metrics,
                           StreamRouterOptions options)
    : service_(service),
      commands_(commands),
      measurement_status_(measurement_status),
      metrics_(metrics),
      options_(options),
      pool_(options_.threads) {
  // The fit thread yields to the stream threads (nice 10): a fit must not delay a reply.
  fits_.post([] { setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), 10); });
  sweeper_ = std::thread([this] { sweep(); });
}

void StreamRouter::stop_sweeper() {
  {
    const std::lock_guard lock(sweep_mutex_);
    stopping_ = true;
  }
  sweep_wake_.notify_all();
  if (sweeper_.joinable()) sweeper_.join();
}

void StreamRouter::stop() {
  stop_sweeper();
  pool_.stop();
  waiter_.stop();
  fits_.stop();
}

std::size_t StreamRouter::open_streams() const {
  const std::lock_guard lock(mutex_);
  return streams_.size();
}

void StreamRouter::on_segment(TrajectorySegment segment, const rtps::GUID_t& writer,
                              bool more_waiting) {
  const Clock::time_point arrived = Clock::now();
  const std::string id = segment.stream_id();
  std::shared_ptr<StreamSession> session;
  std::shared_ptr<StrandPool::Strand> strand;
  bool first_reply = false, alone = false;
  {
    const std::lock_guard lock(mutex_);
    auto found = streams_.find(id);
    if (found == streams_.end()) {
      if (segment.sequence_number() != 0 || streams_.size() >= options_.max_streams) {
        auto shared = std::make_shared<TrajectorySegment>(std::move(segment));
        pool_.post(StrandPool::strand(),
                   [this, shared, writer, arrived] { refuse(*shared, writer, arrived); });
        return;
      }
      session = std::make_shared<StreamSession>(id);
      // Between segments the stream solves the windows whose samples have arrived and builds
      // the next ones, so that a segment's answer waits for no solve (idle threads only).
      strand = StrandPool::strand([session] { return session->work_ahead(); });
      found = streams_.emplace(id, Stream{session, strand, writer, Clock::now(), false}).first;
      service::log_line("info", {{"event", "stream_opened"}, {"stream", id}});
    }
    Stream& stream = found->second;
    stream.last_segment = Clock::now();
    session = stream.session;
    strand = stream.strand;
    first_reply = !stream.replied;
    stream.replied = true;
    alone = streams_.size() == 1;
  }
  // A segment of the only open stream, while that stream is idle, is answered here on the
  // DDS listener thread: a hand-off to a stream thread costs a wake-up (0.02-0.3 ms measured)
  // that, on a busy machine, waits for a core. (A first reply that must wait for the match
  // still waits on the waiter thread.) The segments of several streams go to the stream
  // threads: they arrive together, and answered one after another here the last waited
  // longer (8 streams: p50 0.36-0.9 ms against 0.25-0.64 ms with the hand-off); so does a
  // segment with more behind it in the reader.
  if (alone && !more_waiting && pool_.run_here(strand, [&] {
        process(session, strand, segment, writer, first_reply, arrived);
      })) {
    return;
  }
  auto shared = std::make_shared<TrajectorySegment>(std::move(segment));
  pool_.post(strand, [this, session, strand, shared, writer, first_reply, arrived] {
    process(session, strand, *shared, writer, first_reply, arrived);
  });
}

void StreamRouter::process(const std::shared_ptr<StreamSession>& session,
                           const std::shared_ptr<StrandPool::Strand>& strand,
                           const TrajectorySegment& segment, const rtps::GUID_t& writer,
                           bool first_reply, Clock::time_point arrived) {
  CommandSegment reply = session->process(segment, service_.plants().resolver());
  // Counted before the reply goes out, so that whoever has the reply sees it counted.
  metrics_.count_segment(reply.status(),
                         std::chrono::duration<double>(Clock::now() - arrived).count());
  if (first_reply && !commands_.matched(writer.guidPrefix)) {
    // A new controller whose command reader is not matched yet: its first reply waits on the
    // waiter thread, not on a stream thread (other streams go on); this stream's later
    // segments wait for it.
    pool_.hold(strand);
    auto shared = std::make_shared<CommandSegment>(std::move(reply));
    waiter_.post([this, session, strand, shared, writer] {
      commands_.publish(*shared, writer.guidPrefix, true, "stream", shared->stream_id());
      replied(session, strand, *shared);
      pool_.release(strand);
    });
    return;
  }
  commands_.publish(reply, writer.guidPrefix, first_reply, "stream", reply.stream_id());
  replied(session, strand, reply);
}

void StreamRouter::replied(const std::shared_ptr<StreamSession>& session,
                           const std::shared_ptr<StrandPool::Strand>& strand,
                           const CommandSegment& reply) {
  if (!session->ended()) {
    if (session->wants_work_ahead()) pool_.want_idle(strand);
    return;
  }
  {
    const std::lock_guard lock(mutex_);
    const auto found = streams_.find(reply.stream_id());
    if (found != streams_.end() && found->second.session == session) streams_.erase(found);
  }
  const std::size_t last = reply.commands().empty() ? 0 : reply.commands().front().size();
  service::log_line("info", {{"event", "stream_closed"},
                             {"stream", reply.stream_id()},
                             {"reason", reply.status()},
                             {"samples", reply.first_sample() + last}});
}

// A segment without a session: not segment 0, or no room for another stream.
void StreamRouter::refuse(const TrajectorySegment& segment, const rtps::GUID_t& writer,
                          Clock::time_point arrived) {
  CommandSegment reply;
  reply.stream_id(segment.stream_id());
  reply.sequence_number(segment.sequence_number());
  if (segment.sequence_number() != 0) {
    reply.status("unknown_stream");
    reply.error_field("sequence_number");
    reply.message("no open stream with this id: a stream starts with segment 0");
  } else {
    reply.status("invalid");
    reply.error_field("stream_id");
    reply.message("the service already serves " + std::to_string(options_.max_streams) +
                  " streams");
  }
  metrics_.count_segment(reply.status(),
                         std::chrono::duration<double>(Clock::now() - arrived).count());
  commands_.publish(reply, writer.guidPrefix, true, "stream", reply.stream_id());
}

void StreamRouter::close_all(const std::string& why, std::chrono::milliseconds timeout) {
  stop_sweeper();  // a timeout must not race the shutdown's own "closed"
  std::vector<std::string> ids;
  {
    const std::lock_guard lock(mutex_);
    for (const auto& [id, stream] : streams_) ids.push_back(id);
  }
  if (ids.empty()) return;
  struct Countdown {
    std::mutex mutex;
    std::condition_variable zero;
    std::size_t left;
  };
  const auto countdown = std::make_shared<Countdown>();
  countdown->left = ids.size();
  for (const std::string& id : ids) {
    close(id, why, [countdown] {
      {
        const std::lock_guard lock(countdown->mutex);
        --countdown->left;
      }
      countdown->zero.notify_all();
    });
  }
  std::unique_lock lock(countdown->mutex);
  // Bounded: a stream whose first reply still waits for its reader (match_wait) holds its
  // strand until then.
  if (!countdown->zero.wait_for(lock, timeout, [&] { return countdown->left == 0; })) {
    service::log_line(
        "warning",
        {{"event", "dds_close_incomplete"}, {"reason", why}, {"streams", countdown->left}});
  }
}

void StreamRouter::close(const std::string& id, const std::string& why,
                         std::function<void()> done) {
  Stream stream;
  {
    const std::lock_guard lock(mutex_);
    const auto found = streams_.find(id);
    if (found == streams_.end()) {
      if (done) done();  // ended meanwhile: nothing to tell
      return;
    }
    stream = found->second;
    streams_.erase(found);
  }
  // On the stream's strand, after the segments already queued for it.
  pool_.post(stream.strand, [this, stream, id, why, done = std::move(done)] {
    CommandSegment reply = stream.session->close(why);
    commands_.publish(reply, stream.writer.guidPrefix, false, "stream", id);
    service::log_line("info", {{"event", "stream_closed"},
                               {"stream", id},
                               {"reason", why},
                               {"samples", reply.first_sample()}});
    if (done) done();
  });
}

void StreamRouter::on_measurement(MeasurementSegment segment, const rtps::GUID_t& writer) {
  std::shared_ptr<StreamSession> session;
  std::shared_ptr<StrandPool::Strand> strand;
  {
    const std::lock_guard lock(mutex_);
    const auto found = streams_.find(segment.stream_id());
    if (found != streams_.end()) {
      session = found->second.session;
      strand = found->second.strand;
    }
  }
  auto shared = std::make_shared<MeasurementSegment>(std::move(segment));
  if (!session) {
    pool_.post(StrandPool::strand(), [this, shared, writer] {
      MeasurementStatus status;
      status.stream_id(shared->stream_id());
      status.first_sample(shared->first_sample());
      status.status("unknown_stream");
      status.error_field("stream_id");
      status.message("no open stream with this id");
      measurement_status_.publish(status, writer.guidPrefix, true, "measurement",
                                  status.stream_id());
    });
    return;
  }
  pool_.post(strand, [this, session, shared, writer] {
    const auto run = [this](std::function<void()> fit) { fits_.post(std::move(fit)); };
    if (std::optional<MeasurementStatus> refused = session->measure(*shared, run)) {
      service::log_line("warning", {{"event", "measurement_refused"},
                                    {"stream", refused->stream_id()},
                                    {"field", refused->error_field()},
                                    {"message", refused->message()}});
      measurement_status_.publish(*refused, writer.guidPrefix, true, "measurement",
                                  refused->stream_id());
    }
  });
}

void StreamRouter::on_writer_gone(const rtps::GUID_t& writer) {
  std::vector<std::string> gone;
  {
    const std::lock_guard lock(mutex_);
    for (const auto& [id, stream] : streams_) {
      if (stream.writer == writer) gone.push_back(id);
    }
  }
  for (const std::string& id : gone) close(id, "controller_left");
}

void StreamRouter::sweep() {
  std::unique_lock lock(sweep_mutex_);
  while (!stopping_) {
    sweep_wake_.wait_for(lock, std::chrono::milliseconds(100));
    if (stopping_) return;
    std::vector<std::string> silent;
    {
      const std::lock_guard streams_lock(mutex_);
      const Clock::time_point now = Clock::now();
      for (const auto& [id, stream] : streams_) {
        if (now - stream.last_segment > options_.stream_timeout) silent.push_back(id);
      }
    }
    for (const std::string& id : silent) close(id, "timeout");
  }
}

}  // namespace quell::dds
