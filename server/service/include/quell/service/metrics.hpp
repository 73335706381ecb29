// Counters behind GET /metrics (Prometheus text exposition format 0.0.4).
#pragma once

#include <array>
#include <functional>
#include <optional>
#include <vector>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <tuple>

namespace quell::service {

/// Gauges that belong to the job manager, sampled when /metrics is rendered.
struct JobGauges {
  std::size_t queue_depth = 0;
  std::size_t queue_capacity = 0;
  int workers = 0;
  std::map<std::string, std::size_t> jobs_by_status;  ///< "queued" -> 3, ...
};

class ServiceMetrics {
 public:
  /// Solve-time histogram bucket bounds, seconds (the +Inf bucket is implicit).
  static constexpr std::array<double, 12> kSolveBuckets{0.005, 0.01, 0.025, 0.05, 0.1,  0.25,
                                                        0.5,   1.0,  2.5,   5.0,  10.0, 30.0};

  /// One finished request: `route` is the template ("/api/v1/jobs/{id}").
  void record_request(const std::string& method, const std::string& route, int status,
                      double duration_s);
  /// One solved job (any outcome), wall time of quell::compensate.
  void record_solve(double seconds);

  std::string render(const JobGauges& gauges) const;

  /// Text in the Prometheus format appended to every render() (the DDS front's metrics). A
  /// source that returns nullopt is dropped (its owner is gone).
  using Source = std::function<std::optional<std::string>()>;
  void add_source(Source source);

 private:
  mutable std::mutex mutex_;
  std::map<std::tuple<std::string, std::string, int>, std::uint64_t> requests_;
  std::map<std::pair<std::string, std::string>, double> request_seconds_;
  std::array<std::uint64_t, kSolveBuckets.size()> solve_buckets_{};
  std::uint64_t solve_count_ = 0;
  double solve_sum_s_ = 0;
  mutable std::vector<Source> sources_;
};

}  // namespace quell::service
