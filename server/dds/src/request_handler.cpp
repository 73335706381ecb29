#include "request_handler.hpp"

#include <condition_variable>
#include <memory>
#include <mutex>
#include <vector>

#include "quell/dds/convert.hpp"
#include "quell/error.hpp"
#include "quell/service/log.hpp"

namespace quell::dds {

using nlohmann::json;
namespace rtps = eprosima::fastrtps::rtps;

void RequestHandler::on_request(CompensationRequest request, const rtps::GuidPrefix_t& requester) {
  auto shared = std::make_shared<CompensationRequest>(std::move(request));
  thread_.post([this, shared, requester] { submit(std::move(*shared), requester); });
}

void RequestHandler::on_job_finished(const std::string& job_id) {
  thread_.post([this, job_id] { answer(job_id); });
}

void RequestHandler::interrupt_pending(std::chrono::milliseconds timeout) {
  struct Done {
    std::mutex mutex;
    std::condition_variable changed;
    bool done = false;
  };
  const auto done = std::make_shared<Done>();
  // On the handler's thread, behind the results of jobs that finished during the drain.
  thread_.post([this, done] {
    interrupt();
    {
      const std::lock_guard lock(done->mutex);
      done->done = true;
    }
    done->changed.notify_all();
  });
  std::unique_lock lock(done->mutex);
  if (!done->changed.wait_for(lock, timeout, [&] { return done->done; })) {
    service::log_line("warning", {{"event", "dds_interrupt_incomplete"}});
  }
}

void RequestHandler::interrupt() {
  std::vector<std::string> finished;
  {
    const std::lock_guard lock(mutex_);
    for (const auto& [job_id, request] : pending_) {
      const auto status = service_.jobs().status(job_id);
      if (status && *status != codec::JobStatus::kQueued && *status != codec::JobStatus::kRunning)
        finished.push_back(job_id);
    }
  }
  // A job that finished without its notice reaching this handler still gets its result.
  for (const std::string& job_id : finished) answer(job_id);
  std::map<std::string, Pending> pending;
  {
    const std::lock_guard lock(mutex_);
    pending.swap(pending_);
  }
  for (const auto& [job_id, request] : pending) {
    // The job stays in the store (queued, or running past the drain's grace) and runs again
    // on the next start; the mapping to this request does not survive the restart.
    CompensationResult result;
    result.request_id(request.request_id);
    result.job_id(job_id);
    result.status("interrupted");
    result.error_code("shutdown");
    result.error_message("the service stopped before job " + job_id +
                         " finished; the job is kept and runs again when the service starts, "
                         "its result then at GET /api/v1/jobs/" +
                         job_id + "/result (not published on DDS)");
    publish(result, request.requester);
    service::log_line(
        "info",
        {{"event", "dds_request_interrupted"}, {"request", request.request_id}, {"job", job_id}});
  }
}

void RequestHandler::submit(CompensationRequest request, const rtps::GuidPrefix_t& requester) {
  CompensationResult rejected;
  rejected.request_id(request.request_id());
  rejected.status("rejected");
  rejected.sample_time_s(request.sample_time_s());
  json body;
  try {
    body = request_to_c2(request);
  } catch (const InvalidInput& error) {
    rejected.error_code("invalid_field");
    rejected.error_field(error.field());
    rejected.error_message(error.problem());
    publish(rejected, requester);
    return;
  }
  const std::string request_id = request.request_id();
  request = CompensationRequest();  // the samples now live in `body`

  // The job's finish notice is handled on this same thread, after this function: the job is
  // in pending_ by then however fast it runs.
  const service::HttpResponse response = service_.submit_job(body);
  if (response.status != 202) {
    const json error = json::parse(response.body, nullptr, false);
    const json detail = error.is_object() ? error.value("error", json::object()) : json::object();
    rejected.error_code(detail.value("code", "internal"));
    rejected.error_field(detail.value("field", ""));
    rejected.error_message(detail.value("message", response.body));
    service::log_line("info", {{"event", "dds_request_rejected"},
                               {"request", request_id},
                               {"code", rejected.error_code()},
                               {"field", rejected.error_field()}});
    publish(rejected, requester);
    return;
  }
  const std::string job_id = json::parse(response.body).at("id").get<std::string>();
  {
    const std::lock_guard lock(mutex_);
    pending_[job_id] = {request_id, requester};
  }
  service::log_line("info", {{"event", "dds_request"}, {"request", request_id}, {"job", job_id}});
}

void RequestHandler::answer(const std::string& job_id) {
  Pending request;
  {
    const std::lock_guard lock(mutex_);
    const auto found = pending_.find(job_id);
    if (found == pending_.end()) return;  // a REST job
    request = found->second;
    pending_.erase(found);
  }
  CompensationResult result;
  if (const auto c3 = service_.jobs().result(job_id)) {
    result = result_from_c3(*c3, request.request_id);
  } else {
    // Cancelled, or failed before the solver ran: the job's view says why.
    const json view = service_.jobs().view(job_id).value_or(json::object());
    result.request_id(request.request_id);
    result.job_id(job_id);
    result.status(view.value("status", "failed"));
    const json error = view.value("error", json::object());
    if (error.is_object()) {
      result.error_code(error.value("code", ""));
      result.error_message(error.value("message", ""));
    }
  }
  publish(result, request.requester);
}

void RequestHandler::publish(CompensationResult& result, const rtps::GuidPrefix_t& to) {
  metrics_.count_result(result.status());
  results_.publish(result, to, true, "request", result.request_id());
}

}  // namespace quell::dds
