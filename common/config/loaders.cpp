#include "config/loaders.hpp"

#include <array>
#include <limits>

namespace buckrl::config {

namespace {

using P = sim::PlantParams;
// load_resistance_ohm is read by hand: 0 in a file means no resistive load (inf in PlantParams).
const Key<P> kPlantKeys[] = {
    {.name = "vin_v",
     .member = &P::vin_v,
     .unit = "V",
     .lo = 0,
     .hi = 1e5,
     .lo_open = true,
     .doc = "input voltage"},
    {.name = "inductance_h",
     .member = &P::inductance_h,
     .unit = "H",
     .lo = 0,
     .hi = 10,
     .lo_open = true,
     .doc = "L"},
    {.name = "capacitance_f",
     .member = &P::capacitance_f,
     .unit = "F",
     .lo = 0,
     .hi = 10,
     .lo_open = true,
     .doc = "C"},
    {.name = "inductor_resistance_ohm",
     .member = &P::inductor_resistance_ohm,
     .unit = "ohm",
     .lo = 0,
     .hi = 1e3,
     .doc = "series resistance of L (its DCR)"},
    {.name = "switch_resistance_ohm",
     .member = &P::switch_resistance_ohm,
     .unit = "ohm",
     .lo = 0,
     .hi = 1e3,
     .doc = "on-resistance of a conducting switch"},
    {.name = "dead_time_s",
     .member = &P::dead_time_s,
     .unit = "s",
     .lo = 0,
     .hi = 1e-4,
     .doc = "both switches off after each edge (synchronous only; under a tenth of the period)"},
    {.name = "body_diode_drop_v",
     .member = &P::body_diode_drop_v,
     .unit = "V",
     .lo = 0,
     .hi = 10,
     .doc = "forward drop of the body diode that carries iL in dead time"},
    {.name = "capacitor_esr_ohm",
     .member = &P::capacitor_esr_ohm,
     .unit = "ohm",
     .lo = 0,
     .hi = 1e3,
     .doc = "series resistance of C; the output is across C and ESR"},
    {.name = "cpl_vmin_v",
     .member = &P::cpl_vmin_v,
     .unit = "V",
     .lo = 0,
     .hi = 1e5,
     .lo_open = true,
     .doc = "below this the CPL draws as a resistor"},
    // The upper bound keeps a scenario's period count (and so its run time) bounded.
    {.name = "switching_frequency_hz",
     .member = &P::switching_frequency_hz,
     .unit = "Hz",
     .lo = 100,
     .hi = 2e6,
     .doc = "PWM frequency (also the control rate)"},
    {.name = "topology",
     .member = enum_member<P, &P::topology, sim::kTopologyNames>(),
     .doc = "low-side switch or diode"},
};

using Pi = control::PiConfig;
const Key<Pi> kPiKeys[] = {
    {.name = "kvp", .member = &Pi::kvp, .unit = "A/V", .lo = 0, .doc = "voltage loop P"},
    {.name = "kvi", .member = &Pi::kvi, .unit = "A/(V s)", .lo = 0, .doc = "voltage loop I"},
    {.name = "kcp", .member = &Pi::kcp, .unit = "1/A", .lo = 0, .doc = "current loop P"},
    {.name = "kci", .member = &Pi::kci, .unit = "1/(A s)", .lo = 0, .doc = "current loop I"},
    {.name = "current_max_a",
     .member = &Pi::current_max_a,
     .unit = "A",
     .doc = "current reference clamp, upper"},
    {.name = "soft_start_s",
     .member = &Pi::soft_start_s,
     .unit = "s",
     .lo = 0,
     .hi = 1,
     .write = Key<Pi>::Write::kIfSet,
     .doc = "start-up reference time constant (0 = none)"},
    {.name = "current_min_a",
     .member = &Pi::current_min_a,
     .unit = "A",
     .doc = "current reference clamp, lower"},
};

using Toc = control::TocConfig;
const Key<Toc> kTocKeys[] = {
    {.name = "inductance_h",
     .member = &Toc::inductance_h,
     .unit = "H",
     .lo = 0,
     .hi = 10,
     .lo_open = true,
     .doc = "the model's L"},
    {.name = "capacitance_f",
     .member = &Toc::capacitance_f,
     .unit = "F",
     .lo = 0,
     .hi = 10,
     .lo_open = true,
     .doc = "the model's C"},
    {.name = "series_resistance_ohm",
     .member = &Toc::series_resistance_ohm,
     .unit = "ohm",
     .lo = 0,
     .doc = "the model's DCR + Ron"},
    {.name = "node_drop_v",
     .member = &Toc::node_drop_v,
     .unit = "V",
     .lo = 0,
     .doc = "the switch node's average loss, e.g. dead time's (Vin + 2 Vf) td f"},
    {.name = "current_max_a",
     .member = &Toc::current_max_a,
     .unit = "A",
     .doc = "peak inductor current allowed"},
    {.name = "current_min_a",
     .member = &Toc::current_min_a,
     .unit = "A",
     .doc = "lowest valley current allowed"},
    {.name = "delay_periods",
     .member = &Toc::delay_periods,
     .unit = "periods",
     .lo = 0,
     .hi = 1,
     .doc = "computation delay compensated: 0 or 1"},
    {.name = "load_gain",
     .member = &Toc::load_gain,
     .lo = 0,
     .hi = 1,
     .lo_open = true,
     .doc = "share of each period's load estimate taken in"},
    {.name = "handover_v",
     .member = &Toc::handover_v,
     .unit = "V",
     .lo = 0,
     .lo_open = true,
     .doc = "hand over to the PI inside this |vo - Vref|"},
    {.name = "handover_a",
     .member = &Toc::handover_a,
     .unit = "A",
     .lo = 0,
     .lo_open = true,
     .doc = "... with the valley iL this close to the steady valley"},
    {.name = "takeover_v",
     .member = &Toc::takeover_v,
     .unit = "V",
     .lo = 0,
     .lo_open = true,
     .doc = "take back beyond this |vo - Vref|"},
    {.name = "takeover_a",
     .member = &Toc::takeover_a,
     .unit = "A",
     .lo = 0,
     .lo_open = true,
     .doc = "... or when the load estimate moves this far"},
    {.name = "landing_margin_v",
     .member = &Toc::landing_margin_v,
     .unit = "V",
     .lo = 0,
     .doc = "land this far below Vref coming from below (0 = on Vref)"},
    {.name = "identify",
     .member = &Toc::identify,
     .doc = "estimate L and C online (the start-up's rise, each transient) instead of the model's"},
    {.name = "startup_ramp",
     .member = &Toc::startup_ramp,
     .doc = "the start-up's hand-over resumes the PI's soft-start reference at vo"},
    {.name = "startup_margin_v",
     .member = &Toc::startup_margin_v,
     .unit = "V",
     .lo = 0,
     .doc = "the start-up's landing margin, when wider than landing_margin_v"},
};

using Pf = sim::PlatformConfig;
const Key<Pf> kPlatformKeys[] = {
    {.name = "delay_periods",
     .member = &Pf::delay_periods,
     .unit = "periods",
     .lo = 0,
     .hi = 1,
     .doc = "computation delay: 0 at once, 1 the next period, a fraction mid-period"},
    {.name = "dpwm_counts",
     .member = &Pf::dpwm_counts,
     .lo = 0,
     .hi = 1e7,
     .doc = "PWM timer counts per period (0 = exact duty)"},
    {.name = "seed", .member = &Pf::seed, .doc = "the ADC noise stream"},
};

using Adc = sim::AdcChannel;
const Key<Adc> kAdcKeys[] = {
    {.name = "bits", .member = &Adc::bits, .lo = 0, .hi = 24, .doc = "resolution (0 = exact)"},
    {.name = "min", .member = &Adc::min, .unit = "V or A", .doc = "input range, lower end"},
    {.name = "max", .member = &Adc::max, .unit = "V or A", .doc = "input range, upper end"},
    {.name = "noise_rms",
     .member = &Adc::noise_rms,
     .unit = "V or A",
     .lo = 0,
     .doc = "Gaussian noise"},
    {.name = "gain_error",
     .member = &Adc::gain_error,
     .lo = -0.5,
     .hi = 0.5,
     .lo_open = true,
     .hi_open = true,
     .doc = "relative gain error"},
    {.name = "offset", .member = &Adc::offset, .unit = "V or A", .doc = "offset error"},
    {.name = "filter_hz",
     .member = &Adc::filter_hz,
     .unit = "Hz",
     .lo = 0,
     .hi = 1e9,
     .doc = "first-order anti-alias filter's -3 dB corner before the ADC (0 = none)"},
};

}  // namespace

std::span<const Key<sim::PlantParams>> plant_keys() { return kPlantKeys; }
std::span<const Key<control::PiConfig>> pi_keys() { return kPiKeys; }

sim::PlantParams read_plant(TableReader& t, const sim::PlantParams& defaults) {
  sim::PlantParams p = defaults;
  read_keys(t, p, plant_keys());
  const double r = t.number("load_resistance_ohm", 0.0);
  if (!(r >= 0.0) || !std::isfinite(r))
    t.fail("load_resistance_ohm", "must be > 0, or 0 for no resistive load");
  if (t.has("load_resistance_ohm"))
    p.load_resistance_ohm = r == 0.0 ? std::numeric_limits<double>::infinity() : r;
  t.refuse(sim::validate(p));
  t.finish();
  return p;
}

void write_plant(toml::table& out, const sim::PlantParams& p) {
  write_keys(out, p, plant_keys());
  out.insert("load_resistance_ohm",
             std::isfinite(p.load_resistance_ohm) ? p.load_resistance_ohm : 0.0);
}

sim::PlantRanges read_ranges(TableReader& t, const sim::PlantParams& nominal, double p_cpl_w) {
  sim::PlantRanges r;
  auto rng = [&](const char* key, double nominal_value) {
    auto [lo, hi] = t.range(key, {nominal_value, nominal_value});
    return sim::Range{lo, hi};
  };
  r.vin_v = rng("vin_v", nominal.vin_v);
  r.inductance_h = rng("inductance_h", nominal.inductance_h);
  r.capacitance_f = rng("capacitance_f", nominal.capacitance_f);
  r.resistive_load = t.has("load_resistance_ohm");
  if (r.resistive_load) r.load_resistance_ohm = rng("load_resistance_ohm", 1.0);
  r.p_cpl_w = rng("p_cpl_w", p_cpl_w);
  r.max_steady_duty = t.number("max_steady_duty", r.max_steady_duty);
  auto maybe = [](TableReader& in, const char* key) -> sim::MaybeRange {
    if (!in.has(key)) return std::nullopt;
    auto [lo, hi] = in.range(key, {0.0, 0.0});
    return sim::Range{lo, hi};
  };
  for (const auto& [name, range, member] : sim::kParasitics) r.*range = maybe(t, name);
  if (t.has("platform")) {
    TableReader pf = t.table("platform");
    r.platform.delay_periods = maybe(pf, "delay_periods");
    for (const auto& [channel, ranges, member] : sim::kAdcRanges) {
      if (!pf.has(channel)) continue;
      TableReader adc = pf.table(channel);
      for (const auto& [key, range, error] : sim::kAdcErrors)
        r.platform.*ranges.*range = maybe(adc, key);
      adc.finish();
    }
    pf.finish();
  }
  t.refuse(sim::validate(r));
  t.finish();
  return r;
}

void write_ranges(toml::table& out, const sim::PlantRanges& r) {
  auto pair = [](const sim::Range& x) { return toml::array{x.lo, x.hi}; };
  out.insert("vin_v", pair(r.vin_v));
  out.insert("inductance_h", pair(r.inductance_h));
  out.insert("capacitance_f", pair(r.capacitance_f));
  out.insert("p_cpl_w", pair(r.p_cpl_w));
  out.insert("max_steady_duty", r.max_steady_duty);
  if (r.resistive_load) out.insert("load_resistance_ohm", pair(r.load_resistance_ohm));
  for (const auto& [name, range, member] : sim::kParasitics)
    if (r.*range) out.insert(name, pair(*(r.*range)));
  toml::table platform;
  if (r.platform.delay_periods) platform.insert("delay_periods", pair(*r.platform.delay_periods));
  for (const auto& [channel, ranges, member] : sim::kAdcRanges) {
    toml::table adc;
    for (const auto& [key, range, error] : sim::kAdcErrors)
      if (const auto& x = r.platform.*ranges.*range) adc.insert(key, pair(*x));
    if (!adc.empty()) platform.insert(channel, std::move(adc));
  }
  if (!platform.empty()) out.insert("platform", std::move(platform));
}

void write_platform(toml::table& out, const sim::PlatformConfig& c) {
  write_keys(out, c, std::span<const Key<Pf>>(kPlatformKeys));
  for (const auto& [name, member] : sim::kAdcChannels) {
    toml::table adc;
    write_keys(adc, c.*member, std::span<const Key<Adc>>(kAdcKeys));
    out.insert(name, std::move(adc));
  }
}

std::string platform_key_reference() {
  std::string text = describe_keys("platform", std::span<const Key<Pf>>(kPlatformKeys), {});
  for (const auto& [name, member] : sim::kAdcChannels)
    text += describe_keys(fmt::format("platform.{}", name).c_str(),
                          std::span<const Key<Adc>>(kAdcKeys), {});
  return text;
}

sim::PlatformConfig read_platform(TableReader& t) {
  sim::PlatformConfig c;
  read_keys(t, c, std::span<const Key<Pf>>(kPlatformKeys));
  for (const auto& [name, member] : sim::kAdcChannels) {
    TableReader adc = t.table(name);
    read_keys(adc, c.*member, std::span<const Key<Adc>>(kAdcKeys));
    adc.finish();
  }
  t.refuse(sim::validate(c));
  t.finish();
  return c;
}

std::span<const Key<control::TocConfig>> toc_keys() { return kTocKeys; }

control::TocConfig read_toc(TableReader& t, control::TocConfig c) {
  read_keys(t, c, toc_keys());
  t.refuse(control::validate(c));
  t.finish();
  return c;
}

control::PiConfig read_pi(TableReader& t, control::PiConfig c) {
  read_keys(t, c, pi_keys());
  t.refuse(control::validate(c));
  t.finish();
  return c;
}

}  // namespace buckrl::config
