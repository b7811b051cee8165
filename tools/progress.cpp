#include "tools/progress.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace buckrl::tools {

namespace {

constexpr int kMinBar = 10, kMaxBar = 30;

// The fields after the counts, most important first; dropped where the width ends.
std::vector<std::string> extras(const Progress& p) {
  std::vector<std::string> e{
      fmt::format("updates {} ({}/s)", format_count(p.updates), format_count(p.updates_per_s)),
      fmt::format("actors {}/{}", p.actors_alive, p.actors),
      fmt::format("return {:.3g}", p.mean_return), fmt::format("loss {:.2g}", p.loss)};
  if (p.dropped) e.push_back(fmt::format("dropped {}", p.dropped));
  if (p.rejected) e.push_back(fmt::format("rejected {}", p.rejected));
  return e;
}

}  // namespace

std::string format_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "--:--";
  const auto t = static_cast<long long>(std::lround(s));
  if (t >= 3600) return fmt::format("{}:{:02}:{:02}", t / 3600, t / 60 % 60, t % 60);
  return fmt::format("{:02}:{:02}", t / 60, t % 60);
}

std::string format_count(double v) {
  const double a = std::fabs(v);
  if (a >= 1e9) return fmt::format("{:.3g}G", v / 1e9);
  if (a >= 1e6) return fmt::format("{:.3g}M", v / 1e6);
  if (a >= 1e3) return fmt::format("{:.3g}k", v / 1e3);
  return fmt::format("{:.0f}", v);
}

std::string progress_line(const Progress& p, int width) {
  width = std::max(width, 40);
  const double frac =
      p.total ? std::clamp(static_cast<double>(p.done) / static_cast<double>(p.total), 0.0, 1.0)
              : 0.0;
  const double avg = p.elapsed_s > 0 ? static_cast<double>(p.done) / p.elapsed_s : 0.0;
  const double eta = avg > 0 ? static_cast<double>(p.total - std::min(p.done, p.total)) / avg : -1;
  std::string line = fmt::format(
      "{:3.0f}%  {}/{}  {}/s  ETA {}", 100.0 * frac, format_count(static_cast<double>(p.done)),
      format_count(static_cast<double>(p.total)), format_count(p.in_per_s), format_duration(eta));
  for (const auto& e : extras(p))
    if (static_cast<int>(line.size() + 2 + e.size()) + kMinBar + 3 <= width) line += "  " + e;
  const int bar = std::min(kMaxBar, width - static_cast<int>(line.size()) - 3);
  if (bar < kMinBar) return line.substr(0, static_cast<std::size_t>(width));
  const int full = static_cast<int>(std::floor(frac * bar));
  return "[" + std::string(static_cast<std::size_t>(full), '#') +
         std::string(static_cast<std::size_t>(bar - full), '-') + "] " + line;
}

ProgressDisplay::ProgressDisplay(std::FILE* out, int tty)
    : out_(out), tty_(tty < 0 ? ::isatty(::fileno(out)) == 1 : tty != 0) {}

void ProgressDisplay::update(const Progress& p) {
  if (p.elapsed_s - last_s_ < (tty_ ? 0.5 : 10.0)) return;
  last_s_ = p.elapsed_s;
  if (tty_) {
    fmt::print(out_, "\r{}\x1b[K", progress_line(p, 100));
    drawn_ = true;
  } else {
    fmt::print(out_, "{}  {}\n", format_duration(p.elapsed_s), progress_line(p, 100));
  }
  std::fflush(out_);
}

void ProgressDisplay::note(const std::string& text) {
  if (drawn_) fmt::print(out_, "\r\x1b[K");
  drawn_ = false;
  fmt::print(out_, "{}\n", text);
  last_s_ = -1e9;  // redraw at once
  std::fflush(out_);
}

void ProgressDisplay::finish() {
  if (drawn_) fmt::print(out_, "\n");
  drawn_ = false;
  std::fflush(out_);
}

}  // namespace buckrl::tools
