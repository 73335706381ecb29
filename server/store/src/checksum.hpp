// The checksum both backends keep beside a stored result (outcome result_checksum /
// served_checksum): FNV-1a, 64 bits. It finds torn or flipped bytes, not an adversary's edits.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace quell::store {

constexpr std::uint64_t kFnvOffset = 0xcbf29ce484222325ULL;

inline std::uint64_t fnv1a(std::uint64_t hash, std::string_view text) {
  for (unsigned char c : text) {
    hash ^= c;
    hash *= 0x100000001b3ULL;
  }
  return hash;
}

inline std::string checksum_text(std::uint64_t hash) {
  char out[32];
  std::snprintf(out, sizeof out, "fnv1a64:%016llx", static_cast<unsigned long long>(hash));
  return out;
}

inline std::string checksum_of(std::string_view text) {
  return checksum_text(fnv1a(kFnvOffset, text));
}

}  // namespace quell::store
