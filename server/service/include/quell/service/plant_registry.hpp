// Stored plants (C1) in memory and on disk; the source of C2 "plant_id" lookups.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <shared_mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "quell/codec/json_codec.hpp"
#include "quell/identify.hpp"
#include "quell/store/store.hpp"

namespace quell::service {

/// What a plant identified from a measurement (C1 "frf", "io_data") keeps beside its fitted
/// modal model: the measurement and the fit's quality, both as stored (never refitted).
struct PlantMeasurement {
  FrfData frf;         ///< as given ("frf") or the H1 estimate with coherence ("io_data")
  nlohmann::json fit;  ///< codec::fit_quality_to_json: relative_rms_error, per_mode, ...
};

struct PlantEntry {
  std::string id;
  std::string created_at;  ///< ISO 8601 UTC
  std::int64_t created_ms = 0;
  codec::PlantRecord record;  ///< name and validated model (the fitted one when identified)
  /// {"id", "created_at", "name"?, "model", "fit"?}: what POST and GET /plants return
  nlohmann::json record_json;
  std::shared_ptr<const PlantMeasurement> measurement;  ///< null unless identified

  /// GET /plants/{id}: record_json plus "measurement" (codec::frf_to_json) when identified.
  nlohmann::json detail_json() const;
};

class PlantRegistry {
 public:
  explicit PlantRegistry(const store::Store& store) : store_(store) {}

  /// Loads the plant records found at start-up; records that no longer validate are skipped
  /// with a message in `warnings`.
  void restore(const std::vector<nlohmann::json>& records, std::vector<std::string>& warnings);

  /// Stores a validated plant under a new id (or `id` when given, replacing an existing one).
  /// Written to disk before it becomes visible.
  std::shared_ptr<const PlantEntry> add(codec::PlantRecord record,
                                        std::optional<std::string> id = std::nullopt,
                                        std::shared_ptr<const PlantMeasurement> measurement = {});

  std::shared_ptr<const PlantEntry> find(const std::string& id) const;
  /// Oldest first.
  std::vector<std::shared_ptr<const PlantEntry>> list() const;
  /// False when there was no such plant.
  bool remove(const std::string& id);

  /// A resolver over the plants stored now (for job_from_json).
  codec::PlantResolver resolver() const;

 private:
  const store::Store& store_;
  mutable std::shared_mutex mutex_;
  std::map<std::string, std::shared_ptr<const PlantEntry>> plants_;
};

}  // namespace quell::service
