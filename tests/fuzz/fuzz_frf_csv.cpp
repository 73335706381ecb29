// libFuzzer target: FRF upload text (CSV) -> frf_from_csv, with the columns from the header
// and forced to real/imag and magnitude/phase.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.hpp"
#include "quell/codec/frf_codec.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quell;
  const std::string_view text = fuzz::as_text(data, size);
  for (const auto columns : {codec::CsvColumns::kAuto, codec::CsvColumns::kRealImag,
                             codec::CsvColumns::kMagnitudePhase}) {
    fuzz::accepted([&] { (void)codec::frf_from_csv(text, columns); });
  }
  return 0;
}
