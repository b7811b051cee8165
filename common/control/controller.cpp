#include "control/controller.hpp"

#include <fmt/format.h>

#include <cmath>

namespace buckrl::control {

Status validate_current_limits(double current_min_a, double current_max_a) {
  if (!std::isfinite(current_max_a) || !std::isfinite(current_min_a) ||
      current_min_a >= current_max_a)
    return Status::error(fmt::format("current_min_a ({}) must be below current_max_a ({})",
                                     current_min_a, current_max_a));
  return {};
}

}  // namespace buckrl::control
