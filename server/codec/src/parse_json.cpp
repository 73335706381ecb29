// JSON text -> nlohmann::json, strict RFC 8259, errors as InvalidInput with line and column.
//
// Our own recursive-descent reader instead of nlohmann's parser: nlohmann's lexer goes char by
// char through a token buffer and strtod, 58 M instructions for a seed-sized job (400 kB, 20,000
// numbers) — more than the solve. This one scans spans and converts numbers with from_chars.
// It builds the same document: integers that fit stay (un)signed integers, others become
// doubles; strings are checked to be UTF-8; a UTF-8 byte order mark is skipped. Unlike
// nlohmann, a repeated key is refused (nlohmann keeps the last one silently) with its path.
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "json_node.hpp"
#include "quell/codec/json_codec.hpp"
#include "quell/error.hpp"

namespace quell::codec {
namespace {

using nlohmann::json;

// Deeper documents are refused rather than risk the stack (no valid C1/C2 document nests > 8).
constexpr int kMaxDepth = 256;

bool is_digit(char c) {
  return c >= '0' && c <= '9';
}

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

void append_utf8(std::string& out, std::uint32_t code) {
  if (code < 0x80) {
    out += static_cast<char>(code);
  } else if (code < 0x800) {
    out += static_cast<char>(0xC0 | (code >> 6));
    out += static_cast<char>(0x80 | (code & 0x3F));
  } else if (code < 0x10000) {
    out += static_cast<char>(0xE0 | (code >> 12));
    out += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (code & 0x3F));
  } else {
    out += static_cast<char>(0xF0 | (code >> 18));
    out += static_cast<char>(0x80 | ((code >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (code & 0x3F));
  }
}

// Length of the well-formed UTF-8 sequence at p (RFC 3629 table), or 0.
std::size_t utf8_sequence_length(const unsigned char* p, const unsigned char* end) {
  const auto in = [&](std::size_t i, unsigned lo, unsigned hi) {
    return p + i < end && p[i] >= lo && p[i] <= hi;
  };
  const unsigned c = p[0];
  if (c >= 0xC2 && c <= 0xDF) return in(1, 0x80, 0xBF) ? 2 : 0;
  if (c == 0xE0) return in(1, 0xA0, 0xBF) && in(2, 0x80, 0xBF) ? 3 : 0;
  if ((c >= 0xE1 && c <= 0xEC) || c == 0xEE || c == 0xEF) {
    return in(1, 0x80, 0xBF) && in(2, 0x80, 0xBF) ? 3 : 0;
  }
  if (c == 0xED) return in(1, 0x80, 0x9F) && in(2, 0x80, 0xBF) ? 3 : 0;
  if (c == 0xF0) return in(1, 0x90, 0xBF) && in(2, 0x80, 0xBF) && in(3, 0x80, 0xBF) ? 4 : 0;
  if (c >= 0xF1 && c <= 0xF3) {
    return in(1, 0x80, 0xBF) && in(2, 0x80, 0xBF) && in(3, 0x80, 0xBF) ? 4 : 0;
  }
  if (c == 0xF4) return in(1, 0x80, 0x8F) && in(2, 0x80, 0xBF) && in(3, 0x80, 0xBF) ? 4 : 0;
  return 0;
}

class Reader {
 public:
  explicit Reader(std::string_view text)
      : begin_(text.data()), p_(text.data()), end_(text.data() + text.size()) {}

  json document() {
    if (end_ - p_ >= 3 && std::string_view(p_, 3) == "\xEF\xBB\xBF") p_ += 3;
    skip_whitespace();
    json value = read_value(0);
    skip_whitespace();
    if (p_ != end_) fail("unexpected " + describe_here() + " after the JSON value");
    return value;
  }

 private:
  // Which member or element of each open container the reader is in, for error paths.
  struct Step {
    const std::string* key = nullptr;  // objects
    std::size_t index = 0;             // arrays
  };

  [[noreturn]] void fail(const std::string& problem) const {
    std::size_t line = 1;
    const char* line_start = begin_;
    for (const char* c = begin_; c < p_; ++c) {
      if (*c == '\n') {
        ++line;
        line_start = c + 1;
      }
    }
    throw InvalidInput("", "invalid JSON at line " + std::to_string(line) + ", column " +
                               std::to_string(p_ - line_start + 1) + ": " + problem);
  }

  std::string describe_here() const {
    if (p_ == end_) return "end of input";
    const auto c = static_cast<unsigned char>(*p_);
    if (c >= 0x20 && c < 0x7F) return std::string("'") + *p_ + "'";
    static constexpr char kHex[] = "0123456789abcdef";
    return std::string("byte 0x") + kHex[c >> 4] + kHex[c & 0xF];
  }

  std::string path() const {
    std::string path;
    for (const Step& step : steps_) {
      path = step.key ? detail::join_path(path, *step.key) : detail::join_index(path, step.index);
    }
    return path;
  }

  void skip_whitespace() {
    while (p_ != end_ && (*p_ == ' ' || *p_ == '\n' || *p_ == '\r' || *p_ == '\t')) ++p_;
  }

  void expect(char c, const char* what) {
    if (p_ == end_ || *p_ != c)
      fail(std::string("expected ") + what + ", found " + describe_here());
    ++p_;
  }

  json read_value(int depth) {
    if (p_ == end_) fail("expected a value, found end of input");
    switch (*p_) {
      case '{':
        return read_object(depth + 1);
      case '[':
        return read_array(depth + 1);
      case '"':
        return read_string();
      case 't':
        return read_literal("true", json(true));
      case 'f':
        return read_literal("false", json(false));
      case 'n':
        return read_literal("null", json(nullptr));
      default:
        if (*p_ == '-' || is_digit(*p_)) return read_number();
        fail("expected a value, found " + describe_here());
    }
  }

  json read_literal(std::string_view word, json value) {
    if (static_cast<std::size_t>(end_ - p_) < word.size() ||
        std::string_view(p_, word.size()) != word) {
      fail("invalid literal (expected '" + std::string(word) + "')");
    }
    p_ += word.size();
    return value;
  }

  json read_object(int depth) {
    if (depth > kMaxDepth) fail("nested deeper than " + std::to_string(kMaxDepth) + " levels");
    ++p_;  // '{'
    json object = json::object();
    auto& members = object.get_ref<json::object_t&>();
    skip_whitespace();
    if (p_ != end_ && *p_ == '}') {
      ++p_;
      return object;
    }
    steps_.emplace_back();
    while (true) {
      if (p_ == end_ || *p_ != '"') fail("expected a string key, found " + describe_here());
      std::string key = read_string_text();
      steps_.back().key = &key;
      if (members.find(key) != members.end()) throw InvalidInput(path(), "duplicate key");
      skip_whitespace();
      expect(':', "':' after an object key");
      skip_whitespace();
      json value = read_value(depth);
      members.emplace(std::move(key), std::move(value));
      steps_.back().key = nullptr;
      skip_whitespace();
      if (p_ != end_ && *p_ == ',') {
        ++p_;
        skip_whitespace();
        continue;
      }
      expect('}', "',' or '}' after an object member");
      break;
    }
    steps_.pop_back();
    return object;
  }

  json read_array(int depth) {
    if (depth > kMaxDepth) fail("nested deeper than " + std::to_string(kMaxDepth) + " levels");
    ++p_;  // '['
    json array = json::array();
    auto& elements = array.get_ref<json::array_t&>();
    skip_whitespace();
    if (p_ != end_ && *p_ == ']') {
      ++p_;
      return array;
    }
    steps_.emplace_back();
    while (true) {
      steps_.back().index = elements.size();
      elements.push_back(read_value(depth));
      skip_whitespace();
      if (p_ != end_ && *p_ == ',') {
        ++p_;
        skip_whitespace();
        continue;
      }
      expect(']', "',' or ']' after an array element");
      break;
    }
    steps_.pop_back();
    return array;
  }

  json read_string() { return json(read_string_text()); }

  std::string read_string_text() {
    ++p_;  // '"'
    const char* start = p_;
    // Fast path: printable ASCII without escapes, which is every key and name in practice.
    while (p_ != end_ && *p_ != '"' && *p_ != '\\' && static_cast<unsigned char>(*p_) >= 0x20 &&
           static_cast<unsigned char>(*p_) < 0x80) {
      ++p_;
    }
    std::string text(start, p_);
    while (true) {
      if (p_ == end_) fail("unterminated string");
      const auto c = static_cast<unsigned char>(*p_);
      if (c == '"') {
        ++p_;
        return text;
      }
      if (c == '\\') {
        read_escape(text);
      } else if (c < 0x20) {
        fail("control character " + describe_here() + " must be escaped in a string");
      } else if (c < 0x80) {
        text += *p_++;
      } else {
        const auto* u = reinterpret_cast<const unsigned char*>(p_);
        const std::size_t length =
            utf8_sequence_length(u, reinterpret_cast<const unsigned char*>(end_));
        if (length == 0) fail("invalid UTF-8 in a string");
        text.append(p_, length);
        p_ += length;
      }
    }
  }

  void read_escape(std::string& text) {
    ++p_;  // '\'
    if (p_ == end_) fail("unterminated string");
    const char c = *p_++;
    switch (c) {
      case '"':
      case '\\':
      case '/':
        text += c;
        return;
      case 'b':
        text += '\b';
        return;
      case 'f':
        text += '\f';
        return;
      case 'n':
        text += '\n';
        return;
      case 'r':
        text += '\r';
        return;
      case 't':
        text += '\t';
        return;
      case 'u':
        break;
      default:
        --p_;
        fail("invalid escape: a backslash followed by " + describe_here());
    }
    std::uint32_t code = read_hex4();
    if (code >= 0xDC00 && code <= 0xDFFF) fail("\\u escape of a lone low surrogate");
    if (code >= 0xD800 && code <= 0xDBFF) {
      if (end_ - p_ < 2 || p_[0] != '\\' || p_[1] != 'u') {
        fail("\\u escape of a high surrogate without its low surrogate");
      }
      p_ += 2;
      const std::uint32_t low = read_hex4();
      if (low < 0xDC00 || low > 0xDFFF) fail("\\u escape of a high surrogate without its low one");
      code = 0x10000 + ((code - 0xD800) << 10) + (low - 0xDC00);
    }
    append_utf8(text, code);
  }

  std::uint32_t read_hex4() {
    std::uint32_t code = 0;
    for (int i = 0; i < 4; ++i, ++p_) {
      const int digit = p_ == end_ ? -1 : hex_value(*p_);
      if (digit < 0) fail("\\u must be followed by four hexadecimal digits");
      code = code * 16 + static_cast<std::uint32_t>(digit);
    }
    return code;
  }

  void read_digits(const char* after) {
    if (p_ == end_ || !is_digit(*p_)) fail(std::string("expected a digit ") + after);
    while (p_ != end_ && is_digit(*p_)) ++p_;
  }

  json read_number() {
    const char* start = p_;
    const bool negative = *p_ == '-';
    if (negative) ++p_;
    if (p_ != end_ && *p_ == '0') {
      ++p_;
      if (p_ != end_ && is_digit(*p_)) fail("a number must not have leading zeros");
    } else {
      read_digits(negative ? "after '-'" : "");
    }
    bool integral = true;
    if (p_ != end_ && *p_ == '.') {
      ++p_;
      read_digits("after the decimal point");
      integral = false;
    }
    if (p_ != end_ && (*p_ == 'e' || *p_ == 'E')) {
      ++p_;
      if (p_ != end_ && (*p_ == '+' || *p_ == '-')) ++p_;
      read_digits("in the exponent");
      integral = false;
    }
    if (integral) {
      // As nlohmann: an integer that does not fit 64 bits becomes a double.
      if (negative) {
        std::int64_t value = 0;
        if (std::from_chars(start, p_, value).ec == std::errc{}) return json(value);
      } else {
        std::uint64_t value = 0;
        if (std::from_chars(start, p_, value).ec == std::errc{}) return json(value);
      }
    }
    double value = 0;
    const auto [end, error] = std::from_chars(start, p_, value);
    if (error == std::errc::result_out_of_range) {
      // from_chars reports underflow too; strtod gives the nearest (subnormal or zero) value.
      const std::string text(start, p_);
      value = std::strtod(text.c_str(), nullptr);
      if (!std::isfinite(value)) {
        p_ = start;
        fail("number overflow parsing '" + text + "'");
      }
    } else if (error != std::errc{} || end != p_) {
      p_ = start;
      fail("invalid number");
    }
    return json(value);
  }

  const char* begin_;
  const char* p_;
  const char* end_;
  std::vector<Step> steps_;
};

}  // namespace

nlohmann::json parse_json(std::string_view text) {
  return Reader(text).document();
}

}  // namespace quell::codec
