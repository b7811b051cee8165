#pragma once
/// Q-function critics over a discrete action set, parameters in one flat float vector.
///
/// Batches are column-major: one observation per column (obs_dim x B), so a row-major replay
/// batch maps onto them without a copy. Two architectures:
///  - `kPaper`: the paper's Q(s, a). State path s -> FC(M) -> ReLU -> FC(N); action path
///    a -> FC(P); the paths merged by addition (P = N, MATLAB's additionLayer) -> ReLU -> FC(1).
///    The state path runs once per state and the action path once per action, so scoring all A
///    actions costs A x N per state beyond that, never a state-path pass per action.
///  - `kMlp`: a multi-output MLP s -> FC(h1) -> ReLU -> ... -> FC(A) (the authors' 64-64).
/// Contract: not thread-safe (activations are cached between `q_taken` and `backward`); no
/// allocation once a batch size has been seen; deterministic for a given seed.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "util/enum_names.hpp"
#include "util/status.hpp"

namespace buckrl::rl {

using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic>;
using Vector = Eigen::VectorXf;
using IndexVector = Eigen::Matrix<std::int32_t, Eigen::Dynamic, 1>;

enum class CriticKind : std::uint32_t { kPaper = 1, kMlp = 2 };
inline constexpr std::array<util::EnumName<CriticKind>, 2> kCriticKindNames{
    {{CriticKind::kPaper, "paper"}, {CriticKind::kMlp, "mlp"}}};

/// What a parameter vector means; weights whose descriptor differs are refused.
struct Architecture {
  CriticKind kind = CriticKind::kPaper;
  int obs_dim = 6;
  int num_actions = 12;
  int action_dim = 1;       ///< Features per action fed to the paper critic's action path.
  std::vector<int> hidden;  ///< Paper: {M, N} (P = N). MLP: hidden layer widths.
  bool operator==(const Architecture&) const = default;
  std::string describe() const;
  /// Ok if usable, else an error with the reason.
  Status validate() const;
};

class Critic {
 public:
  virtual ~Critic() = default;
  const Architecture& arch() const { return arch_; }
  std::size_t num_params() const { return static_cast<std::size_t>(params_.size()); }
  Vector& params() { return params_; }
  const Vector& params() const { return params_; }

  /// Q of every action: `out` is num_actions x B.
  virtual void q_all(const Eigen::Ref<const Matrix>& obs, Matrix& out) = 0;
  /// Q of the taken actions (size B), caching what `backward` needs.
  virtual void q_taken(const Eigen::Ref<const Matrix>& obs, const IndexVector& actions,
                       Vector& q) = 0;
  /// Gradient of sum_b dq_b * q_b with respect to params() (overwrites `grad`), using the
  /// activations of the last `q_taken`.
  virtual void backward(const Vector& dq, Vector& grad) = 0;
  virtual std::unique_ptr<Critic> clone() const = 0;

 protected:
  Critic(Architecture a) : arch_(std::move(a)) {}
  Architecture arch_;
  Vector params_;
};

/// Builds a critic with freshly initialized weights (He-uniform, zero biases) from `seed`.
/// `action_features` (num_actions x action_dim) feed the paper critic's action path.
std::unique_ptr<Critic> make_critic(const Architecture& arch, const Matrix& action_features,
                                    std::uint64_t seed);

}  // namespace buckrl::rl
