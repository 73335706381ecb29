// Bodies of stored rows, shared by PostgresStore's files: each is (body, compressed, bytes),
// JSON text deflated from 16 KB on (compression.hpp).
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "compression.hpp"
#include "pg_connection.hpp"
#include "quell/store/store.hpp"

namespace quell::store::pg {

// Ids are file names in the file store; the same ids only are accepted here, so that both
// backends keep the same contract (and the result cache's file names stay safe).
inline const std::string& checked(const std::string& id) {
  if (!Store::is_safe_id(id)) throw std::invalid_argument("unsafe store id '" + id + "'");
  return id;
}

// The text of a stored body at columns (body, compressed, bytes) from `column` on.
inline std::string text_at(const Rows& rows, int row, int column) {
  return unpack(rows.bytes(row, column), rows.boolean(row, column + 1),
                static_cast<std::size_t>(rows.int8(row, column + 2)));
}

inline nlohmann::json json_at(const Rows& rows, int row, int column) {
  return nlohmann::json::parse(text_at(rows, row, column));
}

// Runs an upsert whose last three parameters are a body: (body, compressed, bytes).
inline void put_body(Connection& db, const char* sql, std::vector<Param> keys,
                     std::string_view text) {
  const Packed packed = pack(text);
  static const std::string yes = "true";
  static const std::string no = "false";
  const std::string bytes = std::to_string(text.size());
  keys.push_back(Param::bytes(packed.bytes));
  keys.push_back(Param::text(packed.compressed ? yes : no));
  keys.push_back(Param::text(bytes));
  db.exec(sql, keys);
}

}  // namespace quell::store::pg
