// Shortest round-trip formatting. A result is ~10^4 numbers per axis and series, nearly all in
// [2^-21, 2^52) (positions in mm). There v = m 2^-s with s in [1, 73], and the interval of reals
// that round to v, ((2m - 1) / 2^(s+1), (2m + 1) / 2^(s+1)), scaled by 10^p with 10^p just above
// 2^s, is exact in 128-bit integers: the shortest decimal in it is found by integer division,
// about a third of the instructions of libstdc++'s general Ryu path, which takes all the rest.
#include "quell/codec/shortest_double.hpp"

#include <array>
#include <bit>
#include <charconv>
#include <cstdint>
#include <cstring>

namespace quell::codec {
namespace {

__extension__ using uint128 = unsigned __int128;  // GCC and Clang; -Wpedantic needs the marker

constexpr std::uint64_t kPow10[20] = {1ULL,
                                      10ULL,
                                      100ULL,
                                      1000ULL,
                                      10000ULL,
                                      100000ULL,
                                      1000000ULL,
                                      10000000ULL,
                                      100000000ULL,
                                      1000000000ULL,
                                      10000000000ULL,
                                      100000000000ULL,
                                      1000000000000ULL,
                                      10000000000000ULL,
                                      100000000000000ULL,
                                      1000000000000000ULL,
                                      10000000000000000ULL,
                                      100000000000000000ULL,
                                      1000000000000000000ULL,
                                      10000000000000000000ULL};

uint128 pow10_128(int p) {  // p <= 22
  return p < 20 ? uint128{kPow10[p]} : uint128{kPow10[p - 19]} * kPow10[19];
}

/// "00" "01" ... "99".
constexpr auto kDigitPairs = [] {
  std::array<char, 200> pairs{};
  for (int i = 0; i < 100; ++i) {
    pairs[2 * i] = static_cast<char>('0' + i / 10);
    pairs[2 * i + 1] = static_cast<char>('0' + i % 10);
  }
  return pairs;
}();

/// Exactly 8 digits of n < 10^8, leading zeros included, two per multiplication: t is n / 10^6
/// in 32.32 fixed point, rounded up so that each step's integer part is the next pair
/// (J. Jeon's "jeaiii" method; this magic and the +1 were checked for every n < 10^8).
void write_8_digits(char* out, std::uint32_t n) {
  std::uint64_t t = (std::uint64_t{n} * 281474977ULL >> 16) + 1;
  for (int i = 0; i < 4; ++i, t = (t & 0xffffffffULL) * 100)
    std::memcpy(out + 2 * i, &kDigitPairs[2 * (t >> 32)], 2);
}

int decimal_digits(std::uint64_t c) {              // c > 0
  const int t = (std::bit_width(c) * 1233) >> 12;  // floor(log10 2^bit_width), or one less
  return t + (c >= kPow10[t] ? 1 : 0);
}

/// c * 10^x as printf's %f or %e would write it with exactly c's digits, the shorter of the
/// two, %f on a tie (the rule of std::to_chars without a format). Copies have fixed sizes
/// (they compile to a few vector moves): out needs kShortestDoubleChars of room.
char* write_decimal(char* out, std::uint64_t c, int x) {
  // c < 10^17: 24 digit places, the digits right-aligned, 24 bytes of slack for the copies.
  char buffer[48];
  write_8_digits(buffer, static_cast<std::uint32_t>(c / 10000000000000000ULL));
  write_8_digits(buffer + 8, static_cast<std::uint32_t>(c / 100000000 % 100000000));
  write_8_digits(buffer + 16, static_cast<std::uint32_t>(c % 100000000));
  const int n = decimal_digits(c);
  const char* digits = buffer + 24 - n;
  const int e = n - 1 + x;  // scientific exponent
  const int abs_e = e < 0 ? -e : e;
  const int scientific_length = n + (n > 1 ? 1 : 0) + 2 + (abs_e >= 100 ? 3 : 2);
  const int fixed_length = x >= 0 ? n + x : (e >= 0 ? n + 1 : n + 1 - e);
  if (fixed_length <= scientific_length) {
    if (x >= 0) {  // an integer: x <= 4 here, or scientific would be shorter
      std::memcpy(out, digits, 24);
      std::memset(out + n, '0', 8);
      return out + n + x;
    }
    if (e >= 0) {  // d.ddd
      std::memcpy(out, digits, 24);
      std::memcpy(out + e + 2, digits + e + 1, 24);
      out[e + 1] = '.';
      return out + n + 1;
    }
    std::memset(out, '0', 8);  // 0.000ddd: -e - 1 <= 4 zeros, or scientific would be shorter
    out[1] = '.';
    std::memcpy(out + 1 - e, digits, 24);
    return out + n + 1 - e;
  }
  *out = digits[0];
  std::memcpy(out + 2, digits + 1, 24);
  out[1] = '.';
  out += n > 1 ? n + 1 : 1;
  *out++ = 'e';
  *out++ = e < 0 ? '-' : '+';
  if (abs_e >= 100) *out++ = static_cast<char>('0' + abs_e / 100);
  std::memcpy(out, &kDigitPairs[2 * (abs_e % 100)], 2);
  return out + 2;
}

}  // namespace

char* write_shortest(char* first, double v) {
  const auto bits = std::bit_cast<std::uint64_t>(v);
  const std::uint64_t fraction = bits & ((std::uint64_t{1} << 52) - 1);
  const int biased_exponent = static_cast<int>((bits >> 52) & 0x7ff);
  const int s = 1075 - biased_exponent;  // v = m 2^-s
  // Outside the fast range, and powers of two (their interval is narrower below than above).
  if (fraction == 0 || biased_exponent == 0 || s < 1 || s > 73)
    return std::to_chars(first, first + kShortestDoubleChars, v).ptr;
  if (bits >> 63) *first++ = '-';
  const std::uint64_t m = fraction | (std::uint64_t{1} << 52);
  // p = ceil(s log10 2) (never an integer for s > 0), so 1 < 10^p / 2^s < 10: the scaled
  // interval is wider than 1 and narrower than 10.
  const int p = ((s * 78913) >> 18) + 1;
  const uint128 scale = pow10_128(p);
  // The interval's ends (2m -+ 1) 10^p / 2^(s+1) are never integers (the numerator has p < s + 1
  // factors of two), so whether they round to v does not matter here.
  const uint128 scaled = uint128{m} * scale;  // v 10^p = scaled / 2^s
  const uint128 low = 2 * scaled - scale, high = 2 * scaled + scale;
  auto lo = static_cast<std::uint64_t>(low >> (s + 1)) + 1;
  auto hi = static_cast<std::uint64_t>(high >> (s + 1));
  // Fewest digits: divide by 10 while a multiple of the next power of ten stays inside.
  int j = 0;
  for (;;) {
    const std::uint64_t lo10 = lo / 10 + (lo % 10 != 0), hi10 = hi / 10;
    if (lo10 > hi10) break;
    lo = lo10, hi = hi10, ++j;
  }
  std::uint64_t c = lo;  // j > 0: the interval (narrower than 10) holds one multiple of 10^j
  if (j == 0) {  // several integers fit: the one nearest v (inside: the interval is symmetric
                 // about v and wider than 1), ties to even
    const auto whole = static_cast<std::uint64_t>(scaled >> s);
    const uint128 remainder = scaled & ((uint128{1} << s) - 1), half = uint128{1} << (s - 1);
    c = whole + ((remainder > half || (remainder == half && (whole & 1))) ? 1 : 0);
  }
  return write_decimal(first, c, j - p);
}

}  // namespace quell::codec
