// G-code text -> Toolpath: words, modal state (plane, units, distance mode, feed), moves.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <string>
#include <vector>

#include "quell/toolpath.hpp"
#include "toolpath_detail.hpp"

namespace quell {

const char* toolpath_axis_name(int axis) {
  static const char* names[] = {"x", "y", "z", "e"};
  return axis >= 0 && axis < kToolpathAxes ? names[axis] : "?";
}

GcodeError::GcodeError(std::string field, int line, std::string word, const std::string& problem)
    : InvalidInput(std::move(field),
                   "line " + std::to_string(line) + ", word '" + word + "': " + problem),
      line_(line),
      word_(std::move(word)),
      detail_(problem) {}

GcodeError GcodeError::at(const std::string& prefix) const {
  const std::string inner = field();
  return GcodeError(inner.empty() ? prefix : prefix + "." + inner, line_, word_, detail_);
}

namespace {

constexpr double kMmPerInch = 25.4;
constexpr const char* kSupportedG = "G0 G1 G2 G3 G4 G17 G18 G19 G20 G21 G28 G29 G90 G91 G91.1 G92";
/// M words after which a machine waits with the axes at rest (motion is synchronized):
/// stops, heat-and-wait, finish moves, filament change.
constexpr double kWaitingM[] = {0, 1, 109, 116, 190, 191, 226, 400, 600};
/// M words whose argument is free text to the end of the line.
constexpr int kTextM[] = {23, 28, 30, 32, 117, 118};

struct Word {
  char letter = 0;
  double value = 0;
  std::string text;  ///< as written ("G1", "X10.5")
};

int axis_of(char letter) {
  switch (letter) {
    case 'X':
      return 0;
    case 'Y':
      return 1;
    case 'Z':
      return 2;
    case 'E':
      return 3;
    default:
      return -1;
  }
}

/// The program's modal state and where the machine is.
struct ReaderState {
  ToolpathPoint position{};   ///< machine coordinates, mm
  ToolpathPoint offset{};     ///< G92: machine = program + offset
  std::optional<int> motion;  ///< 0..3
  detail::ArcPlane plane = detail::ArcPlane::kXY;
  double scale = 1;  ///< mm per program unit
  bool relative = false;
  bool relative_e = false;
  std::optional<double> feed_mm_s;
};

class LineReader {
 public:
  LineReader(std::string_view line, int number) : line_(line), number_(number) {}

  /// Splits the line into words; `rest` receives free text after a text-taking M word.
  std::vector<Word> words(std::string& rest) {
    std::vector<Word> out;
    std::size_t i = 0;
    while (i < line_.size()) {
      const char c = line_[i];
      if (std::isspace(static_cast<unsigned char>(c))) {
        ++i;
      } else if (c == ';') {
        break;
      } else if (c == '(') {
        const std::size_t close = line_.find(')', i);
        if (close == std::string_view::npos) fail("(", "comment without its closing ')'");
        i = close + 1;
      } else if (c == '*') {
        break;  // a host checksum ("N3 G1 X1*57"): not part of the program
      } else if (std::isalpha(static_cast<unsigned char>(c))) {
        out.push_back(word_at(i));
        const Word& w = out.back();
        if (w.letter == 'M') {
          for (const int m : kTextM) {
            if (w.value == m) {
              rest = std::string(trim(line_.substr(i)));
              return out;
            }
          }
        }
      } else {
        fail(std::string(1, c), "not a G-code word (a letter followed by a number)");
      }
    }
    return out;
  }

  [[noreturn]] void fail(const std::string& word, const std::string& problem) const {
    throw GcodeError("", number_, word, problem);
  }

  static std::string_view trim(std::string_view s) {
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
    const std::size_t comment = s.find(';');
    return comment == std::string_view::npos ? s : trim(s.substr(0, comment));
  }

 private:
  Word word_at(std::size_t& i) {
    Word w;
    w.letter = static_cast<char>(std::toupper(static_cast<unsigned char>(line_[i])));
    const std::size_t begin = i++;
    while (i < line_.size() && (line_[i] == ' ' || line_[i] == '\t')) ++i;
    std::size_t end = i;
    if (end < line_.size() && (line_[end] == '+' || line_[end] == '-')) ++end;
    while (end < line_.size() &&
           (std::isdigit(static_cast<unsigned char>(line_[end])) || line_[end] == '.'))
      ++end;
    const std::string token(line_.substr(begin, end - begin));
    std::string number(line_.substr(i, end - i));
    if (!number.empty() && number.front() == '+') number.erase(0, 1);
    const auto [ptr, ec] = std::from_chars(number.data(), number.data() + number.size(), w.value);
    if (number.empty() || ec != std::errc() || ptr != number.data() + number.size() ||
        !std::isfinite(w.value)) {
      std::size_t stop = i;
      while (stop < line_.size() && !std::isspace(static_cast<unsigned char>(line_[stop]))) ++stop;
      fail(std::string(line_.substr(begin, stop - begin)),
           "expected a number after '" + std::string(1, w.letter) + "'");
    }
    w.text = token;
    i = end;
    return w;
  }

  std::string_view line_;
  int number_;
};

/// "a b" + "c" -> "a b c" (GCC 12 flags the ternary-plus-string form with -Wrestrict).
void append_word(std::string& text, const std::string& word) {
  if (word.empty()) return;
  if (!text.empty()) text.push_back(' ');
  text.append(word);
}

/// True for a Klipper/RepRapFirmware extended command ("SET_VELOCITY_LIMIT ACCEL=500").
bool is_extended_command(std::string_view line) {
  line = LineReader::trim(line);
  if (line.size() < 2 || !std::isalpha(static_cast<unsigned char>(line[0]))) return false;
  return std::isalpha(static_cast<unsigned char>(line[1])) || line[1] == '_';
}

class Reader {
 public:
  explicit Reader(const GcodeReadOptions& options) : options_(options) {
    state_.position = options.home;
    path_.start = options.home;
  }

  void read_line(std::string_view line, int number) {
    LineReader reader(line, number);
    if (is_extended_command(line)) {
      passthrough(number, std::string(LineReader::trim(line)));
      return;
    }
    std::string rest;
    const std::vector<Word> words = reader.words(rest);
    if (words.empty()) return;
    handle(reader, words, rest, number);
  }

  Toolpath finish() && { return std::move(path_); }

 private:
  void passthrough(int line, std::string text, bool waits = false) {
    path_.passthrough.push_back(
        {.line = line, .text = std::move(text), .before_move = path_.moves.size(), .waits = waits});
  }

  void set_relative_e(bool relative) {
    relative_e_mode_ = relative;
    state_.relative_e = relative || state_.relative;
  }

  void handle(const LineReader& reader, const std::vector<Word>& words, const std::string& rest,
              int number) {
    bool has_g = false, has_mt = false;
    for (const Word& w : words) {
      has_g = has_g || w.letter == 'G';
      has_mt = has_mt || ((w.letter == 'M' && w.value != 82 && w.value != 83) || w.letter == 'T');
    }
    if (!has_g && has_mt) {  // M and T commands with their parameters (M201 X1000 ...)
      std::string text;
      for (const Word& w : words) append_word(text, w.text);
      append_word(text, rest);
      bool waits = false;
      for (const Word& w : words) {
        if (w.letter == 'M' && (w.value == 82 || w.value == 83)) set_relative_e(w.value == 83);
        if (w.letter == 'M' &&
            std::find(std::begin(kWaitingM), std::end(kWaitingM), w.value) != std::end(kWaitingM))
          waits = true;
      }
      passthrough(number, text, waits);
      return;
    }
    std::optional<int> motion;
    bool dwell = false, set_position = false, home = false;
    std::string carried;  // M, T, S words and G29 as written
    std::optional<Word> axis[kToolpathAxes];
    std::optional<Word> ijk[3], r, p, s_word, f;
    for (const Word& w : words) {
      switch (w.letter) {
        case 'G':
          if (w.value == 0 || w.value == 1 || w.value == 2 || w.value == 3) {
            if (motion) reader.fail(w.text, "two motion words on one line");
            motion = static_cast<int>(w.value);
          } else if (w.value == 4) {
            dwell = true;
          } else if (w.value == 17 || w.value == 18 || w.value == 19) {
            state_.plane = static_cast<detail::ArcPlane>(static_cast<int>(w.value));
          } else if (w.value == 20) {
            state_.scale = kMmPerInch;
          } else if (w.value == 21) {
            state_.scale = 1;
          } else if (w.value == 90) {
            state_.relative = false;
            state_.relative_e = relative_e_mode_;
          } else if (w.value == 91) {
            state_.relative = true;
            state_.relative_e = true;
          } else if (w.value == 91.1) {
            // arc centres relative to the start: the only mode there is here
          } else if (w.value == 92) {
            set_position = true;
          } else if (w.value == 28) {
            home = true;
          } else if (w.value == 29) {
            append_word(carried, w.text);
          } else {
            reader.fail(w.text, std::string("unknown G word (supported: ") + kSupportedG + ")");
          }
          break;
        case 'M':
          if (w.value == 82 || w.value == 83) {
            set_relative_e(w.value == 83);
          } else {
            append_word(carried, w.text);
          }
          break;
        case 'T':
          append_word(carried, w.text);
          break;
        case 'N':
          break;  // line number: the file's own line is reported
        case 'F':
          f = w;
          break;
        case 'I':
        case 'J':
        case 'K':
          ijk[w.letter - 'I'] = w;
          break;
        case 'R':
          r = w;
          break;
        case 'P':
          p = w;
          break;
        case 'S':
          s_word = w;
          break;
        default: {
          const int a = axis_of(w.letter);
          if (a < 0) {
            reader.fail(w.text, std::string("word '") + w.letter +
                                    "' is not supported (axes X Y Z E; I J K R P F S)");
          }
          axis[a] = w;
        }
      }
    }
    const bool any_axis = axis[0] || axis[1] || axis[2] || axis[3];
    if (s_word && !dwell) append_word(carried, s_word->text);
    append_word(carried, rest);
    if (!carried.empty()) passthrough(number, carried);
    if (f) {
      if (f->value <= 0) reader.fail(f->text, "the feed rate must be > 0");
      state_.feed_mm_s = f->value * state_.scale / 60.0;
    }
    if (set_position) {
      if (!any_axis) reader.fail("G92", "give the axes to set (G92 X0 Y0 ...)");
      for (int a = 0; a < kToolpathAxes; ++a) {
        if (axis[a]) state_.offset[a] = state_.position[a] - axis[a]->value * state_.scale;
      }
      return;
    }
    if (home) {  // planned as a rapid to machine.home of the homed axes (G28 X0: X only)
      std::string homed;
      ToolpathMove move{.kind = MoveKind::kRapid,
                        .line = number,
                        .start = state_.position,
                        .end = state_.position};
      for (int a = 0; a < 3; ++a) {
        if ((any_axis && !axis[a]) || !options_.axis_present[a]) continue;
        move.end[a] = options_.home[a];
        state_.offset[a] = 0;
        homed += toolpath_axis_name(a);
        path_.axis_used[a] = path_.axis_used[a] || move.end[a] != move.start[a];
      }
      std::string text = "G28";
      if (any_axis) append_word(text, homed);
      passthrough(number, text, true);
      path_.moves.push_back(move);
      state_.position = move.end;
      path_.notes.push_back("G28 at line " + std::to_string(number) + ": homing is planned as a " +
                            "rapid of axes " + homed + " to machine.home (the machine must be " +
                            "homed before the program runs)");
      return;
    }
    if (dwell) {
      double seconds = 0;
      if (p) seconds = p->value / 1000.0;   // Marlin: P milliseconds
      if (s_word) seconds = s_word->value;  // S seconds
      if (!(seconds >= 0)) reader.fail("G4", "the dwell time must be >= 0");
      ToolpathMove move{.kind = MoveKind::kDwell,
                        .line = number,
                        .start = state_.position,
                        .end = state_.position,
                        .dwell_s = seconds};
      path_.moves.push_back(move);
      return;
    }
    if (motion) state_.motion = motion;
    const bool arc_words = ijk[0] || ijk[1] || ijk[2] || r;
    if (!any_axis && !arc_words) {
      return;  // "G1 F1800", "G90": modal only
    }
    if (!state_.motion) reader.fail(words.front().text, "an axis word without a motion mode");
    move_to(reader, number, axis, ijk, r, p);
  }

  void move_to(const LineReader& reader, int number, const std::optional<Word> (&axis)[4],
               const std::optional<Word> (&ijk)[3], const std::optional<Word>& r,
               const std::optional<Word>& p) {
    const int mode = *state_.motion;
    const std::string g = mode == 0 ? "G0" : mode == 1 ? "G1" : mode == 2 ? "G2" : "G3";
    ToolpathPoint target = state_.position;
    for (int a = 0; a < kToolpathAxes; ++a) {
      if (!axis[a]) continue;
      if (!options_.axis_present[a]) {
        reader.fail(axis[a]->text, std::string("the machine has no axis ") + toolpath_axis_name(a));
      }
      const double value = axis[a]->value * state_.scale;
      const bool relative = a == 3 ? state_.relative_e : state_.relative;
      target[a] = relative ? state_.position[a] + value : value + state_.offset[a];
      path_.axis_used[a] = path_.axis_used[a] || target[a] != state_.position[a];
    }
    ToolpathMove move{.kind = mode == 0 ? MoveKind::kRapid : MoveKind::kLinear,
                      .line = number,
                      .start = state_.position,
                      .end = target};
    if (mode != 0) {
      if (!state_.feed_mm_s) reader.fail(g, "a feed move without a feed rate: give F first");
      move.feed_mm_s = *state_.feed_mm_s;
    }
    if (mode == 2 || mode == 3) {
      move.kind = MoveKind::kArc;
      move.arc = arc(reader, mode == 2, move, ijk, r, p);
      for (int a = 0; a < 3; ++a) {
        const auto [lo, hi] = detail::arc_extent(*move.arc, a);
        check_travel(reader, a, lo, g);
        check_travel(reader, a, hi, g);
      }
    } else {
      for (const std::optional<Word>& w : ijk)
        if (w) reader.fail(w->text, "I J K are only used with G2/G3");
      if (r) reader.fail(r->text, "R is only used with G2/G3");
    }
    for (int a = 0; a < kToolpathAxes; ++a)
      if (axis[a]) check_travel(reader, a, target[a], axis[a]->text);
    state_.position = target;
    path_.moves.push_back(move);
  }

  ArcGeometry arc(const LineReader& reader, bool clockwise, const ToolpathMove& move,
                  const std::optional<Word> (&ijk)[3], const std::optional<Word>& r,
                  const std::optional<Word>& p) const {
    detail::ArcRequest request{.plane = state_.plane,
                               .start = {move.start[0], move.start[1], move.start[2]},
                               .end = {move.end[0], move.end[1], move.end[2]},
                               .clockwise = clockwise,
                               .tolerance_mm = options_.arc_tolerance_mm,
                               .relative_tolerance = options_.arc_relative_tolerance};
    const bool has_ijk = ijk[0] || ijk[1] || ijk[2];
    const std::string g = clockwise ? "G2" : "G3";
    if (has_ijk && r) reader.fail(r->text, "give either I J K or R, not both");
    if (!has_ijk && !r) reader.fail(g, "an arc needs its centre (I J K) or radius (R)");
    // The offset word that does not belong to the plane (K in G17, J in G18, I in G19).
    const int unused = state_.plane == detail::ArcPlane::kXY   ? 2
                       : state_.plane == detail::ArcPlane::kZX ? 1
                                                               : 0;
    if (ijk[unused] && ijk[unused]->value != 0) {
      reader.fail(ijk[unused]->text, "not an offset in the G" +
                                         std::to_string(static_cast<int>(state_.plane)) + " plane");
    }
    if (has_ijk) {
      Eigen::Vector3d o = Eigen::Vector3d::Zero();
      for (int i = 0; i < 3; ++i)
        if (ijk[i]) o(i) = ijk[i]->value * state_.scale;
      request.center_offset = o;
    } else {
      if (r->value == 0) reader.fail(r->text, "the radius must not be 0");
      request.radius = r->value * state_.scale;
    }
    if (p) {
      if (p->value < 1 || p->value != std::floor(p->value) || p->value > 1000)
        reader.fail(p->text, "turns P must be a whole number from 1 to 1000");
      request.turns = static_cast<int>(p->value);
    }
    try {
      return detail::make_arc(request);
    } catch (const detail::ArcProblem& problem) {
      reader.fail(problem.word == "R" && r ? r->text : problem.word, problem.message);
    }
  }

  void check_travel(const LineReader& reader, int a, double value, const std::string& word) const {
    const auto& travel = options_.travel[a];
    if (!travel) return;
    constexpr double kSlack = 1e-9;
    if (value < travel->min - kSlack || value > travel->max + kSlack) {
      reader.fail(word, std::string("moves axis ") + toolpath_axis_name(a) + " to " +
                            detail::format_mm(value) + " mm, past its travel [" +
                            detail::format_mm(travel->min) + ", " + detail::format_mm(travel->max) +
                            "] mm");
    }
  }

  const GcodeReadOptions& options_;
  ReaderState state_;
  bool relative_e_mode_ = false;
  Toolpath path_;
};

}  // namespace

Toolpath read_gcode(std::string_view text, const GcodeReadOptions& options) {
  Reader reader(options);
  int number = 0;
  std::size_t begin = 0;
  while (begin <= text.size()) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(begin, end - begin);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    ++number;
    if (static_cast<std::size_t>(number) > options.max_lines) {
      throw GcodeError(
          "", number, "",
          "the program is longer than " + std::to_string(options.max_lines) + " lines");
    }
    const std::string_view trimmed = LineReader::trim(line);
    if (!trimmed.empty() && trimmed != "%") reader.read_line(line, number);
    if (end == text.size()) break;
    begin = end + 1;
  }
  return std::move(reader).finish();
}

}  // namespace quell
