#include "quell/service/plant_registry.hpp"

#include <algorithm>
#include <mutex>
#include <stdexcept>

#include "quell/codec/frf_codec.hpp"
#include "quell/codec/mimo_codec.hpp"
#include "quell/error.hpp"
#include "quell/service/clock.hpp"

namespace quell::service {
namespace {

nlohmann::json record_to_json(const PlantEntry& entry) {
  nlohmann::json object = codec::plant_to_json(entry.record);
  object["id"] = entry.id;
  object["created_at"] = entry.created_at;
  if (entry.record.mimo) {  // a coupled group's plant: one input and one output per axis
    object["inputs"] = codec::mimo_axes(*entry.record.mimo);
    object["outputs"] = codec::mimo_axes(*entry.record.mimo);
  }
  if (entry.measurement) object["fit"] = entry.measurement->fit;
  object["version"] = entry.newest_version();
  if (!entry.owner.empty()) object["owner"] = entry.owner;
  return object;
}

// Version 1: the plant as posted (its fit, when identified, is the version's fit summary).
std::shared_ptr<const PlantVersion> first_version(const PlantEntry& entry,
                                                  const PlantModel& model) {
  auto version = std::make_shared<PlantVersion>();
  version->version = 1;
  version->created_ms = entry.created_ms;
  version->model = model;
  version->mimo = entry.record.mimo;
  version->version_json = {
      {"version", 1},
      {"created_at", entry.created_at},
      {"source", {{"kind", "posted"}}},
      {"model", entry.record.mimo ? codec::mimo_plant_model_to_json(*entry.record.mimo)
                                  : codec::plant_model_to_json(model)}};
  if (entry.measurement) version->version_json["fit_summary"] = entry.measurement->fit;
  return version;
}

// A copy of `entry` whose newest version is `version` (entries are immutable once shared).
std::shared_ptr<PlantEntry> with_version(const PlantEntry& entry,
                                         std::shared_ptr<const PlantVersion> version) {
  auto next = std::make_shared<PlantEntry>(entry);
  next->record.model = version->model;
  next->versions.push_back(std::move(version));
  next->record_json = record_to_json(*next);
  return next;
}

std::shared_ptr<const PlantVersion> version_from_json(const nlohmann::json& stored) {
  auto version = std::make_shared<PlantVersion>();
  version->version = stored.at("version").get<int>();
  version->created_ms = stored.value("created_ms", std::int64_t{0});
  version->model = codec::plant_model_from_json(stored.at("model"));
  version->version_json = stored;
  version->version_json.erase("created_ms");
  version->version_json.erase("id");
  return version;
}

}  // namespace

void refuse_mimo_for_axis(const PlantEntry& entry) {
  if (!entry.record.mimo) return;
  throw InvalidInput("", "plant '" + entry.id + "' is a MIMO plant for a group of " +
                             std::to_string(codec::mimo_axes(*entry.record.mimo)) +
                             " axes: reference it from coupled[].plant_id, not from an axis");
}

std::shared_ptr<const PlantVersion> PlantEntry::version(int number) const {
  if (number < 1 || number > static_cast<int>(versions.size())) return nullptr;
  return versions[static_cast<std::size_t>(number - 1)];
}

nlohmann::json PlantEntry::detail_json() const {
  if (!measurement || measurement->frf.frequency_hz.empty()) return record_json;
  nlohmann::json object = record_json;
  object["measurement"] = codec::frf_to_json(measurement->frf);
  return object;
}

void PlantRegistry::restore(const std::vector<nlohmann::json>& records,
                            std::vector<std::string>& warnings) {
  const std::unique_lock lock(mutex_);
  for (const nlohmann::json& stored : records) {
    try {
      auto entry = std::make_shared<PlantEntry>();
      entry->id = stored.at("id").get<std::string>();
      entry->created_ms = stored.value("created_ms", std::int64_t{0});
      entry->created_at = stored.value("created_at", iso8601_utc(entry->created_ms));
      entry->owner = stored.value("owner", std::string());
      nlohmann::json plant = {{"model", stored.at("model")}};
      if (stored.contains("name")) plant["name"] = stored["name"];
      entry->record = codec::is_mimo_model(plant["model"]) ? codec::mimo_plant_from_json(plant)
                                                           : codec::plant_from_json(plant);
      // An identified plant comes back with its stored measurement and fit, not refitted (a
      // MIMO plant identified from an FRF matrix keeps its fit only).
      if (stored.contains("fit") && (stored.contains("measurement") || entry->record.mimo)) {
        auto measurement = std::make_shared<PlantMeasurement>();
        if (stored.contains("measurement"))
          measurement->frf = codec::frf_from_json(stored["measurement"]);
        measurement->fit = stored["fit"];
        entry->measurement = std::move(measurement);
      }
      entry->versions.push_back(first_version(*entry, entry->record.model));
      entry->record_json = record_to_json(*entry);
      plants_[entry->id] = std::move(entry);
    } catch (const std::exception& error) {
      warnings.push_back("skipping stored plant " + stored.value("id", std::string("?")) + ": " +
                         error.what());
    }
  }
}

void PlantRegistry::restore_versions(const std::vector<nlohmann::json>& records,
                                     std::vector<std::string>& warnings) {
  std::vector<const nlohmann::json*> ordered;
  for (const nlohmann::json& record : records) ordered.push_back(&record);
  std::stable_sort(ordered.begin(), ordered.end(), [](const auto* a, const auto* b) {
    return a->value("version", 0) < b->value("version", 0);
  });
  const std::unique_lock lock(mutex_);
  for (const nlohmann::json* stored : ordered) {
    const std::string id = stored->value("id", std::string("?"));
    try {
      const auto found = plants_.find(id);
      if (found == plants_.end()) continue;
      auto version = version_from_json(*stored);
      // Versions are numbered without gaps; a missing file would shift every later number.
      if (version->version != found->second->newest_version() + 1) {
        throw std::runtime_error("version " + std::to_string(version->version) + " follows " +
                                 std::to_string(found->second->newest_version()));
      }
      found->second = with_version(*found->second, std::move(version));
    } catch (const std::exception& error) {
      warnings.push_back("skipping a stored version of plant " + id + ": " + error.what());
    }
  }
}

std::shared_ptr<const PlantEntry> PlantRegistry::add(
    codec::PlantRecord record, std::optional<std::string> id,
    std::shared_ptr<const PlantMeasurement> measurement, std::string owner) {
  auto entry = std::make_shared<PlantEntry>();
  entry->id = id ? *id : new_id();
  entry->owner = std::move(owner);
  entry->created_ms = now_unix_ms();
  entry->created_at = iso8601_utc(entry->created_ms);
  entry->record = std::move(record);
  entry->measurement = std::move(measurement);
  entry->versions.push_back(first_version(*entry, entry->record.model));
  entry->record_json = record_to_json(*entry);
  nlohmann::json stored = entry->detail_json();
  stored.erase("version");  // plants/<id>.json is version 1; later ones have their own files
  stored["created_ms"] = entry->created_ms;
  const std::lock_guard write(write_mutex_);
  // A replaced plant starts again at version 1: its old versions go first.
  if (find(entry->id)) store_.remove_plant_versions(entry->id);
  // Disk first: a plant the client was told about (201) must survive a crash.
  store_.put_plant(entry->id, stored);
  const std::unique_lock lock(mutex_);
  plants_[entry->id] = entry;
  return entry;
}

std::optional<int> PlantRegistry::add_version(const std::string& id, const PlantModel& model,
                                              const PlantVersionSource& source,
                                              nlohmann::json fit_summary) {
  const std::lock_guard write(write_mutex_);
  const auto entry = find(id);
  if (!entry) return std::nullopt;
  auto version = std::make_shared<PlantVersion>();
  version->version = entry->newest_version() + 1;
  version->created_ms = now_unix_ms();
  version->model = model;
  version->version_json = {{"version", version->version},
                           {"created_at", iso8601_utc(version->created_ms)},
                           {"source",
                            {{"kind", "measurement"},
                             {"job_id", source.job_id},
                             {"measurement_id", source.measurement_id},
                             {"from_version", source.from_version}}},
                           {"model", codec::plant_model_to_json(model)}};
  if (!fit_summary.is_null()) version->version_json["fit_summary"] = std::move(fit_summary);
  nlohmann::json stored = version->version_json;
  stored["id"] = id;
  stored["created_ms"] = version->created_ms;
  store_.put_plant_version(id, version->version, stored);  // durable before visible
  const int number = version->version;
  auto next = with_version(*entry, std::move(version));
  const std::unique_lock lock(mutex_);
  plants_[id] = std::move(next);
  return number;
}

std::shared_ptr<const PlantEntry> PlantRegistry::find(const std::string& id) const {
  const std::shared_lock lock(mutex_);
  const auto found = plants_.find(id);
  return found == plants_.end() ? nullptr : found->second;
}

std::vector<std::shared_ptr<const PlantEntry>> PlantRegistry::list() const {
  std::vector<std::shared_ptr<const PlantEntry>> entries;
  {
    const std::shared_lock lock(mutex_);
    for (const auto& [id, entry] : plants_) entries.push_back(entry);
  }
  std::stable_sort(entries.begin(), entries.end(),
                   [](const auto& a, const auto& b) { return a->created_ms < b->created_ms; });
  return entries;
}

bool PlantRegistry::remove(const std::string& id) {
  const std::lock_guard write(write_mutex_);
  const std::unique_lock lock(mutex_);
  if (plants_.find(id) == plants_.end()) return false;
  store_.remove_plant(id);
  plants_.erase(id);
  return true;
}

codec::PlantResolver PlantRegistry::resolver() const {
  return [this](const std::string& id) -> std::optional<PlantModel> {
    const auto entry = find(id);
    if (!entry) return std::nullopt;
    refuse_mimo_for_axis(*entry);
    return entry->record.model;
  };
}

}  // namespace quell::service
