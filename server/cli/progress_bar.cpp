#include "progress_bar.hpp"

#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace quell::cli {

namespace {

// One redraw per 100 ms: a terminal over ssh must not be flooded by a solver's callbacks.
constexpr std::chrono::milliseconds kRedrawInterval{100};

}  // namespace

bool stderr_is_terminal() {
  return isatty(STDERR_FILENO) == 1;
}

ProgressBar::ProgressBar(std::ostream& out, std::string label, bool enabled)
    : out_(out), label_(std::move(label)), enabled_(enabled) {
  if (!enabled_) return;
  winsize size{};
  if (ioctl(STDERR_FILENO, TIOCGWINSZ, &size) == 0 && size.ws_col > 0) {
    // "label [bar] 100 %": the bar takes what the line has left, 10 to 40 characters.
    const int room = static_cast<int>(size.ws_col) - static_cast<int>(label_.size()) - 10;
    width_ = std::clamp(room, 10, 40);
  }
}

void ProgressBar::update(double fraction) {
  if (!enabled_ || done_) return;
  fraction = std::clamp(std::isfinite(fraction) ? fraction : 0.0, 0.0, 1.0);
  const auto now = std::chrono::steady_clock::now();
  const int percent = static_cast<int>(std::floor(100 * fraction));
  if (percent == percent_) return;
  if (drawn_ && percent < 100 && now - last_draw_ < kRedrawInterval) return;
  last_draw_ = now;
  draw(fraction);
}

void ProgressBar::draw(double fraction) {
  percent_ = static_cast<int>(std::floor(100 * fraction));
  const int filled = static_cast<int>(std::floor(width_ * fraction));
  out_ << '\r' << label_ << " [" << std::string(static_cast<std::size_t>(filled), '#')
       << std::string(static_cast<std::size_t>(width_ - filled), '.') << "] ";
  if (percent_ < 100) out_ << ' ';
  if (percent_ < 10) out_ << ' ';
  out_ << percent_ << " %" << std::flush;
  drawn_ = true;
}

void ProgressBar::finish() {
  if (!enabled_ || done_) return;
  done_ = true;
  if (!drawn_) return;
  if (percent_ == 100) {
    out_ << '\n' << std::flush;
  } else {
    out_ << "\r\033[K" << std::flush;  // erase the line
  }
}

}  // namespace quell::cli
