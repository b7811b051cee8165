#include "rl/collector.hpp"

#include <cmath>
#include <stdexcept>

namespace buckrl::rl {

TransitionView CollectedStep::view(int k) const {
  const auto dim = static_cast<std::size_t>(obs.rows());
  return {
      {obs.col(k).data(), dim}, action[k], reward[k], discount[k], {next_obs.col(k).data(), dim}};
}

ExperienceCollector::ExperienceCollector(ConverterEnv& env, int n_step, double gamma,
                                         std::uint64_t action_seed)
    : env_(env), rng_(action_seed), any_action_(0, env.actions().size() - 1) {
  const int n = env.num_envs(), dim = env.obs_dim();
  for (int i = 0; i < n; ++i) nstep_.emplace_back(n_step, gamma, dim);
  // An episode end flushes a lane's whole window: at most n_step transitions per lane a step.
  const int cap = n * n_step;
  out_.obs.resize(dim, cap);
  out_.next_obs.resize(dim, cap);
  for (auto* v : {&out_.action, &out_.lane}) v->resize(cap);
  for (auto* v : {&out_.reward, &out_.discount}) v->resize(cap);
  for (auto* v : {&out_.terminated, &out_.truncated}) v->resize(cap);
  prev_obs_.resize(dim, n);
  act_.resize(n);
  ended_.reserve(n);
  env_.reset_all();
}

const CollectedStep& ExperienceCollector::step(Critic& online, double epsilon) {
  const int n = env_.num_envs();
  prev_obs_ = env_.last().obs;
  online.q_all(prev_obs_, q_);
  for (int i = 0; i < n; ++i) {
    Eigen::Index a;
    q_.col(i).maxCoeff(&a);
    // The draw comes first so the action stream does not depend on Q (seeded runs repeat).
    act_[i] = unit_(rng_) < epsilon ? any_action_(rng_) : static_cast<std::int32_t>(a);
  }
  ended_.clear();
  env_.step(act_, &ended_);
  const EnvStep& s = env_.last();
  out_.size = 0;
  for (int i = 0; i < n; ++i)
    nstep_[i].add(prev_obs_.col(i).data(), act_[i], s.reward[i], s.final_obs.col(i).data(),
                  s.terminated[i], s.truncated[i], [&](const NStepTransition& t) {
                    const int k = out_.size++;
                    out_.obs.col(k) = Eigen::Map<const Eigen::VectorXf>(t.obs, out_.obs.rows());
                    out_.next_obs.col(k) =
                        Eigen::Map<const Eigen::VectorXf>(t.next_obs, out_.obs.rows());
                    out_.action[k] = t.action;
                    out_.lane[k] = i;
                    out_.reward[k] = t.reward;
                    out_.discount[k] = t.discount;
                    out_.terminated[k] = t.terminated;
                    out_.truncated[k] = t.truncated;
                  });
  env_steps_ += static_cast<std::uint64_t>(n);
  for (const EpisodeEnd& e : ended_) {
    recent_returns_.push_back(e.return_sum);
    if (recent_returns_.size() > 100) recent_returns_.pop_front();
    ++episodes_;
  }
  return out_;
}

double ExperienceCollector::mean_return() const {
  if (recent_returns_.empty()) return 0.0;
  double sum = 0.0;
  for (double r : recent_returns_) sum += r;
  return sum / static_cast<double>(recent_returns_.size());
}

void ExperienceCollector::initial_priorities(Critic& online, Critic& target,
                                             std::vector<float>& out) {
  const int m = out_.size;
  out.resize(m);
  if (m == 0) return;
  online.q_all(out_.obs.leftCols(m), q_);
  target.q_all(out_.next_obs.leftCols(m), q_next_);
  for (int k = 0; k < m; ++k) {
    const float y = out_.reward[k] + out_.discount[k] * q_next_.col(k).maxCoeff();
    const float p = std::abs(q_(out_.action[k], k) - y);
    out[k] = std::isfinite(p) ? p : 0.0f;
  }
}

}  // namespace buckrl::rl
