#include "sim/plant_sampler.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace buckrl::sim {

namespace {
Status check_range(const char* name, const Range& r, bool positive) {
  if (!std::isfinite(r.lo) || !std::isfinite(r.hi))
    return Status::error(fmt::format("{}: bounds must be finite", name));
  if (r.lo > r.hi)
    return Status::error(
        fmt::format("{}: lower bound {} exceeds upper bound {}", name, r.lo, r.hi));
  if (positive && r.lo <= 0.0)
    return Status::error(fmt::format("{}: must be > 0 (got {})", name, r.lo));
  return {};
}
}  // namespace

Status validate(const PlantRanges& r) {
  Status e;
  if (!(e = check_range("vin_v", r.vin_v, true)).ok()) return e;
  if (!(e = check_range("inductance_h", r.inductance_h, true)).ok()) return e;
  if (!(e = check_range("capacitance_f", r.capacitance_f, true)).ok()) return e;
  if (r.resistive_load &&
      !(e = check_range("load_resistance_ohm", r.load_resistance_ohm, true)).ok())
    return e;
  if (!(e = check_range("p_cpl_w", r.p_cpl_w, false)).ok()) return e;
  if (r.p_cpl_w.lo < 0.0)
    return Status::error(fmt::format("p_cpl_w: must be >= 0 (got {})", r.p_cpl_w.lo));
  if (!(r.max_steady_duty > 0.0 && r.max_steady_duty <= 1.0))
    return Status::error(
        fmt::format("max_steady_duty: must be in (0, 1] (got {})", r.max_steady_duty));
  for (const auto& [name, range, member] : kParasitics)
    if (r.*range) {
      if (!(e = check_range(name, *(r.*range), false)).ok()) return e;
      if ((r.*range)->lo < 0.0)
        return Status::error(fmt::format("{}: must be >= 0 (got {})", name, (r.*range)->lo));
    }
  return validate(r.platform);
}

Status validate(const PlatformRanges& r) {
  // Every draw lies between the all-low and the all-high platform: both must be valid.
  PlatformConfig lo, hi;
  auto bounds = [&](const std::string& name, const MaybeRange& range, double& at_lo,
                    double& at_hi) {
    if (!range) return Status();
    at_lo = range->lo;
    at_hi = range->hi;
    return check_range(name.c_str(), *range, false);
  };
  Status e = bounds("platform.delay_periods", r.delay_periods, lo.delay_periods, hi.delay_periods);
  for (const auto& [channel, ranges, adc] : kAdcRanges)
    for (const auto& [key, range, member] : kAdcErrors)
      if (e.ok())
        e = bounds(fmt::format("platform.{}.{}", channel, key), r.*ranges.*range, lo.*adc.*member,
                   hi.*adc.*member);
  if (!e.ok()) return e;
  if (!(e = validate(lo)).ok() || !(e = validate(hi)).ok()) return e.prefixed("platform ranges");
  return {};
}

bool PlatformRanges::any() const {
  bool set = delay_periods.has_value();
  for (const auto& [channel, ranges, adc] : kAdcRanges)
    for (const auto& [key, range, member] : kAdcErrors) set = set || (this->*ranges.*range);
  return set;
}

bool PlantRanges::any_parasitic() const {
  for (const auto& [name, range, member] : kParasitics)
    if (this->*range) return true;
  return false;
}

void copy_parasitics(const PlantParams& from, PlantParams& to) {
  for (const auto& [name, range, member] : kParasitics) to.*member = from.*member;
}

bool has_parasitics(const PlantParams& p) {
  for (const auto& [name, range, member] : kParasitics)
    if (p.*member != 0.0) return true;
  return false;
}

PlantSampler::PlantSampler(const PlantParams& nominal, const PlantRanges& ranges, double vref_v,
                           std::uint64_t seed, const PlatformConfig& platform)
    : nominal_(nominal), platform_(platform), ranges_(ranges), vref_v_(vref_v), rng_(seed) {
  if (Status e = validate(ranges); !e.ok()) throw std::invalid_argument(e.message());
}

double PlantSampler::uniform(const Range& r) {
  if (r.fixed()) return r.lo;
  return std::uniform_real_distribution<double>(r.lo, r.hi)(rng_);
}

std::string PlantSampler::reject_reason(const PlantDraw& d) const {
  const PlantParams& p = d.plant;
  if (Status e = validate(p); !e.ok()) return e.message();
  // Steady state at Vref: load current and the duty it needs, with the series-resistance drop.
  const double i_load = d.p_cpl_w / vref_v_ + vref_v_ / p.load_resistance_ohm;
  // Dead time with iL > 0 loses td f (Vin + 2 Vf) of the node's average; Ron adds to the DCR.
  const double duty =
      (vref_v_ + (p.inductor_resistance_ohm + p.switch_resistance_ohm) * i_load) / p.vin_v +
      p.dead_time_s * p.switching_frequency_hz * (1.0 + 2.0 * p.body_diode_drop_v / p.vin_v);
  if (duty > ranges_.max_steady_duty)
    return fmt::format("needs steady duty {:.3f} > {:.3f} (Vin {:.1f} V too low)", duty,
                       ranges_.max_steady_duty, p.vin_v);
  if (vref_v_ <= p.cpl_vmin_v)
    return fmt::format("Vref {} V is below the CPL cut-off {} V", vref_v_, p.cpl_vmin_v);
  return {};
}

void PlantSampler::draw_parasitics(PlantParams& p) {
  for (const auto& [name, range, member] : kParasitics)
    if (ranges_.*range) p.*member = uniform(*(ranges_.*range));
}

void PlantSampler::draw_platform(PlatformConfig& c) {
  const PlatformRanges& r = ranges_.platform;
  if (r.delay_periods) c.delay_periods = uniform(*r.delay_periods);
  for (const auto& [channel, ranges, adc] : kAdcRanges)
    for (const auto& [key, range, member] : kAdcErrors)
      if (const MaybeRange& x = r.*ranges.*range; x) c.*adc.*member = uniform(*x);
}

PlantDraw PlantSampler::sample() {
  for (int attempt = 0; attempt < 1000; ++attempt) {
    PlantDraw d;
    d.plant = nominal_;
    d.plant.vin_v = uniform(ranges_.vin_v);
    d.plant.inductance_h = uniform(ranges_.inductance_h);
    d.plant.capacitance_f = uniform(ranges_.capacitance_f);
    d.plant.load_resistance_ohm = ranges_.resistive_load ? uniform(ranges_.load_resistance_ohm)
                                                         : nominal_.load_resistance_ohm;
    d.p_cpl_w = uniform(ranges_.p_cpl_w);
    draw_parasitics(d.plant);
    d.platform = platform_;
    draw_platform(d.platform);
    if (reject_reason(d).empty()) return d;
    ++rejected_;
  }
  throw std::runtime_error("plant ranges: 1000 consecutive draws were non-physical");
}

}  // namespace buckrl::sim
