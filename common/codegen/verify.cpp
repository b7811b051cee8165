#include "codegen/verify.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "codegen/c_controller.hpp"
#include "eval/baselines.hpp"
#include "eval/report.hpp"
#include "eval/scenario.hpp"
#include "train/policy_io.hpp"

namespace buckrl::codegen {

namespace {

// Drives the plant with the C controller; the C++ policy (and the host build of a pil-
// variant) sees the same samples.
class Lockstep final : public control::Controller {
 public:
  Lockstep(ExportedController& c, rl::DqnPolicy& p, VariantCheck& check,
           control::Controller* driver, control::Controller* host_twin)
      : c_(c), p_(p), check_(check), driver_(driver), twin_(host_twin) {}
  void reset() override {
    c_.reset();
    p_.reset();
    if (driver_) driver_->reset();
    if (twin_) twin_->reset();
  }
  double update(const control::Measurement& m) override {
    const double d = c_.update(m);
    if (twin_) {
      ++check_.periods;
      check_.same_duty_as_host += static_cast<float>(twin_->update(m)) == static_cast<float>(d);
    }
    const std::uint64_t before = p_.agent_steps();
    const double diff = std::abs(d - p_.update(m));
    check_.max_duty_diff = std::max(check_.max_duty_diff, diff);
    if (diff > 1e-4 && check_.first_diff_s < 0) check_.first_diff_s = m.time_s;
    if (p_.agent_steps() != before) {
      ++check_.steps;
      check_.same += c_.last_action() == p_.last_action();
      if (p_.last_action_decided()) {
        ++check_.decided_steps;
        check_.same_decided += c_.last_action() == p_.last_action();
      }
    }
    return driver_ ? driver_->update(m) : d;
  }
  std::string name() const override { return c_.name(); }

 private:
  ExportedController& c_;
  rl::DqnPolicy& p_;
  VariantCheck& check_;
  control::Controller* driver_;
  control::Controller* twin_;
};

}  // namespace

std::vector<VariantCheck> verify_export(const std::string& ckpt, const std::string& dir,
                                        const std::vector<std::string>& scenarios,
                                        const std::vector<std::string>& variants,
                                        const std::string& driver) {
  std::vector<VariantCheck> out;
  auto policy = train::load_policy(ckpt);
  auto shadow = train::load_policy(ckpt);
  sim::SimulatorOptions opt;
  for (const auto& name : scenarios) {
    const eval::Scenario s = eval::load_scenario(name);
    std::unique_ptr<control::Controller> drives =
        driver.empty() ? nullptr : eval::make_baseline(driver, s);
    const eval::Evaluated reference = drives ? eval::Evaluated{} : eval::evaluate(s, *policy, opt);
    for (const auto& v : variants) {
      const auto c = make_exported(dir, v);
      VariantCheck check;
      check.variant = v;
      check.scenario = name;
      check.driver = driver;
      // A pil- variant runs beside the same C built for this host.
      const auto twin = v.starts_with("pil-") ? make_exported(dir, v.substr(4, 3)) : nullptr;
      Lockstep both(*c, *shadow, check, drives.get(), twin.get());
      const eval::Evaluated run = eval::evaluate(s, both, opt);
      if (!drives) check.metrics = eval::compare_metrics(run.metrics, reference.metrics);
      if (auto* pil = dynamic_cast<PilController*>(c.get())) {
        check.instructions = instruction_stats(pil->step_instructions());
        check.stack = pil->stack_use();
      }
      out.push_back(std::move(check));
    }
  }
  return out;
}

std::string format_checks(const std::vector<VariantCheck>& checks) {
  std::string s;
  for (const auto& c : checks) {
    s += fmt::format(
        "{} on {}: the same action as the C++ policy on {} of {} steps ({:.3f} %; {} of the {} "
        "whose action decided the duty, {:.3f} %), duty within {:.2g}{}; ",
        c.variant, c.scenario, c.same, c.steps, 100.0 * c.agreement(), c.same_decided,
        c.decided_steps, 100.0 * c.decided_agreement(), c.max_duty_diff,
        c.first_diff_s >= 0 ? fmt::format(" (first off by > 1e-4 at {:.6f} s)", c.first_diff_s)
                            : std::string());
    if (c.instructions.steps > 0)
      s += fmt::format(
          "the host C build's duty bit for bit in {} of {} periods; {}-{}-{} instructions per "
          "step (min-median-max), {} B of stack; ",
          c.same_duty_as_host, c.periods, c.instructions.min, c.instructions.median,
          c.instructions.max, c.stack.step_bytes);
    if (!c.driver.empty()) {
      s += fmt::format("the plant driven by {}\n", c.driver);
      continue;
    }
    if (c.metrics_equal()) {
      s += fmt::format("metrics equal within the verdict's tolerances ({} of {})\n", c.metrics.ties,
                       c.metrics.metrics.size());
      continue;
    }
    s += c.metrics.complete ? "metrics differ:" : "the run did not complete;";
    for (const auto& m : c.metrics.metrics)
      if (m.outcome != 0)
        s += fmt::format(" {} {} {:.6g} vs {:.6g} ({:+.3g}),", m.event, m.metric, m.candidate,
                         m.baseline, m.candidate - m.baseline);
    s.back() = '\n';
  }
  return s;
}

}  // namespace buckrl::codegen
