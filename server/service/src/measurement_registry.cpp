#include "quell/service/measurement_registry.hpp"

#include <algorithm>

namespace quell::service {

using nlohmann::json;

json MeasurementRegistry::summary_of(const json& record) {
  json summary = record;
  summary.erase("created_ms");
  if (summary.contains("axes")) {
    for (json& axis : summary["axes"]) {
      axis.erase("output");
      axis.erase("command");
    }
  }
  return summary;
}

void MeasurementRegistry::insert_locked(json summary) {
  const std::string job_id = summary.at("job_id").get<std::string>();
  const std::string id = summary.at("id").get<std::string>();
  auto& list = by_job_[job_id];
  list.push_back(std::move(summary));
  job_of_[id] = job_id;
}

void MeasurementRegistry::restore(const std::vector<json>& records,
                                  std::vector<std::string>& warnings) {
  std::vector<const json*> ordered;
  for (const json& record : records) {
    if (record.contains("id") && record.contains("job_id") && record["id"].is_string() &&
        record["job_id"].is_string()) {
      ordered.push_back(&record);
    } else {
      warnings.push_back("skipping a stored measurement without id or job_id");
    }
  }
  // Oldest first: by creation time, then by the sequence number within the same millisecond.
  std::stable_sort(ordered.begin(), ordered.end(), [](const json* a, const json* b) {
    const auto key = [](const json* r) {
      return std::pair{r->value("created_ms", std::int64_t{0}), r->value("sequence", 0)};
    };
    return key(a) < key(b);
  });
  const std::unique_lock lock(mutex_);
  for (const json* record : ordered) {
    json summary = summary_of(*record);
    summary["created_ms"] = record->value("created_ms", std::int64_t{0});
    insert_locked(std::move(summary));
  }
  for (auto& [job, list] : by_job_) {
    for (json& summary : list) summary.erase("created_ms");
  }
}

void MeasurementRegistry::add(const json& record) {
  store_.put_measurement(record.at("job_id").get<std::string>(), record.at("id").get<std::string>(),
                         record);  // durable first
  const std::unique_lock lock(mutex_);
  insert_locked(summary_of(record));
}

std::vector<json> MeasurementRegistry::list(const std::string& job_id) const {
  const std::shared_lock lock(mutex_);
  const auto found = by_job_.find(job_id);
  return found == by_job_.end() ? std::vector<json>{} : found->second;
}

std::optional<json> MeasurementRegistry::newest(const std::string& job_id) const {
  const std::shared_lock lock(mutex_);
  const auto found = by_job_.find(job_id);
  if (found == by_job_.end() || found->second.empty()) return std::nullopt;
  return found->second.back();
}

std::optional<std::string> MeasurementRegistry::job_of(const std::string& measurement_id) const {
  const std::shared_lock lock(mutex_);
  const auto found = job_of_.find(measurement_id);
  if (found == job_of_.end()) return std::nullopt;
  return found->second;
}

std::optional<json> MeasurementRegistry::load(const std::string& job_id,
                                              const std::string& measurement_id) const {
  if (!store::Store::is_safe_id(job_id) || !store::Store::is_safe_id(measurement_id)) {
    return std::nullopt;
  }
  return store_.load_measurement(job_id, measurement_id);
}

void MeasurementRegistry::remove_job(const std::string& job_id) {
  const std::unique_lock lock(mutex_);
  const auto found = by_job_.find(job_id);
  if (found == by_job_.end()) return;
  for (const json& summary : found->second) job_of_.erase(summary.value("id", std::string()));
  by_job_.erase(found);
}

}  // namespace quell::service
