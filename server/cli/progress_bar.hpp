// A progress bar for long CLI work, on standard error when it is a terminal (nothing else).
#pragma once

#include <chrono>
#include <ostream>
#include <string>

namespace quell::cli {

/// Whether standard error is a terminal: only then is a progress bar drawn.
bool stderr_is_terminal();

class ProgressBar {
 public:
  /// Draws on `out` (standard error) only when `enabled`; `label` starts the line.
  ProgressBar(std::ostream& out, std::string label, bool enabled);
  ~ProgressBar() { finish(); }
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  /// The fraction done, 0..1: redrawn at most 10 times a second (always at 1).
  void update(double fraction);
  /// Ends the bar: a finished one (at 1) stays on its line with a newline, an unfinished one
  /// is erased (so that an error message takes its place). Nothing when never drawn.
  void finish();

 private:
  void draw(double fraction);

  std::ostream& out_;
  std::string label_;
  bool enabled_;
  bool drawn_ = false;
  bool done_ = false;
  int width_ = 30;  ///< of the bar itself, in characters
  int percent_ = -1;
  std::chrono::steady_clock::time_point last_draw_;
};

}  // namespace quell::cli
