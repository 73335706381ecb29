// zlib for large stored bodies (PostgresStore): results and series of tens of MB shrink to a
// third or less. Small bodies are stored as they are (compressing them costs more than it saves).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace quell::store {

/// Bodies from this size on are compressed.
constexpr std::size_t kCompressFromBytes = 16 * 1024;

/// A stored body: its bytes and whether they are deflated.
struct Packed {
  std::string bytes;
  bool compressed = false;
};

/// Deflates `text` when it is at least kCompressFromBytes long (zlib level 1: speed first).
Packed pack(std::string_view text);

/// The original text of a stored body of `original_size` bytes. Throws DamagedFile when the
/// bytes do not inflate to exactly that size.
std::string unpack(std::string_view stored, bool compressed, std::size_t original_size);

}  // namespace quell::store
