// libFuzzer target: C2 job text -> parse_json -> read_job and job_from_json (which adds core's
// validation). A plant_id "stage-x" resolves to a stored modal plant, others are unknown.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.hpp"
#include "quell/codec/json_codec.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quell;
  static const codec::PlantResolver resolve =
      [](const std::string& id) -> std::optional<PlantModel> {
    if (id != "stage-x") return std::nullopt;
    return ModalModel{{Mode{.frequency_hz = 20.5, .damping_ratio = 0.09, .alpha = 16590}}};
  };
  nlohmann::json document;
  if (!fuzz::accepted([&] { document = codec::parse_json(fuzz::as_text(data, size)); })) return 0;
  fuzz::accepted([&] { (void)codec::read_job(document, resolve); });
  fuzz::accepted([&] { (void)codec::job_from_json(document, resolve); });
  return 0;
}
