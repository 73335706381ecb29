#include "quell/store/file_store.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <fstream>
#include <stdexcept>

#include "checksum.hpp"
#include "quell/store/atomic_file.hpp"

namespace quell::store {
namespace {

namespace fs = std::filesystem;

constexpr const char* kPlants = "plants";
constexpr const char* kJobs = "jobs";
constexpr const char* kResults = "results";
constexpr const char* kPlantVersions = "plant_versions";
constexpr const char* kMeasurements = "measurements";
constexpr const char* kJson = ".json";
constexpr const char* kOutcome = ".outcome.json";
constexpr const char* kServed = ".c3.json";

bool ends_with(const std::string& text, std::string_view suffix) {
  return text.size() >= suffix.size() &&
         text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Every "<folder>/<id><suffix>" file; ids come back without the suffix.
std::vector<std::string> ids_in(const fs::path& folder, std::string_view suffix) {
  std::vector<std::string> ids;
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (!entry.is_regular_file()) continue;
    const std::string name = entry.path().filename().string();
    if (!ends_with(name, suffix)) continue;
    const std::string id = name.substr(0, name.size() - suffix.size());
    if (Store::is_safe_id(id)) ids.push_back(id);
  }
  std::sort(ids.begin(), ids.end());
  return ids;
}

std::optional<nlohmann::json> read_json(const fs::path& path, std::vector<std::string>& warnings) {
  try {
    const auto text = read_file(path);
    if (!text) return std::nullopt;
    return nlohmann::json::parse(*text);
  } catch (const std::exception& error) {
    warnings.push_back("cannot read " + path.string() + ": " + error.what());
    return std::nullopt;
  }
}

}  // namespace

FileStore::FileStore(fs::path root, bool sync) : root_(std::move(root)), sync_(sync) {
  for (const char* folder : {kPlants, kJobs, kResults, kPlantVersions, kMeasurements}) {
    fs::create_directories(root_ / folder);
    // A crash between write and rename leaves "<name>.tmp-<pid>-<n>": never a valid object.
    for (const auto& entry : fs::recursive_directory_iterator(root_ / folder)) {
      if (entry.is_regular_file() &&
          entry.path().filename().string().find(".tmp-") != std::string::npos) {
        fs::remove(entry.path());
      }
    }
  }
}

fs::path FileStore::folder_of(const char* folder, const std::string& owner) const {
  if (!is_safe_id(owner)) throw std::invalid_argument("unsafe store id '" + owner + "'");
  return root_ / folder / owner;
}

fs::path FileStore::file(const char* folder, const std::string& id, const char* suffix) const {
  // Ids reach file names: refusing anything else here keeps traversal out even if a caller slips.
  if (!is_safe_id(id)) throw std::invalid_argument("unsafe store id '" + id + "'");
  return root_ / folder / (id + suffix);
}

LoadedState FileStore::load() const {
  LoadedState state;
  for (const std::string& id : ids_in(root_ / kPlants, kJson)) {
    if (auto plant = read_json(file(kPlants, id, kJson), state.warnings)) {
      state.plants.push_back(std::move(*plant));
    }
  }
  // A finished job counts as finished only when its outcome parses and the result it names
  // has the stored size; otherwise it is run again from its job record (the solve is
  // deterministic), never hidden. The full checksum is checked when a result is read.
  std::vector<std::string> finished;
  for (const std::string& id : ids_in(root_ / kResults, kOutcome)) {
    auto outcome = read_json(file(kResults, id, kOutcome), state.warnings);
    if (!outcome || !outcome->is_object()) {
      state.warnings.push_back("the outcome of job " + id + " is damaged: it runs again");
      ++state.damaged_outcomes;
      continue;
    }
    if (outcome->value("result_available", false) && outcome->contains("result_bytes")) {
      std::error_code error;
      const auto size = fs::file_size(file(kResults, id, kJson), error);
      if (error || size != outcome->at("result_bytes").get<std::uintmax_t>()) {
        state.warnings.push_back("the result of job " + id + " is damaged (" +
                                 (error ? error.message() : "truncated") + "): it runs again");
        ++state.damaged_results;
        continue;
      }
    }
    finished.push_back(id);
    state.outcomes.push_back(std::move(*outcome));
  }
  for (const std::string& id : ids_in(root_ / kJobs, kJson)) {
    if (std::binary_search(finished.begin(), finished.end(), id)) continue;
    if (auto job = read_json(file(kJobs, id, kJson), state.warnings)) {
      state.pending.push_back(std::move(*job));
    }
  }
  // Per-owner folders; a version folder whose plant is gone is left from an interrupted DELETE.
  for (const auto& owner : fs::directory_iterator(root_ / kPlantVersions)) {
    const std::string id = owner.path().filename().string();
    if (!owner.is_directory() || !is_safe_id(id)) continue;
    if (!fs::exists(file(kPlants, id, kJson))) continue;
    for (const std::string& version : ids_in(owner.path(), kJson)) {
      if (auto record = read_json(owner.path() / (version + kJson), state.warnings)) {
        state.plant_versions.push_back(std::move(*record));
      }
    }
  }
  for (const auto& owner : fs::directory_iterator(root_ / kMeasurements)) {
    const std::string job_id = owner.path().filename().string();
    if (!owner.is_directory() || !is_safe_id(job_id)) continue;
    for (const std::string& id : ids_in(owner.path(), kJson)) {
      if (auto record = read_json(owner.path() / (id + kJson), state.warnings)) {
        state.measurements.push_back(std::move(*record));
      }
    }
  }
  return state;
}

void FileStore::put_plant(const std::string& id, const nlohmann::json& record) const {
  write_file_atomically(file(kPlants, id, kJson), record.dump(), sync_);
}

void FileStore::remove_plant(const std::string& id) const {
  remove_file_durably(file(kPlants, id, kJson), sync_);
  remove_plant_versions(id);
}

void FileStore::put_plant_version(const std::string& id, int version,
                                  const nlohmann::json& record) const {
  const fs::path folder = folder_of(kPlantVersions, id);
  create_directory_durably(folder, sync_);
  write_file_atomically(folder / (std::to_string(version) + kJson), record.dump(), sync_);
}

void FileStore::remove_plant_versions(const std::string& id) const {
  remove_directory_durably(folder_of(kPlantVersions, id), sync_);
}

void FileStore::put_measurement(const std::string& job_id, const std::string& measurement_id,
                                const nlohmann::json& record) const {
  if (!is_safe_id(measurement_id)) {
    throw std::invalid_argument("unsafe store id '" + measurement_id + "'");
  }
  const fs::path folder = folder_of(kMeasurements, job_id);
  create_directory_durably(folder, sync_);
  write_file_atomically(folder / (measurement_id + kJson),
                        record.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace),
                        sync_);
}

std::optional<nlohmann::json> FileStore::load_measurement(const std::string& job_id,
                                                          const std::string& measurement_id) const {
  if (!is_safe_id(measurement_id)) return std::nullopt;
  const auto text = read_file(folder_of(kMeasurements, job_id) / (measurement_id + kJson));
  if (!text) return std::nullopt;
  return nlohmann::json::parse(*text);
}

void FileStore::put_job(const std::string& id, const nlohmann::json& record) const {
  write_file_atomically(file(kJobs, id, kJson), record.dump(), sync_);
}

std::optional<nlohmann::json> FileStore::load_job(const std::string& id) const {
  const auto text = read_file(file(kJobs, id, kJson));
  if (!text) return std::nullopt;
  return nlohmann::json::parse(*text);
}

std::string FileStore::put_finished(const std::string& id,
                                    const std::optional<std::string>& result_json,
                                    const nlohmann::json& outcome) const {
  nlohmann::json stored = outcome;
  if (result_json) {
    write_file_atomically(file(kResults, id, kJson), *result_json, sync_);
    stored["result_bytes"] = result_json->size();
    stored["result_checksum"] = checksum_of(*result_json);
  }
  write_file_atomically(file(kResults, id, kOutcome), stored.dump(), sync_);
  return stored.value("result_checksum", std::string());
}

std::uint64_t FileStore::finished_bytes(const std::string& id) const {
  std::uint64_t bytes = 0;
  for (const fs::path& path : {file(kJobs, id, kJson), file(kResults, id, kOutcome),
                               file(kResults, id, kJson), file(kResults, id, kServed)}) {
    std::error_code error;
    const auto size = fs::file_size(path, error);
    if (!error) bytes += size;
  }
  return bytes;
}

void FileStore::remove_finished(const std::string& id) const {
  remove_file_durably(file(kJobs, id, kJson), sync_);
  remove_file_durably(file(kResults, id, kOutcome), sync_);
  remove_file_durably(file(kResults, id, kJson), sync_);
  remove_file_durably(file(kResults, id, kServed), sync_);
  remove_directory_durably(folder_of(kMeasurements, id), sync_);
}

std::optional<std::string> FileStore::load_result(const std::string& id,
                                                  const std::string& expected_checksum) const {
  auto text = read_file(file(kResults, id, kJson));
  if (text && !expected_checksum.empty() && checksum_of(*text) != expected_checksum) {
    // Its outcome goes, so that the next start runs the job again instead of serving this.
    remove_file_durably(file(kResults, id, kOutcome), sync_);
    throw DamagedFile("the stored result of job " + id + " does not match its checksum");
  }
  return text;
}

std::string FileStore::put_served_result(const std::string& id, const std::string& text) const {
  write_file_atomically(file(kResults, id, kServed), text, sync_);
  return checksum_of(text);
}

std::optional<fs::path> FileStore::result_file(const std::string& id, bool served,
                                               const std::string& expected_checksum) const {
  const fs::path path = file(kResults, id, served ? kServed : kJson);
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  if (expected_checksum.empty()) return path;  // not checked: not read
  std::uint64_t hash = kFnvOffset;
  std::array<char, 1 << 16> piece{};
  while (in) {
    in.read(piece.data(), piece.size());
    hash = fnv1a(hash, std::string_view(piece.data(), static_cast<std::size_t>(in.gcount())));
  }
  if (in.bad()) throw std::runtime_error("cannot read " + path.string());
  if (!expected_checksum.empty() && checksum_text(hash) != expected_checksum) {
    remove_file_durably(file(kResults, id, kOutcome), sync_);
    throw DamagedFile("the stored result of job " + id + " does not match its checksum");
  }
  return path;
}

}  // namespace quell::store
