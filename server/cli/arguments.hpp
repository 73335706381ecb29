// Command-line parsing for `quell` (no I/O: it only turns words into a request).
#pragma once

#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

namespace quell::cli {

/// A command line that makes no sense; main prints "error: <what>" and exits 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ShowHelp {};
struct ShowVersion {};

/// `quell compensate JOB.json [-o RESULT.json] [--summary] [--pretty] [--job-id ID]`.
struct CompensateOptions {
  std::string job_path;                    ///< "-" reads standard input
  std::optional<std::string> output_path;  ///< empty: standard output
  std::optional<std::string> job_id;       ///< default: the job file's stem ("stdin" for -)
  bool summary = false;                    ///< before/after errors per axis on stderr
  bool pretty = false;                     ///< indent the JSON
  bool all_series = false;                 ///< also desired and uncompensated output per axis
  /// --machine: job_path is a G-code program; this file is the C2 "machine" object, or a C2
  /// toolpath job without "toolpath" (machine plus spline, limits, lookahead, ...).
  std::optional<std::string> machine_path;
  std::optional<std::string> gcode_path;  ///< --gcode: the command as G-code (toolpath jobs)
  double chord_tolerance_mm = 0.001;      ///< --chord-tolerance for --gcode, mm
};

/// A command this build knows by name but does not implement yet (identify).
struct UnavailableCommand {
  std::string name;
};

/// `quell serve [options]`: the words after "serve", parsed by serve_options.hpp (they depend
/// on a config file and the environment, which this parser does not read).
struct ServeCommand {
  std::vector<std::string> args;
};

using Request =
    std::variant<ShowHelp, ShowVersion, CompensateOptions, UnavailableCommand, ServeCommand>;

/// Parses argv[1..]. Throws UsageError.
Request parse_arguments(std::span<const std::string> args);

/// The text of `quell --help`.
std::string usage_text();

}  // namespace quell::cli
