// Streams: routes each trajectory segment to its stream's session, on the DDS listener thread
// for a steady segment of a lone idle stream, else on a few stream threads (never behind batch
// jobs; a stream's segments in order, on whichever thread is free),
// publishes the command segments, lets each stream work ahead between its segments, and
// closes streams whose controller left or went silent.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/rtps/common/Guid.h>

#include "dds_metrics.hpp"
#include "quell.h"
#include "quell/service/service.hpp"
#include "reply_writer.hpp"
#include "strand_pool.hpp"
#include "stream_session.hpp"
#include "task_queue.hpp"

namespace quell::dds {

struct StreamRouterOptions {
  std::chrono::milliseconds stream_timeout{10'000};
  int threads = 2;
  std::size_t max_streams = 64;
};

class StreamRouter {
 public:
  StreamRouter(service::Service& service, ReplyWriter& commands, ReplyWriter& measurement_status,
               DdsMetrics& metrics, StreamRouterOptions options);
  ~StreamRouter() { stop(); }
  StreamRouter(const StreamRouter&) = delete;
  StreamRouter& operator=(const StreamRouter&) = delete;

  /// A segment from `writer` (the controller's trajectory writer). A steady segment of the only
  /// open stream, when idle, is answered before it returns (unless `more_waiting`: other
  /// segments wait in the reader); the others are queued for the stream threads.
  void on_segment(TrajectorySegment segment, const eprosima::fastrtps::rtps::GUID_t& writer,
                  bool more_waiting = false);
  /// A measurement for a learning stream: taken on the stream's strand after the segments
  /// queued before it; a refusal is answered on quell/measurement_status.
  void on_measurement(MeasurementSegment segment, const eprosima::fastrtps::rtps::GUID_t& writer);
  /// That writer is gone: its streams are closed.
  void on_writer_gone(const eprosima::fastrtps::rtps::GUID_t& writer);

  /// The service stops: every open stream gets "closed" with `why` (after the segments already
  /// queued for it), waiting up to `timeout` for those answers to be written. No timeout
  /// closes a stream after this.
  void close_all(const std::string& why, std::chrono::milliseconds timeout);
  /// Runs nothing more and joins the threads.
  void stop();
  std::size_t open_streams() const;

 private:
  using Clock = std::chrono::steady_clock;
  struct Stream {
    std::shared_ptr<StreamSession> session;
    std::shared_ptr<StrandPool::Strand> strand;  ///< runs the session's work, in order
    eprosima::fastrtps::rtps::GUID_t writer;
    Clock::time_point last_segment;
    bool replied = false;  ///< a reply went out: the controller's reader is matched
  };

  void process(const std::shared_ptr<StreamSession>& session,
               const std::shared_ptr<StrandPool::Strand>& strand, const TrajectorySegment& segment,
               const eprosima::fastrtps::rtps::GUID_t& writer, bool first_reply,
               Clock::time_point arrived);
  /// After a reply went out: the stream works ahead, or it ended and is dropped.
  void replied(const std::shared_ptr<StreamSession>& session,
               const std::shared_ptr<StrandPool::Strand>& strand, const CommandSegment& reply);
  void refuse(const TrajectorySegment& segment, const eprosima::fastrtps::rtps::GUID_t& writer,
              Clock::time_point arrived);
  /// `done` (if any) runs once the "closed" answer is written.
  void close(const std::string& id, const std::string& why, std::function<void()> done = {});
  void stop_sweeper();
  void sweep();

  service::Service& service_;
  ReplyWriter& commands_;
  ReplyWriter& measurement_status_;
  DdsMetrics& metrics_;
  const StreamRouterOptions options_;

  mutable std::mutex mutex_;
  std::map<std::string, Stream> streams_;

  std::atomic<bool> stopping_{false};
  std::mutex sweep_mutex_;
  std::condition_variable sweep_wake_;
  // Threads last: started after, joined before the members they use.
  StrandPool pool_;
  TaskQueue waiter_;  ///< first replies that wait for the controller's reader to be matched
  /// Model fits of learning streams (50-300 ms each, at most one per axis in flight), at a
  /// lower priority than the stream threads.
  TaskQueue fits_;
  std::thread sweeper_;
};

}  // namespace quell::dds
