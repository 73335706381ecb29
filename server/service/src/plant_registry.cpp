#include "quell/service/plant_registry.hpp"

#include <algorithm>
#include <mutex>

#include "quell/codec/frf_codec.hpp"
#include "quell/service/clock.hpp"

namespace quell::service {
namespace {

nlohmann::json record_to_json(const PlantEntry& entry) {
  nlohmann::json object = codec::plant_to_json(entry.record);
  object["id"] = entry.id;
  object["created_at"] = entry.created_at;
  if (entry.measurement) object["fit"] = entry.measurement->fit;
  return object;
}

}  // namespace

nlohmann::json PlantEntry::detail_json() const {
  if (!measurement) return record_json;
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
      nlohmann::json plant = {{"model", stored.at("model")}};
      if (stored.contains("name")) plant["name"] = stored["name"];
      entry->record = codec::plant_from_json(plant);
      // An identified plant comes back with its stored measurement and fit, not refitted.
      if (stored.contains("measurement") && stored.contains("fit")) {
        auto measurement = std::make_shared<PlantMeasurement>();
        measurement->frf = codec::frf_from_json(stored["measurement"]);
        measurement->fit = stored["fit"];
        entry->measurement = std::move(measurement);
      }
      entry->record_json = record_to_json(*entry);
      plants_[entry->id] = std::move(entry);
    } catch (const std::exception& error) {
      warnings.push_back("skipping stored plant " + stored.value("id", std::string("?")) + ": " +
                         error.what());
    }
  }
}

std::shared_ptr<const PlantEntry> PlantRegistry::add(
    codec::PlantRecord record, std::optional<std::string> id,
    std::shared_ptr<const PlantMeasurement> measurement) {
  auto entry = std::make_shared<PlantEntry>();
  entry->id = id ? *id : new_id();
  entry->created_ms = now_unix_ms();
  entry->created_at = iso8601_utc(entry->created_ms);
  entry->record = std::move(record);
  entry->measurement = std::move(measurement);
  entry->record_json = record_to_json(*entry);
  nlohmann::json stored = entry->detail_json();
  stored["created_ms"] = entry->created_ms;
  // Disk first: a plant the client was told about (201) must survive a crash.
  store_.put_plant(entry->id, stored);
  const std::unique_lock lock(mutex_);
  plants_[entry->id] = entry;
  return entry;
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
    return entry->record.model;
  };
}

}  // namespace quell::service
