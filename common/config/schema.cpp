#include "config/schema.hpp"

namespace buckrl::config {

namespace {

std::string number(double v) {
  if (v == std::floor(v) && std::fabs(v) < 1e7) return fmt::format("{}", static_cast<long>(v));
  return fmt::format("{:g}", v);
}

}  // namespace

std::string Interval::text() const {
  if (lo > -kInf && hi < kInf)
    return fmt::format("in {}{}, {}{}", lo_open ? '(' : '[', number(lo), number(hi),
                       hi_open ? ')' : ']');
  if (lo > -kInf) return fmt::format("{} {}", lo_open ? ">" : ">=", number(lo));
  if (hi < kInf) return fmt::format("{} {}", hi_open ? "<" : "<=", number(hi));
  return "finite";
}

}  // namespace buckrl::config
