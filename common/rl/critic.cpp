#include "rl/critic.hpp"

#include <fmt/format.h>

#include <cmath>
#include <random>
#include <stdexcept>

namespace buckrl::rl {

std::string Architecture::describe() const {
  std::string h;
  for (int x : hidden) h += (h.empty() ? "" : "-") + std::to_string(x);
  return fmt::format("{} obs={} actions={} action_dim={} hidden={}",
                     util::name_of(kCriticKindNames, kind), obs_dim, num_actions, action_dim, h);
}

Status Architecture::validate() const {
  if (obs_dim < 1 || obs_dim > 64)
    return Status::error(fmt::format("obs_dim {} out of [1, 64]", obs_dim));
  if (num_actions < 2 || num_actions > 4096)
    return Status::error(fmt::format("num_actions {} out of [2, 4096]", num_actions));
  for (int x : hidden)
    if (x < 1 || x > 4096) return Status::error(fmt::format("hidden width {} out of [1, 4096]", x));
  if (kind == CriticKind::kPaper) {
    if (hidden.size() != 2) return Status::error("the paper critic takes hidden = [M, N] (P = N)");
    if (action_dim < 1 || action_dim > 8) return Status::error("action_dim out of [1, 8]");
  } else if (kind == CriticKind::kMlp) {
    if (hidden.empty()) return Status::error("the MLP critic needs at least one hidden layer");
  } else {
    return Status::error("unknown critic kind");
  }
  return {};
}

namespace {

using MatMap = Eigen::Map<Matrix>;
using VecMap = Eigen::Map<Vector>;

/// Lays out dense layers in a flat vector: W (out x in) then b (out) per layer.
struct Layout {
  struct Layer {
    int in, out;
    std::size_t w, b;  // offsets
  };
  std::vector<Layer> layers;
  std::size_t total = 0;
  void add(int in, int out) {
    layers.push_back({in, out, total, total + static_cast<std::size_t>(in) * out});
    total += static_cast<std::size_t>(in) * out + out;
  }
};

MatMap weight(Vector& v, const Layout::Layer& l) { return MatMap(v.data() + l.w, l.out, l.in); }
VecMap bias(Vector& v, const Layout::Layer& l) { return VecMap(v.data() + l.b, l.out); }

void init(Vector& params, const Layout& layout, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  params.setZero(static_cast<Eigen::Index>(layout.total));
  for (const auto& l : layout.layers) {
    const float limit = std::sqrt(6.0f / static_cast<float>(l.in));  // He uniform for ReLU
    std::uniform_real_distribution<float> u(-limit, limit);
    MatMap w = weight(params, l);
    for (Eigen::Index i = 0; i < w.size(); ++i) w.data()[i] = u(rng);
  }
}

class PaperCritic final : public Critic {
 public:
  PaperCritic(const Architecture& a, const Matrix& action_features, std::uint64_t seed)
      : Critic(a), features_(action_features) {
    const int m = a.hidden[0], n = a.hidden[1];
    layout_.add(a.obs_dim, m);     // 0: state FC(M)
    layout_.add(m, n);             // 1: state FC(N)
    layout_.add(a.action_dim, n);  // 2: action FC(P = N)
    layout_.add(n, 1);             // 3: output FC(1)
    init(params_, layout_, seed);
  }
  std::unique_ptr<Critic> clone() const override { return std::make_unique<PaperCritic>(*this); }

  void q_all(const Eigen::Ref<const Matrix>& obs, Matrix& out) override {
    state_path(obs);
    action_path();
    const auto& lo = layout_.layers[3];
    const auto wq = weight(params_, lo);
    const float bq = bias(params_, lo)[0];
    const Eigen::Index batch = obs.cols();
    out.resize(arch_.num_actions, batch);
    for (int a = 0; a < arch_.num_actions; ++a) {
      z_.noalias() = (hs_.colwise() + ha_.col(a)).cwiseMax(0.0f);
      out.row(a).noalias() = wq * z_;
      out.row(a).array() += bq;
    }
  }

  void q_taken(const Eigen::Ref<const Matrix>& obs, const IndexVector& actions,
               Vector& q) override {
    state_path(obs);
    action_path();
    const Eigen::Index batch = obs.cols();
    z_.resize(hs_.rows(), batch);
    for (Eigen::Index b = 0; b < batch; ++b)
      z_.col(b) = (hs_.col(b) + ha_.col(actions[b])).cwiseMax(0.0f);
    const auto& lo = layout_.layers[3];
    q.noalias() = (weight(params_, lo) * z_).transpose();
    q.array() += bias(params_, lo)[0];
    obs_ = obs;
    actions_ = actions;
  }

  void backward(const Vector& dq, Vector& grad) override {
    grad.setZero(params_.size());
    const auto& l0 = layout_.layers[0];
    const auto& l1 = layout_.layers[1];
    const auto& la = layout_.layers[2];
    const auto& lo = layout_.layers[3];
    // Output layer.
    weight(grad, lo).noalias() = dq.transpose() * z_.transpose();
    bias(grad, lo)[0] = dq.sum();
    dz_.noalias() = weight(params_, lo).transpose() * dq.transpose();
    dz_.array() *= (z_.array() > 0.0f).cast<float>();
    // Action path: one row of features per taken action.
    MatMap gwa = weight(grad, la);
    VecMap gba = bias(grad, la);
    for (Eigen::Index b = 0; b < dz_.cols(); ++b) {
      gwa.noalias() += dz_.col(b) * features_.row(actions_[b]);
      gba += dz_.col(b);
    }
    // State path.
    weight(grad, l1).noalias() = dz_ * h1_.transpose();
    bias(grad, l1) = dz_.rowwise().sum();
    dh1_.noalias() = weight(params_, l1).transpose() * dz_;
    dh1_.array() *= (h1_.array() > 0.0f).cast<float>();
    weight(grad, l0).noalias() = dh1_ * obs_.transpose();
    bias(grad, l0) = dh1_.rowwise().sum();
  }

 private:
  void state_path(const Eigen::Ref<const Matrix>& obs) {
    const auto& l0 = layout_.layers[0];
    const auto& l1 = layout_.layers[1];
    h1_.noalias() = weight(params_, l0) * obs;
    h1_ = (h1_.colwise() + bias(params_, l0)).cwiseMax(0.0f);
    hs_.noalias() = weight(params_, l1) * h1_;
    hs_.colwise() += bias(params_, l1);
  }
  void action_path() {
    const auto& la = layout_.layers[2];
    ha_.noalias() = weight(params_, la) * features_.transpose();
    ha_.colwise() += bias(params_, la);
  }

  Matrix features_;  // num_actions x action_dim
  Layout layout_;
  Matrix obs_, h1_, hs_, ha_, z_, dz_, dh1_;
  IndexVector actions_;
};

class MlpCritic final : public Critic {
 public:
  MlpCritic(const Architecture& a, std::uint64_t seed) : Critic(a) {
    int in = a.obs_dim;
    for (int h : a.hidden) {
      layout_.add(in, h);
      in = h;
    }
    layout_.add(in, a.num_actions);
    init(params_, layout_, seed);
    act_.resize(layout_.layers.size() + 1);
  }
  std::unique_ptr<Critic> clone() const override { return std::make_unique<MlpCritic>(*this); }

  void q_all(const Eigen::Ref<const Matrix>& obs, Matrix& out) override {
    forward(obs);
    out = act_.back();
  }

  void q_taken(const Eigen::Ref<const Matrix>& obs, const IndexVector& actions,
               Vector& q) override {
    forward(obs);
    const Matrix& o = act_.back();
    q.resize(obs.cols());
    for (Eigen::Index b = 0; b < obs.cols(); ++b) q[b] = o(actions[b], b);
    actions_ = actions;
  }

  void backward(const Vector& dq, Vector& grad) override {
    grad.setZero(params_.size());
    const std::size_t n = layout_.layers.size();
    delta_.setZero(arch_.num_actions, dq.size());
    for (Eigen::Index b = 0; b < dq.size(); ++b) delta_(actions_[b], b) = dq[b];
    for (std::size_t k = n; k-- > 0;) {
      const auto& l = layout_.layers[k];
      weight(grad, l).noalias() = delta_ * act_[k].transpose();
      bias(grad, l) = delta_.rowwise().sum();
      if (k == 0) break;
      prev_.noalias() = weight(params_, l).transpose() * delta_;
      prev_.array() *= (act_[k].array() > 0.0f).cast<float>();
      delta_.swap(prev_);
    }
  }

 private:
  void forward(const Eigen::Ref<const Matrix>& obs) {
    act_[0] = obs;
    for (std::size_t k = 0; k < layout_.layers.size(); ++k) {
      const auto& l = layout_.layers[k];
      act_[k + 1].noalias() = weight(params_, l) * act_[k];
      act_[k + 1].colwise() += bias(params_, l);
      if (k + 1 < layout_.layers.size()) act_[k + 1] = act_[k + 1].cwiseMax(0.0f);
    }
  }

  Layout layout_;
  std::vector<Matrix> act_;  // act_[0] = input, act_[k] = output of layer k-1
  Matrix delta_, prev_;
  IndexVector actions_;
};

}  // namespace

std::unique_ptr<Critic> make_critic(const Architecture& arch, const Matrix& action_features,
                                    std::uint64_t seed) {
  if (Status e = arch.validate(); !e.ok()) throw std::invalid_argument("critic: " + e.message());
  if (arch.kind == CriticKind::kPaper) {
    if (action_features.rows() != arch.num_actions || action_features.cols() != arch.action_dim)
      throw std::invalid_argument(fmt::format("critic: action features are {}x{}, expected {}x{}",
                                              action_features.rows(), action_features.cols(),
                                              arch.num_actions, arch.action_dim));
    return std::make_unique<PaperCritic>(arch, action_features, seed);
  }
  return std::make_unique<MlpCritic>(arch, seed);
}

}  // namespace buckrl::rl
