// JSON text -> document: parser errors become InvalidInput; repeated keys are refused.
#include <array>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "codec_test_support.hpp"
#include "quell/codec/json_codec.hpp"

namespace quell::codec {
namespace {

using nlohmann::json;
using testing::expect_invalid;

TEST(ParseJson, ParsesAValidDocument) {
  const json document = parse_json(R"({"a": [1, 2.5, {"b": null}], "c": "d"})");
  EXPECT_EQ(document["a"][1], 2.5);
  EXPECT_EQ(document["c"], "d");
}

TEST(ParseJson, SyntaxErrorGivesLineAndColumn) {
  expect_invalid([] { parse_json("{\n  \"a\": [1, 2\n}"); }, "",
                 "invalid JSON at line 3, column 1");
}

TEST(ParseJson, NanLiteralIsRefused) {
  expect_invalid([] { parse_json(R"({"sample_time_s": NaN})"); }, "", "invalid JSON at line 1");
}

TEST(ParseJson, InfinityLiteralIsRefused) {
  expect_invalid([] { parse_json(R"([Infinity])"); }, "", "invalid JSON");
}

TEST(ParseJson, NumberOverflowIsRefused) {
  expect_invalid([] { parse_json(R"({"settle_s": 1e400})"); }, "",
                 "invalid JSON at line 1, column 14: number overflow parsing '1e400'");
}

TEST(ParseJson, EmptyTextIsRefused) {
  expect_invalid([] { parse_json(""); }, "", "invalid JSON");
}

TEST(ParseJson, DuplicateTopLevelKeyIsRefused) {
  expect_invalid([] { parse_json(R"({"settle_s": 0.1, "axes": [], "settle_s": 0.2})"); },
                 "settle_s", "duplicate key");
}

TEST(ParseJson, DuplicateNestedKeyNamesItsPath) {
  expect_invalid(
      [] { parse_json(R"({"axes": [{"name": "x"}, [0, {}], {"name": "y", "name": "z"}]})"); },
      "axes[2].name", "duplicate key");
}

TEST(ParseJson, EqualKeysInDifferentObjectsAreFine) {
  EXPECT_NO_THROW(parse_json(R"({"a": {"v": 1}, "b": {"v": 2}, "c": [{"v": 3}, {"v": 4}]})"));
}

}  // namespace
}  // namespace quell::codec

namespace quell::codec {
namespace {

using nlohmann::json;

// The reference for what is valid JSON and which document it denotes: nlohmann's own parser
// (with a callback that notices repeated keys, which ours refuses and nlohmann keeps).
struct Reference {
  bool valid = false;
  bool duplicate_key = false;
  json document;
};

Reference reference_parse(const std::string& text) {
  Reference result;
  std::vector<std::set<std::string>> keys;
  const auto callback = [&](int, json::parse_event_t event, json& parsed) {
    if (event == json::parse_event_t::object_start) keys.emplace_back();
    if (event == json::parse_event_t::object_end) keys.pop_back();
    if (event == json::parse_event_t::key &&
        !keys.back().insert(parsed.get<std::string>()).second) {
      result.duplicate_key = true;
    }
    return true;
  };
  result.document = json::parse(text, callback, /*allow_exceptions=*/false);
  result.valid = !result.document.is_discarded();
  return result;
}

// Random JSON text with the corners of the grammar: numbers near the 64-bit and double limits,
// escapes, surrogate pairs, raw UTF-8, odd whitespace.
class RandomJson {
 public:
  explicit RandomJson(unsigned seed) : rng_(seed) {}

  std::string document() {
    std::string text;
    value(text, 0);
    return text;
  }

  std::string mutate(std::string text) {
    static constexpr std::string_view kBytes = "{}[]\":,\\-+.eE0123456789 \n\tu\x01\x80\xC3\xED";
    const int edits = 1 + pick(3);
    for (int i = 0; i < edits && !text.empty(); ++i) {
      const std::size_t at = static_cast<std::size_t>(pick(static_cast<int>(text.size())));
      const char byte = pick(4) == 0 ? static_cast<char>(pick(256))
                                     : kBytes[static_cast<std::size_t>(pick(kBytes.size()))];
      switch (pick(3)) {
        case 0:
          text.erase(at, 1);
          break;
        case 1:
          text.insert(at, 1, byte);
          break;
        default:
          text[at] = byte;
      }
    }
    return text;
  }

 private:
  int pick(std::size_t n) { return static_cast<int>(rng_() % n); }

  void space(std::string& text) {
    static constexpr std::string_view kSpace[] = {"", "", " ", "\n", "\t", "\r\n  "};
    text += kSpace[pick(std::size(kSpace))];
  }

  void value(std::string& text, int depth) {
    space(text);
    switch (pick(depth > 4 ? 4 : 6)) {
      case 0:
        number(text);
        break;
      case 1:
        string(text);
        break;
      case 2:
        text +=
            std::array<const char*, 3>{"true", "false", "null"}[static_cast<std::size_t>(pick(3))];
        break;
      case 3:
        number(text);
        break;
      case 4: {
        text += '[';
        const int n = pick(5);
        for (int i = 0; i < n; ++i) {
          if (i > 0) text += ',';
          value(text, depth + 1);
        }
        space(text);
        text += ']';
        break;
      }
      default: {
        text += '{';
        const int n = pick(5);
        for (int i = 0; i < n; ++i) {
          if (i > 0) text += ',';
          space(text);
          string(text, /*key=*/true);
          space(text);
          text += ':';
          value(text, depth + 1);
        }
        space(text);
        text += '}';
      }
    }
    space(text);
  }

  void number(std::string& text) {
    static constexpr std::string_view kNumbers[] = {"0",
                                                    "-0",
                                                    "7",
                                                    "-12",
                                                    "3.25",
                                                    "-0.0",
                                                    "1e5",
                                                    "2E-3",
                                                    "6.02e+23",
                                                    "-1.5e-7",
                                                    "9223372036854775807",
                                                    "-9223372036854775808",
                                                    "-9223372036854775809",
                                                    "18446744073709551615",
                                                    "18446744073709551616",
                                                    "1e308",
                                                    "1.7976931348623157e308",
                                                    "1e400",
                                                    "-1e400",
                                                    "1e-400",
                                                    "4.9e-324",
                                                    "2.2250738585072014e-308",
                                                    "0.1000000000000000055511151231257827",
                                                    "123456789012345678901234567890"};
    if (pick(2) == 0) {
      text += kNumbers[pick(std::size(kNumbers))];
    } else {
      text += std::to_string(static_cast<int>(rng_() % 200000) - 100000);
      if (pick(2) == 0) text += "." + std::to_string(rng_() % 100000);
      if (pick(3) == 0) text += "e" + std::to_string(static_cast<int>(rng_() % 40) - 20);
    }
  }

  void string(std::string& text, bool key = false) {
    static constexpr std::string_view kPieces[] = {"a",
                                                   "name",
                                                   "desired",
                                                   " ",
                                                   "\\\"",
                                                   "\\\\",
                                                   "\\/",
                                                   "\\b\\f\\n\\r\\t",
                                                   "\\u0041",
                                                   "\\u00e9",
                                                   "\\u0000",
                                                   "\\ud83d\\ude00",
                                                   "\\uD834\\uDD1E",
                                                   "\xC3\xA9",
                                                   "\xE2\x82\xAC",
                                                   "\xF0\x9F\x98\x80",
                                                   "~"};
    text += '"';
    const int n = key ? 1 + pick(2) : pick(4);
    for (int i = 0; i < n; ++i) text += kPieces[pick(key ? 3 : std::size(kPieces))];
    text += '"';
  }

  std::mt19937 rng_;
};

// Every random document and every mutation of it: both parsers accept it and give the same
// document (dump() tells 1 from 1.0 and -0.0 from 0), or both refuse it; repeated keys are
// refused by ours with "duplicate key".
TEST(ParseJson, AgreesWithNlohmannOnRandomAndMutatedDocuments) {
  RandomJson random(20261214);
  int valid = 0, invalid = 0;
  for (int round = 0; round < 4000; ++round) {
    const std::string original = random.document();
    for (const std::string& text : {original, random.mutate(original), random.mutate(original)}) {
      const Reference expected = reference_parse(text);
      std::optional<json> got;
      std::string problem;
      try {
        got = parse_json(text);
      } catch (const InvalidInput& error) {
        problem = error.problem();
      }
      if (expected.valid && !expected.duplicate_key) {
        ASSERT_TRUE(got.has_value()) << "refused valid JSON: " << text << "\n" << problem;
        ASSERT_EQ(got->dump(), expected.document.dump()) << text;
        ++valid;
      } else if (expected.valid) {
        ASSERT_FALSE(got.has_value()) << "accepted a repeated key: " << text;
        EXPECT_EQ(problem, "duplicate key") << text;
        ++invalid;
      } else {
        ASSERT_FALSE(got.has_value()) << "accepted invalid JSON: " << text;
        // A repeated key before the syntax error is reported first.
        if (problem != "duplicate key") {
          EXPECT_THAT(problem, ::testing::StartsWith("invalid JSON at line ")) << text;
        }
        ++invalid;
      }
    }
  }
  // The generator must exercise both sides.
  EXPECT_GT(valid, 3000);
  EXPECT_GT(invalid, 3000);
}

TEST(ParseJson, DeepNestingIsRefusedNotACrash) {
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  expect_invalid([&] { parse_json(deep); }, "", "nested deeper than");
  EXPECT_NO_THROW(parse_json(std::string(200, '[') + std::string(200, ']')));
}

TEST(ParseJson, NumbersKeepNlohmannsTypes) {
  const json document = parse_json(R"([1, -1, 1.0, 18446744073709551616, 1e-400])");
  EXPECT_TRUE(document[0].is_number_unsigned());
  EXPECT_TRUE(document[1].is_number_integer());
  EXPECT_TRUE(document[2].is_number_float());
  EXPECT_TRUE(document[3].is_number_float());
  EXPECT_EQ(document[4].get<double>(), 0.0);
}

TEST(ParseJson, InvalidUtf8AndControlCharactersAreRefused) {
  expect_invalid([] { parse_json("[\"\xC3\"]"); }, "", "invalid UTF-8");
  expect_invalid([] { parse_json("[\"\xED\xA0\x80\"]"); }, "", "invalid UTF-8");  // surrogate
  expect_invalid([] { parse_json("[\"a\tb\"]"); }, "", "must be escaped");
  expect_invalid([] { parse_json(R"(["\ud800"])"); }, "", "surrogate");
}

}  // namespace
}  // namespace quell::codec
