#pragma once
/// `buckrl train`'s progress display: on a terminal one status line redrawn in place (a bar,
/// percent, rates, ETA, at most 100 columns); elsewhere (logs, CI) a plain line every 10 s.

#include <cstdint>
#include <cstdio>
#include <string>

namespace buckrl::tools {

/// What one redraw shows; rates per second, `elapsed_s` since the run began.
struct Progress {
  std::uint64_t done = 0, total = 0;  ///< Transitions taken by the learner, and the budget.
  double in_per_s = 0.0, updates_per_s = 0.0, elapsed_s = 0.0;
  std::uint64_t updates = 0, dropped = 0, rejected = 0;
  double loss = 0.0, mean_q = 0.0, mean_return = 0.0;
  int actors_alive = 0, actors = 0;
};

/// "12:34" or "1:02:03"; "--:--" when unknown (not finite or negative).
std::string format_duration(double s);
/// 1234567 as "1.23M", 45100 as "45.1k".
std::string format_count(double v);
/// The status line, at most `width` columns (>= 40): the bar shrinks first, then the
/// least important fields go. The ETA is the remaining budget at the average rate so far.
std::string progress_line(const Progress& p, int width);

/// Contract: not thread-safe; every call is O(width) and writes at most one line.
class ProgressDisplay {
 public:
  /// `tty` decides the mode (isatty of `out`'s descriptor by default).
  explicit ProgressDisplay(std::FILE* out, int tty = -1);
  /// Redraws (terminal: at most every 0.5 s; else: a new line every 10 s of `p.elapsed_s`).
  void update(const Progress& p);
  /// Prints `text` (a full line) above the status line, which is redrawn at the next update.
  void note(const std::string& text);
  /// Ends the status line (a newline on a terminal), before other output.
  void finish();

 private:
  std::FILE* out_;
  bool tty_;
  bool drawn_ = false;
  double last_s_ = -1e9;
};

}  // namespace buckrl::tools
