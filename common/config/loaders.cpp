#include "config/loaders.hpp"

#include <limits>

namespace buckrl::config {

sim::PlantParams read_plant(TableReader& t, const sim::PlantParams& defaults) {
  sim::PlantParams p = defaults;
  p.vin_v = t.number("vin_v", p.vin_v);
  p.inductance_h = t.number("inductance_h", p.inductance_h);
  p.capacitance_f = t.number("capacitance_f", p.capacitance_f);
  const double r = t.number("load_resistance_ohm", 0.0);
  if (r < 0.0) t.fail("load_resistance_ohm", "must be > 0, or 0 for no resistive load");
  if (t.has("load_resistance_ohm"))
    p.load_resistance_ohm = r == 0.0 ? std::numeric_limits<double>::infinity() : r;
  p.inductor_resistance_ohm = t.number("inductor_resistance_ohm", p.inductor_resistance_ohm);
  p.cpl_vmin_v = t.number("cpl_vmin_v", p.cpl_vmin_v);
  p.switching_frequency_hz = t.number("switching_frequency_hz", p.switching_frequency_hz);
  const std::string topo =
      t.string("topology", p.topology == sim::Topology::kDiode ? "diode" : "synchronous");
  if (topo == "synchronous")
    p.topology = sim::Topology::kSynchronous;
  else if (topo == "diode")
    p.topology = sim::Topology::kDiode;
  else
    t.fail("topology", "expected \"synchronous\" or \"diode\", got \"" + topo + "\"");
  t.refuse(sim::validate(p));
  t.finish();
  return p;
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
  t.refuse(sim::validate(r));
  t.finish();
  return r;
}

control::PiConfig read_pi(TableReader& t, control::PiConfig c) {
  c.kvp = t.number("kvp", c.kvp);
  c.kvi = t.number("kvi", c.kvi);
  c.kcp = t.number("kcp", c.kcp);
  c.kci = t.number("kci", c.kci);
  c.current_max_a = t.number("current_max_a", c.current_max_a);
  c.current_min_a = t.number("current_min_a", c.current_min_a);
  t.refuse(control::validate(c));
  t.finish();
  return c;
}

}  // namespace buckrl::config
