// libFuzzer target: C7 measurement text as CSV (measurement_from_csv, with and without a
// sample time in the query) and as JSON (parse_json -> measurement_from_json).
#include <cstddef>
#include <cstdint>

#include "fuzz_support.hpp"
#include "quell/codec/json_codec.hpp"
#include "quell/codec/measurement_codec.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quell;
  const std::string_view text = fuzz::as_text(data, size);
  fuzz::accepted([&] { (void)codec::measurement_from_csv(text, {}); });
  fuzz::accepted([&] {
    (void)codec::measurement_from_csv(text, {{"sample_time_s", "0.001"}, {"quantity", "position"}});
  });
  nlohmann::json document;
  if (!fuzz::accepted([&] { document = codec::parse_json(text); })) return 0;
  fuzz::accepted([&] { (void)codec::measurement_from_json(document); });
  return 0;
}
