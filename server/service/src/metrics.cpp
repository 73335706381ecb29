#include "quell/service/metrics.hpp"

#include <sstream>

namespace quell::service {
namespace {

// Label values are route templates and method names we produce ourselves, but escape anyway so
// that an odd method token cannot break the exposition format.
std::string label(const std::string& value) {
  std::string escaped;
  for (char c : value) {
    if (c == '\\' || c == '"') escaped += '\\';
    if (c == '\n') {
      escaped += "\\n";
      continue;
    }
    escaped += c;
  }
  return escaped;
}

}  // namespace

void ServiceMetrics::record_request(const std::string& method, const std::string& route, int status,
                                    double duration_s) {
  const std::lock_guard lock(mutex_);
  ++requests_[{method, route, status}];
  request_seconds_[{method, route}] += duration_s;
}

void ServiceMetrics::record_solve(double seconds) {
  const std::lock_guard lock(mutex_);
  for (std::size_t i = 0; i < kSolveBuckets.size(); ++i) {
    if (seconds <= kSolveBuckets[i]) ++solve_buckets_[i];
  }
  ++solve_count_;
  solve_sum_s_ += seconds;
}

std::string ServiceMetrics::render(const JobGauges& gauges) const {
  std::ostringstream out;
  out.precision(9);
  const std::lock_guard lock(mutex_);
  out << "# HELP quell_http_requests_total HTTP requests by method, route and status.\n"
      << "# TYPE quell_http_requests_total counter\n";
  for (const auto& [key, count] : requests_) {
    const auto& [method, route, status] = key;
    out << "quell_http_requests_total{method=\"" << label(method) << "\",route=\"" << label(route)
        << "\",status=\"" << status << "\"} " << count << '\n';
  }
  out << "# HELP quell_http_request_seconds_total Time spent handling requests.\n"
      << "# TYPE quell_http_request_seconds_total counter\n";
  for (const auto& [key, seconds] : request_seconds_) {
    out << "quell_http_request_seconds_total{method=\"" << label(key.first) << "\",route=\""
        << label(key.second) << "\"} " << seconds << '\n';
  }
  out << "# HELP quell_job_queue_depth Jobs waiting for a worker.\n"
      << "# TYPE quell_job_queue_depth gauge\n"
      << "quell_job_queue_depth " << gauges.queue_depth << '\n'
      << "# HELP quell_job_queue_capacity Queued jobs accepted before 503.\n"
      << "# TYPE quell_job_queue_capacity gauge\n"
      << "quell_job_queue_capacity " << gauges.queue_capacity << '\n'
      << "# HELP quell_workers Solver worker threads.\n"
      << "# TYPE quell_workers gauge\n"
      << "quell_workers " << gauges.workers << '\n'
      << "# HELP quell_jobs Jobs known to the service by status.\n"
      << "# TYPE quell_jobs gauge\n";
  for (const auto& [status, count] : gauges.jobs_by_status) {
    out << "quell_jobs{status=\"" << label(status) << "\"} " << count << '\n';
  }
  out << "# HELP quell_solve_seconds Wall time of one compensation job.\n"
      << "# TYPE quell_solve_seconds histogram\n";
  for (std::size_t i = 0; i < kSolveBuckets.size(); ++i) {
    out << "quell_solve_seconds_bucket{le=\"" << kSolveBuckets[i] << "\"} " << solve_buckets_[i]
        << '\n';
  }
  out << "quell_solve_seconds_bucket{le=\"+Inf\"} " << solve_count_ << '\n'
      << "quell_solve_seconds_sum " << solve_sum_s_ << '\n'
      << "quell_solve_seconds_count " << solve_count_ << '\n';
  for (auto source = sources_.begin(); source != sources_.end();) {
    if (const auto text = (*source)()) {
      out << *text;
      ++source;
    } else {
      source = sources_.erase(source);
    }
  }
  return out.str();
}

void ServiceMetrics::add_source(Source source) {
  const std::lock_guard lock(mutex_);
  sources_.push_back(std::move(source));
}

}  // namespace quell::service
