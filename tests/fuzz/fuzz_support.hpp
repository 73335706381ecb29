// What every fuzz target asserts: input may be refused, but only with quell::InvalidInput
// naming its problem. Any other exception escapes the target (libFuzzer reports it as a
// crash via std::terminate), as do sanitizer findings.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "quell/error.hpp"

namespace quell::fuzz {

inline std::string_view as_text(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

/// Runs `step`; an InvalidInput is a clean refusal (false), but it must say what is wrong.
template <class Step>
bool accepted(Step&& step) {
  try {
    step();
    return true;
  } catch (const InvalidInput& error) {
    if (error.problem().empty()) {
      std::fprintf(stderr, "InvalidInput without a problem (field '%s')\n", error.field().c_str());
      std::abort();
    }
    return false;
  }
}

}  // namespace quell::fuzz
