#include "transport/log_limiter.hpp"

#include <dds/dds.h>
#include <dds/ddsrt/log.h>
#include <fmt/format.h>

#include <chrono>
#include <cstdio>

namespace buckrl::transport {

std::optional<std::string> LogLimiter::admit(const std::string& source, const std::string& text,
                                             double now_s) {
  const std::lock_guard<std::mutex> lock(mutex_);
  const auto [it, first] = sources_.try_emplace(source);
  Source& s = it->second;
  if (!first && now_s - s.said_s < window_s_) {
    ++s.suppressed;
    return std::nullopt;
  }
  std::string line = s.suppressed == 0 ? text
                                       : fmt::format("[{} more like this in {:.0f} s] {}",
                                                     s.suppressed, now_s - s.said_s, text);
  s.said_s = now_s;
  s.suppressed = 0;
  return line;
}

namespace {

void limited_sink(void* limiter, const dds_log_data_t* d) {
  const double now_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  const std::string source = fmt::format("{}:{}", d->file ? d->file : "?", d->line);
  if (auto line = static_cast<LogLimiter*>(limiter)->admit(source, std::string(d->message, d->size),
                                                           now_s)) {
    std::fwrite(line->data(), 1, line->size(), stderr);
    if (line->empty() || line->back() != '\n') std::fputc('\n', stderr);
  }
}

}  // namespace

void install_cyclone_log_limiter() {
  static LogLimiter limiter;
  static std::once_flag once;
  std::call_once(once, [] { dds_set_log_sink(limited_sink, &limiter); });
}

}  // namespace buckrl::transport
