// Counters of the DDS front end, rendered into the service's /metrics (Prometheus text).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <mutex>
#include <sstream>
#include <string>

namespace quell::dds {

class DdsMetrics {
 public:
  void count_segment(const std::string& status, double seconds) {
    const std::lock_guard lock(mutex_);
    ++segments_[status];
    segment_seconds_ += seconds;
    for (std::size_t b = 0; b < kBuckets.size(); ++b) {
      if (seconds <= kBuckets[b]) ++segment_buckets_[b];
    }
  }
  void count_result(const std::string& status) {
    const std::lock_guard lock(mutex_);
    ++results_[status];
  }

  std::string render(std::size_t open_streams) const {
    std::ostringstream out;
    out.precision(9);
    const std::lock_guard lock(mutex_);
    out << "# HELP quell_dds_streams_open Streams open on the DDS front end.\n"
        << "# TYPE quell_dds_streams_open gauge\n"
        << "quell_dds_streams_open " << open_streams << '\n'
        << "# HELP quell_dds_segments_total Trajectory segments answered, by reply status.\n"
        << "# TYPE quell_dds_segments_total counter\n";
    for (const auto& [status, count] : segments_) {
      out << "quell_dds_segments_total{status=\"" << status << "\"} " << count << '\n';
    }
    out << "# HELP quell_dds_segment_seconds_total Time from a segment's arrival to its reply "
           "being sent.\n"
        << "# TYPE quell_dds_segment_seconds_total counter\n"
        << "quell_dds_segment_seconds_total " << segment_seconds_ << '\n'
        << "# HELP quell_dds_segment_service_seconds The same time per segment: the service's "
           "own part of a segment's latency (tests/bench/dds_latency.sh).\n"
        << "# TYPE quell_dds_segment_service_seconds histogram\n";
    std::uint64_t answered = 0;
    for (const auto& entry : segments_) answered += entry.second;
    for (std::size_t b = 0; b < kBuckets.size(); ++b) {
      out << "quell_dds_segment_service_seconds_bucket{le=\"" << kBuckets[b] << "\"} "
          << segment_buckets_[b] << '\n';
    }
    out << "quell_dds_segment_service_seconds_bucket{le=\"+Inf\"} " << answered << '\n'
        << "quell_dds_segment_service_seconds_sum " << segment_seconds_ << '\n'
        << "quell_dds_segment_service_seconds_count " << answered << '\n'
        << "# HELP quell_dds_results_total CompensationResults published, by status.\n"
        << "# TYPE quell_dds_results_total counter\n";
    for (const auto& [status, count] : results_) {
      out << "quell_dds_results_total{status=\"" << status << "\"} " << count << '\n';
    }
    return out.str();
  }

 private:
  mutable std::mutex mutex_;
  std::map<std::string, std::uint64_t> segments_;
  std::map<std::string, std::uint64_t> results_;
  double segment_seconds_ = 0;
  static constexpr std::array<double, 8> kBuckets{0.00025, 0.0005, 0.001, 0.002,
                                                  0.005,   0.01,   0.05,  0.5};
  std::array<std::uint64_t, 8> segment_buckets_{};
};

}  // namespace quell::dds
