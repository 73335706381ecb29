// Request/reply: each CompensationRequest becomes a job of the service's queue (exactly as
// POST /api/v1/jobs), and its CompensationResult is published when the job finishes.
#pragma once

#include <chrono>
#include <map>
#include <mutex>
#include <string>

#include <fastdds/rtps/common/Guid.h>

#include "dds_metrics.hpp"
#include "quell.h"
#include "quell/service/service.hpp"
#include "reply_writer.hpp"
#include "task_queue.hpp"

namespace quell::dds {

class RequestHandler {
 public:
  RequestHandler(service::Service& service, ReplyWriter& results, DdsMetrics& metrics)
      : service_(service), results_(results), metrics_(metrics) {}

  /// Both hand the work to the handler's thread and return at once.
  void on_request(CompensationRequest request,
                  const eprosima::fastrtps::rtps::GuidPrefix_t& requester);
  void on_job_finished(const std::string& job_id);

  /// The service stops: every request whose job has not finished is answered with status
  /// "interrupted" (error_code "shutdown"), after the answers already queued; waits up to
  /// `timeout` for that. Later job notices are not answered.
  void interrupt_pending(std::chrono::milliseconds timeout);

  /// Runs nothing more (later calls are ignored) and joins the thread.
  void stop() { thread_.stop(); }

 private:
  struct Pending {
    std::string request_id;
    eprosima::fastrtps::rtps::GuidPrefix_t requester;
  };

  void submit(CompensationRequest request, const eprosima::fastrtps::rtps::GuidPrefix_t& requester);
  void answer(const std::string& job_id);
  void interrupt();
  void publish(CompensationResult& result, const eprosima::fastrtps::rtps::GuidPrefix_t& to);

  service::Service& service_;
  ReplyWriter& results_;
  DdsMetrics& metrics_;
  std::mutex mutex_;
  std::map<std::string, Pending> pending_;  ///< by job id
  TaskQueue thread_;                        ///< last: joined first
};

}  // namespace quell::dds
