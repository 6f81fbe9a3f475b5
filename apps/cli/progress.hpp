#pragma once
// A one-line progress display for commands that may take a while (long
// runs, reports of many runs). It writes to stderr, so stdout stays clean for
// scripts, and only when stderr is a terminal: in a pipe, a file or CI it
// prints nothing at all. It appears only once the work has lasted
// kDelay_s, so quick commands never flicker, and redraws at most every
// kInterval_s, so it costs nothing next to the work.

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

namespace hitchpilot::cli {

/// Whether stderr is a terminal that understands "\r" and "erase line".
inline bool stderr_is_interactive() {
  if (::isatty(STDERR_FILENO) != 1) return false;
  const char* term = std::getenv("TERM");
  return !(term && std::string_view(term) == "dumb");
}

/// The text of one progress line, without control characters, e.g.
/// "docking  [##########          ]  50%  29.3 / 58.6 s simulated, ~2 s left".
/// `unit` follows the numbers ("s simulated", "runs", ...).
inline std::string progress_text(const std::string& label, double done, double total, const std::string& unit,
                                 double elapsed_s, int bar_width = 20) {
  const double fraction = total > 0.0 ? std::clamp(done / total, 0.0, 1.0) : 0.0;
  const int filled = static_cast<int>(std::floor(fraction * bar_width + 1e-9));
  std::string line = label + "  [" + std::string(static_cast<std::size_t>(filled), '#') +
                     std::string(static_cast<std::size_t>(bar_width - filled), ' ') + "] ";
  char buf[160];
  std::snprintf(buf, sizeof buf, "%3d%%  %.1f / %.1f %s", static_cast<int>(std::floor(fraction * 100.0)), done,
                total, unit.c_str());
  line += buf;
  // The rate so far predicts the rest; not before a tenth is done, when the
  // start-up would distort it.
  if (fraction >= 0.1 && fraction < 1.0 && elapsed_s > 0.0) {
    std::snprintf(buf, sizeof buf, ", ~%.0f s left", elapsed_s * (1.0 - fraction) / fraction);
    line += buf;
  }
  return line;
}

/// Seconds on a monotonic clock; a test gives its own.
using SecondsClock = double (*)();
inline double steady_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

class Progress {
 public:
  static constexpr double kDelay_s = 1.0;
  static constexpr double kInterval_s = 0.1;

  /// enabled: usually stderr_is_interactive() && !quiet.
  Progress(std::string label, std::string unit, bool enabled, SecondsClock now = steady_seconds)
      : label_(std::move(label)), unit_(std::move(unit)), enabled_(enabled), now_(now), start_s_(now()) {}
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  ~Progress() { finish(); }

  void set_label(std::string label) { label_ = std::move(label); }

  void update(double done, double total) {
    if (!enabled_) return;
    const double now_s = now_();
    const double elapsed_s = now_s - start_s_;
    if (elapsed_s < kDelay_s) return;
    if (shown_ && now_s - last_draw_s_ < kInterval_s) return;
    last_draw_s_ = now_s;
    shown_ = true;
    // "\r" back to the line start, ESC[K erases what a longer line left.
    std::fprintf(stderr, "\r%s\033[K", progress_text(label_, done, total, unit_, elapsed_s).c_str());
    std::fflush(stderr);
  }

  /// Erases the line, so what is printed next starts clean.
  void finish() {
    if (!shown_) return;
    std::fprintf(stderr, "\r\033[K");
    std::fflush(stderr);
    shown_ = false;
  }

 private:
  std::string label_, unit_;
  bool enabled_;
  bool shown_ = false;
  SecondsClock now_;
  double start_s_ = 0.0, last_draw_s_ = 0.0;
};

}  // namespace hitchpilot::cli
