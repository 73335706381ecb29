// libFuzzer target: every 8 bytes of input are a double; write_shortest must write exactly what
// std::to_chars writes (the shortest round-trip text, its definition) for every finite one.
#include <bit>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string_view>

#include "quell/codec/shortest_double.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  for (std::size_t offset = 0; offset + 8 <= size; offset += 8) {
    std::uint64_t bits;
    std::memcpy(&bits, data + offset, 8);
    const double v = std::bit_cast<double>(bits);
    if (!std::isfinite(v)) continue;
    char ours[quell::codec::kShortestDoubleChars], reference[64];
    const std::string_view a(ours, quell::codec::write_shortest(ours, v) - ours);
    const std::string_view b(reference,
                             std::to_chars(reference, reference + 64, v).ptr - reference);
    if (a != b) {
      std::fprintf(stderr, "bits 0x%016llx: write_shortest '%.*s', to_chars '%.*s'\n",
                   static_cast<unsigned long long>(bits), static_cast<int>(a.size()), a.data(),
                   static_cast<int>(b.size()), b.data());
      std::abort();
    }
  }
  return 0;
}
