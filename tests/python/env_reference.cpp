// The C++ side of the Python module's trajectory test: the default run config's environment
// built as the trainer builds it (rl::ConverterEnv, lane seed = SEED + lane), stepped with the
// test's action pattern, every observation and reward written as float32 to stdout.
//   buckrl-env-reference SEED NUM_ENVS STEPS discrete|duty
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "config/run_config.hpp"
#include "rl/converter_env.hpp"

namespace {

// The action pattern the Python test applies: lane i at step k.
std::int32_t action_of(int i, int k, int num_actions) { return (i + 2 * k) % num_actions; }
double duty_of(int i, int k) { return 0.3 + 0.05 * ((i + k) % 9); }

void write(const float* data, std::size_t n) {
  if (std::fwrite(data, sizeof(float), n, stdout) != n) std::exit(1);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: %s SEED NUM_ENVS STEPS discrete|duty\n", argv[0]);
    return 2;
  }
  const std::uint64_t seed = std::strtoull(argv[1], nullptr, 10);
  const int n = std::atoi(argv[2]), steps = std::atoi(argv[3]);
  const bool duty = std::string(argv[4]) == "duty";
  buckrl::config::RunConfig c =
      buckrl::config::load_run_config(buckrl::config::default_config_path(), {});
  c.env.num_envs = n;
  const buckrl::rl::ActionSpace actions(c.actions);
  buckrl::rl::ConverterEnv env(c.env, c.observation, c.reward, actions, c.plant, c.randomize,
                               c.vref_v, seed,
                               buckrl::rl::with_seed(c.platform, c.platform.seed + seed));
  env.reset_all();
  write(env.last().obs.data(), env.last().obs.size());
  std::vector<std::int32_t> a(n);
  std::vector<double> d(n);
  for (int k = 0; k < steps; ++k) {
    for (int i = 0; i < n; ++i) {
      a[i] = action_of(i, k, static_cast<int>(actions.size()));
      d[i] = duty_of(i, k);
    }
    if (duty)
      env.step_duty(d.data(), nullptr);
    else
      env.step(a, nullptr);
    write(env.last().obs.data(), env.last().obs.size());
    write(env.last().reward.data(), env.last().reward.size());
  }
  return 0;
}
