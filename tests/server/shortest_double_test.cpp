// write_shortest against std::to_chars (the definition it must equal, byte for byte), over
// random bit patterns, the ranges a result holds, and the edge cases of the fast path.
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "quell/codec/shortest_double.hpp"

namespace quell::codec {
namespace {

std::string reference(double v) {
  char buf[64];
  return {buf, std::to_chars(buf, buf + sizeof buf, v).ptr};
}

std::string ours(double v) {
  char buf[kShortestDoubleChars];
  return {buf, write_shortest(buf, v)};
}

void expect_same(double v) {
  ASSERT_EQ(ours(v), reference(v)) << "bits 0x" << std::hex << std::bit_cast<std::uint64_t>(v);
}

TEST(ShortestDouble, EqualsToCharsOnRandomBitPatterns) {
  std::mt19937_64 rng(1);
  for (int i = 0; i < 300000; ++i) {
    const double v = std::bit_cast<double>(rng());
    if (std::isfinite(v)) expect_same(v);
  }
}

TEST(ShortestDouble, EqualsToCharsOnTheFastRangeAndAroundIt) {
  // Log-uniform over 2^-25 .. 2^56 (the fast path is 2^-21 .. 2^52), both signs.
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> exponent(-25, 56);
  for (int i = 0; i < 300000; ++i) {
    const double v = std::exp2(exponent(rng));
    expect_same(i % 2 ? v : -v);
  }
}

TEST(ShortestDouble, EqualsToCharsOnPositionsInMillimetres) {
  // What a result holds: positions of +-200 mm, and short decimals a user typed.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> position(-200, 200);
  std::uniform_int_distribution<int> typed(-200000, 200000);
  for (int i = 0; i < 200000; ++i) {
    expect_same(position(rng));
    expect_same(typed(rng) / 1000.0);
    expect_same(typed(rng) / 8.0);
  }
}

TEST(ShortestDouble, EqualsToCharsOnEdgeCases) {
  const double special[] = {0.0,
                            -0.0,
                            1.0,
                            0.1,
                            0.2,
                            0.3,
                            1e-7,
                            1e15,
                            1e16,
                            1e21,
                            1e22,
                            123456.0,
                            5e-324,
                            std::numeric_limits<double>::min(),
                            std::numeric_limits<double>::max(),
                            9007199254740991.0,
                            4503599627370496.0,
                            4503599627370497.0};
  for (const double v : special) expect_same(v);
  // Powers of ten and two with their neighbours, where the interval ends and the choice
  // between fixed and scientific notation change.
  for (int e = -30; e <= 30; ++e)
    for (const double base :
         {std::pow(10.0, e), std::exp2(e), std::exp2(e - 21), std::exp2(e + 22)}) {
      double v = base;
      for (int step = 0; step < 4; ++step) v = std::nextafter(v, 0.0);
      for (int step = 0; step < 8; ++step, v = std::nextafter(v, 1e300)) expect_same(v);
    }
  // Integers (fixed notation with trailing zeros) and halves (ties between two candidates).
  for (std::int64_t k = 1; k < 200000; k += 7) {
    expect_same(static_cast<double>(k));
    expect_same(k + 0.5);
    expect_same(static_cast<double>(k) * 1e10);
  }
}

}  // namespace
}  // namespace quell::codec
