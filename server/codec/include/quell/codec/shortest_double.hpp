// The shortest text that parses back to a double, exactly as std::to_chars(first, last, double)
// writes it (fixed or scientific, whichever is shorter), for writing long number arrays fast.
#pragma once

namespace quell::codec {

/// Room that write_shortest needs at first: the text is at most 24 characters
/// ("-2.2250738585072014e-308"); the rest lets it copy digits in fixed-size blocks.
inline constexpr int kShortestDoubleChars = 48;

/// Writes the finite value v at first (kShortestDoubleChars of room) and returns the end.
char* write_shortest(char* first, double v);

}  // namespace quell::codec
