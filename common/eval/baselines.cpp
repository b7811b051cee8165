#include "eval/baselines.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "config/loaders.hpp"
#include "config/paths.hpp"
#include "config/toml_reader.hpp"
#include "control/smc.hpp"
#include "control/toc.hpp"

namespace buckrl::eval {

namespace fs = std::filesystem;

namespace {

control::TocConfig toc_defaults(const Scenario& s, const control::PiConfig& pi) {
  control::TocConfig t;
  t.vref_v = s.vref_v;
  t.inductance_h = s.nominal.inductance_h;
  t.capacitance_f = s.nominal.capacitance_f;
  t.sample_period_s = s.plant.period_s();
  t.current_max_a = s.current_max_a;
  t.pi = pi;
  return t;
}

}  // namespace

ControllerFile load_controller_file(const std::string& path, const Scenario& s) {
  if (!fs::is_regular_file(path))
    throw config::ConfigError(fmt::format("{}: no such controller file", path));
  const toml::table doc = config::parse_file(path);
  config::TableReader root(doc, path, "");
  ControllerFile f;
  f.file = path;
  f.kind = root.string("kind", "pi");
  if (f.kind != "pi" && f.kind != "toc")
    root.fail("kind", fmt::format("unknown kind \"{}\" (expected pi or toc)", f.kind));
  f.name = root.string("name", fs::path(path).stem().string());
  if (f.name.empty()) root.fail("name", "must not be empty");
  f.description = root.string("description", "");
  control::PiConfig defaults = s.pi;
  defaults.current_max_a = s.current_max_a;
  if (f.kind == "pi") {
    if (!root.has("pi")) root.fail("pi", "missing: the [pi] table with kvp, kvi, kcp, kci");
    config::TableReader pi = root.table("pi");
    f.pi = config::read_pi(pi, defaults);
  } else {
    const std::string handover = root.string("handover", "");
    const std::string handover_path = config::named_controller_path(handover);
    if (handover_path.empty() || handover_path == path)
      root.fail("handover", fmt::format("\"{}\" is not a shipped PI controller", handover));
    const ControllerFile law = load_controller_file(handover_path, s);
    if (law.kind != "pi") root.fail("handover", fmt::format("\"{}\" is not a PI", handover));
    f.pi = law.pi;
    if (!root.has("toc")) root.fail("toc", "missing: the [toc] table (its model)");
    config::TableReader toc = root.table("toc");
    f.toc = config::read_toc(toc, toc_defaults(s, f.pi));
  }
  root.finish();
  return f;
}

void write_controller_file(const std::string& path, const ControllerFile& f,
                           const std::vector<std::string>& comment) {
  std::string text;
  for (const auto& c : comment) text += "# " + c + "\n";
  text += fmt::format("kind = \"pi\"\nname = \"{}\"\ndescription = \"{}\"\n\n[pi]\n", f.name,
                      f.description);
  text += fmt::format("kvp = {:.6g}\nkvi = {:.6g}\nkcp = {:.6g}\nkci = {:.6g}\n", f.pi.kvp,
                      f.pi.kvi, f.pi.kcp, f.pi.kci);
  text += fmt::format("current_max_a = {:.6g}\ncurrent_min_a = {:.6g}\n", f.pi.current_max_a,
                      f.pi.current_min_a);
  if (f.pi.soft_start_s > 0.0) text += fmt::format("soft_start_s = {:.6g}\n", f.pi.soft_start_s);
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << text;
    out.flush();
    if (!out) throw std::runtime_error(fmt::format("cannot write {}", tmp));
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec)
    throw std::runtime_error(fmt::format("cannot rename {} to {}: {}", tmp, path, ec.message()));
}

std::vector<std::string> named_controllers() {
  return config::toml_names(config::controller_dir());
}

bool is_baseline(const std::string& spec) {
  return spec == "pi" || spec.starts_with("pi:") || spec == "smc" ||
         !config::named_controller_path(spec).empty();
}

namespace {

// The controller a file describes (its kind's), under `name`.
std::unique_ptr<control::Controller> from_file(const ControllerFile& f, const std::string& name) {
  if (f.kind == "toc") return std::make_unique<control::TimeOptimalController>(f.toc, name);
  return std::make_unique<control::DoubleLoopPi>(f.pi, name);
}

}  // namespace

std::unique_ptr<control::Controller> make_baseline(const std::string& spec, const Scenario& s) {
  if (spec == "pi") return std::make_unique<control::DoubleLoopPi>(s.pi);
  if (spec.starts_with("pi:")) {
    const std::string path = spec.substr(3);
    if (path.empty())
      throw config::ConfigError(fmt::format("--controller {}: expected pi:FILE", spec));
    const ControllerFile f = load_controller_file(path, s);
    return from_file(f, f.name);
  }
  if (const std::string path = config::named_controller_path(spec); !path.empty()) {
    // Named as asked, so reports and verdicts find it under the name the user gave.
    return from_file(load_controller_file(path, s), spec);
  }
  if (spec == "smc") {
    control::SmcConfig c = control::SmcConfig::for_plant(s.nominal, s.vref_v);
    c.current_max_a = s.current_max_a;
    return std::make_unique<control::SlidingModeController>(c);
  }
  throw config::ConfigError(
      fmt::format("--controller {}: unknown baseline (expected pi, smc, pi:FILE or a controller "
                  "of {}: {})",
                  spec, config::controller_dir(), fmt::join(named_controllers(), ", ")));
}

Evaluated evaluate_baseline(const std::string& spec, const Scenario& s,
                            const sim::SimulatorOptions& options) {
  auto c = make_baseline(spec, s);
  return evaluate(s, *c, options);
}

}  // namespace buckrl::eval
