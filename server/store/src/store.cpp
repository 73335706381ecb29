#include "quell/store/store.hpp"

#include <algorithm>
#include <stdexcept>

#include "quell/store/file_store.hpp"
#include "quell/store/postgres_store.hpp"

namespace quell::store {

bool Store::is_safe_id(const std::string& id) {
  if (id.empty() || id.size() > 64) return false;
  return std::all_of(id.begin(), id.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' ||
           c == '_';
  });
}

std::unique_ptr<Store> open_store(const std::string& uri, const std::filesystem::path& data_dir,
                                  bool sync) {
  if (uri.empty()) return std::make_unique<FileStore>(data_dir, sync);
  if (uri.starts_with("postgresql://") || uri.starts_with("postgres://")) {
    return std::make_unique<PostgresStore>(uri, data_dir / "result_cache");
  }
  throw std::invalid_argument(
      "--store: expected postgresql://... (or nothing for the files under "
      "--data), got '" +
      uri.substr(0, uri.find(':')) + ":...'");
}

}  // namespace quell::store
