// Stored plants (C1) in memory and on disk; the source of C2 "plant_id" lookups.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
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

/// One version of a stored plant: 1 as posted, 2.. refined from measurements.
struct PlantVersion {
  int version = 1;
  std::int64_t created_ms = 0;
  PlantModel model;
  std::optional<MimoPlantModel> mimo;  ///< set for a coupled group's plant (then `model` is unused)
  /// {"version", "created_at", "source": {"kind": "posted"} | {"kind": "measurement", "job_id",
  /// "measurement_id", "from_version"}, "model", "fit_summary"?}: GET /plants/{id}/versions
  nlohmann::json version_json;
};

struct PlantEntry {
  std::string id;
  std::string created_at;  ///< ISO 8601 UTC
  std::int64_t created_ms = 0;
  std::string owner;  ///< the tenant that posted it ("" before tenants: admin's only)
  /// name and the newest version's model (version 1: the fitted one when identified)
  codec::PlantRecord record;
  /// {"id", "created_at", "name"?, "model", "fit"?, "version", "inputs"?, "outputs"? (MIMO)}:
  /// what POST and GET /plants
  /// return; model and version of the newest version
  nlohmann::json record_json;
  /// Oldest first; versions[v - 1] is version v; never empty.
  std::vector<std::shared_ptr<const PlantVersion>> versions;
  std::shared_ptr<const PlantMeasurement> measurement;  ///< null unless identified

  /// GET /plants/{id}: record_json plus "measurement" (codec::frf_to_json) when identified.
  nlohmann::json detail_json() const;

  int newest_version() const { return versions.back()->version; }
  /// Version `version`, or null when there is none.
  std::shared_ptr<const PlantVersion> version(int version) const;
};

/// Throws InvalidInput (field "") when `entry` is a MIMO plant, which an axis cannot use.
void refuse_mimo_for_axis(const PlantEntry& entry);

/// Where a new plant version came from (the measurement that refined it).
struct PlantVersionSource {
  std::string job_id;
  std::string measurement_id;
  int from_version = 1;
};

class PlantRegistry {
 public:
  explicit PlantRegistry(const store::Store& store) : store_(store) {}

  /// Loads the plant records found at start-up; records that no longer validate are skipped
  /// with a message in `warnings`.
  void restore(const std::vector<nlohmann::json>& records, std::vector<std::string>& warnings);
  /// Then the stored versions >= 2 (store::LoadedState::plant_versions).
  void restore_versions(const std::vector<nlohmann::json>& records,
                        std::vector<std::string>& warnings);

  /// Stores a validated plant under a new id (or `id` when given, replacing an existing one
  /// with all its versions: it starts again at version 1). Written to disk before it becomes
  /// visible. `owner`: the tenant that posted it (access.hpp), "" for none.
  std::shared_ptr<const PlantEntry> add(codec::PlantRecord record,
                                        std::optional<std::string> id = std::nullopt,
                                        std::shared_ptr<const PlantMeasurement> measurement = {},
                                        std::string owner = {});

  /// Stores `model` as the next version of plant `id` (durable before it is visible); the
  /// new version number, or nullopt when the plant no longer exists.
  std::optional<int> add_version(const std::string& id, const PlantModel& model,
                                 const PlantVersionSource& source, nlohmann::json fit_summary);

  std::shared_ptr<const PlantEntry> find(const std::string& id) const;
  /// Oldest first.
  std::vector<std::shared_ptr<const PlantEntry>> list() const;
  /// False when there was no such plant.
  bool remove(const std::string& id);

  /// A resolver over the plants stored now (for job_from_json): the newest versions.
  codec::PlantResolver resolver() const;

 private:
  const store::Store& store_;
  std::mutex write_mutex_;  ///< serializes writers (version numbers), readers never wait on it
  mutable std::shared_mutex mutex_;
  std::map<std::string, std::shared_ptr<const PlantEntry>> plants_;
};

}  // namespace quell::service
