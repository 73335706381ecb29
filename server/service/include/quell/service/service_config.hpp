// Settings of the service behind `quell serve` (the HTTP listener has its own, in quell::http).
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "quell/service/access.hpp"

namespace quell::service {

/// Named limits on what one request may ask of the service.
struct ServiceLimits {
  std::size_t max_body_bytes = 64u << 20;        ///< request body, bytes (413 above)
  std::size_t max_samples_per_axis = 2'000'000;  ///< desired samples per axis of a REST job
  std::uint64_t max_job_bytes = 8ULL << 30;      ///< core estimate_memory of one job (413 above)
  std::size_t default_plot_points = 2000;        ///< plot max_points when not given
  std::size_t max_plot_points = 200'000;         ///< largest plot max_points accepted
  std::size_t default_frequency_points = 400;    ///< frequency_response points when not given
  std::size_t max_frequency_points = 20'000;     ///< largest frequency_response points
  std::size_t default_jobs_listed = 100;         ///< GET /jobs without limit
  std::size_t max_jobs_listed = 10'000;          ///< GET /jobs?limit= upper bound
  std::size_t result_cache_entries = 8;          ///< parsed results kept in memory
  /// One POST /plants fit runs on a handler thread; these bound it. Measured: 400 points with
  /// 4 modes ~20 ms, 20,000 x 10 (work 2e6) 1.3 s CPU; the cost grows with points x modes^2.
  std::size_t max_fit_points = 20'000;   ///< measured points in the band
  std::size_t max_fit_work = 2'000'000;  ///< points in the band x modes^2
};

/// Finished jobs kept (0 / zero: no limit); the oldest beyond any limit are deleted.
struct Retention {
  std::size_t max_jobs = 0;
  std::uint64_t max_bytes = 0;  ///< job records and results on disk
  std::chrono::milliseconds max_age{0};
};

struct ServiceConfig {
  std::filesystem::path data_dir;  ///< plants, jobs, results (quell::store layout)
  /// "": the files under data_dir; "postgresql://...": that database (store::open_store)
  std::string store;
  /// This replica's name in the shared queue's leases (--store postgresql://); "": hostname-pid
  std::string replica_id;
  /// How long a claimed job stays this replica's without a renewal (shared queue)
  std::chrono::milliseconds lease{10'000};
  std::filesystem::path web_root;   ///< dashboard files served at "/"; may not exist
  int workers = 1;                  ///< solver threads; 0 accepts jobs but runs none
  std::size_t queue_capacity = 64;  ///< queued (not yet running) jobs; 503 above
  /// Who may call (access.hpp); empty: open to anyone who reaches the port.
  std::vector<Tenant> tenants;
  bool fsync = true;  ///< fsync every stored file; off: safe against crashes, not power loss
  ServiceLimits limits;
  Retention retention;
};

}  // namespace quell::service
