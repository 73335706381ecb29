// libFuzzer target: C1 plant text -> parse_json -> plant_from_json (all model types, measured
// ones fitted). An accepted plant must survive its own round trip: plant_to_json, then
// plant_from_json again (the codec's documented promise).
#include <cstddef>
#include <cstdint>

#include "fuzz_support.hpp"
#include "quell/codec/json_codec.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quell;
  nlohmann::json document;
  if (!fuzz::accepted([&] { document = codec::parse_json(fuzz::as_text(data, size)); })) return 0;
  codec::PlantRecord plant;
  if (!fuzz::accepted([&] { plant = codec::plant_from_json(document); })) return 0;
  const nlohmann::json again = codec::plant_to_json(plant);
  if (!fuzz::accepted([&] { (void)codec::plant_from_json(again); })) {
    std::fprintf(stderr, "accepted plant refused after its round trip: %s\n", again.dump().c_str());
    std::abort();
  }
  return 0;
}
