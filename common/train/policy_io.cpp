#include "train/policy_io.hpp"

#include <fmt/format.h>

#include <stdexcept>

#include "rl/checkpoint.hpp"
#include "util/seeds.hpp"

namespace buckrl::train {

config::RunConfig checkpoint_config(const std::string& path) {
  const rl::CheckpointMeta meta = rl::read_checkpoint_meta(path);
  toml::table doc;
  try {
    doc = toml::parse(meta.config_toml);
  } catch (const toml::parse_error& e) {
    throw std::runtime_error(
        fmt::format("{}: embedded config does not parse: {}", path, e.description()));
  }
  return config::parse_run_config(doc, path + " (embedded config)");
}

std::unique_ptr<rl::DqnPolicy> greedy_policy(const config::RunConfig& c, const rl::Critic& critic,
                                             std::string name) {
  return std::make_unique<rl::DqnPolicy>(c.observation, c.actions, c.env.periods_per_step,
                                         c.plant.period_s(), critic.clone(), std::move(name));
}

std::unique_ptr<rl::DqnPolicy> load_policy(const std::string& path, std::string name) {
  const config::RunConfig c = checkpoint_config(path);
  const rl::ActionSpace actions(c.actions);
  auto critic =
      rl::make_critic(config::architecture(c), actions.features(), util::critic_seed(c.seed));
  rl::Dqn dqn(c.dqn, std::move(critic));
  rl::load_checkpoint(path, dqn, nullptr);
  return greedy_policy(c, dqn.online(), std::move(name));
}

std::unique_ptr<rl::DqnPolicy> held_policy(const std::string& path, int a) {
  auto p = load_policy(path, fmt::format("hold:{}", a));
  if (a < 0 || a >= p->actions().size())
    throw std::out_of_range(fmt::format("the checkpoint has {} actions", p->actions().size()));
  p->hold_action(a);
  return p;
}

std::vector<std::unique_ptr<rl::DqnPolicy>> held_laws(const std::string& path) {
  const rl::ActionSpace actions(checkpoint_config(path).actions);
  std::vector<std::unique_ptr<rl::DqnPolicy>> laws;
  for (int a : {actions.law_action(), actions.toc_action()})
    if (a >= 0) laws.push_back(held_policy(path, a));
  return laws;
}

}  // namespace buckrl::train
