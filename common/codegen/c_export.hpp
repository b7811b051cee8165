#pragma once
/// `buckrl export`: a trained policy's whole controller step (observation, law, modulator,
/// critic, argmax) as dependency-free C99 for a converter's microcontroller, in two variants:
/// float32, and a Q15 critic (int16 weights and activations, int32 accumulators, power-of-two
/// scales chosen from states recorded in closed loop).

#include <cstdint>
#include <string>
#include <vector>

#include "config/run_config.hpp"
#include "rl/critic.hpp"

namespace buckrl::codegen {

/// One dense layer, row-major weights (out x in): y = W x + b.
struct DenseLayer {
  int in = 0, out = 0;
  std::vector<float> w, b;
  float at(int row, int col) const { return w[static_cast<std::size_t>(row) * in + col]; }
};

/// The critic as the generated C computes it. Paper: layers {state FC(M), state FC(N)}, the
/// action path folded into one vector per action (`action_path`, num_actions x N), and the
/// output FC(1). MLP: every layer, the last with num_actions outputs.
struct CriticNet {
  rl::CriticKind kind = rl::CriticKind::kPaper;
  std::vector<DenseLayer> layers;               ///< Paper: state layers then the output layer.
  std::vector<std::vector<float>> action_path;  ///< Paper only: Wa a + ba per action.
};
/// Reads `critic`'s parameters (rl::Critic's column-major layout). O(parameters).
CriticNet critic_net(const rl::Critic& critic, const Eigen::MatrixXf& action_features);

/// Activation ranges over recorded observations: the largest |value| per observation feature
/// and per quantized activation (paper: h1 then z = relu(hs + ha); MLP: every hidden layer).
struct Ranges {
  std::vector<double> obs_max, act_max;
  std::size_t samples = 0;
};
/// `obs` holds one observation per entry. O(samples x MACs).
Ranges record_ranges(const CriticNet& net, const std::vector<std::vector<float>>& obs);

/// One Q15 layer: y_acc = sum_j w[i][j] x[j] + b[i] in int32, with value = acc / 2^acc_exp.
struct QLayer {
  int in = 0, out = 0;
  std::vector<std::int16_t> w;    ///< Empty when the layer has int32 weights (w32).
  std::vector<std::int32_t> w32;  ///< The paper critic's output layer only.
  std::vector<std::int64_t> b64;  ///< The paper critic's first layer: 64-bit bias (b empty).
  std::vector<std::int32_t> b;
  int acc_exp = 0;
};
/// The Q15 critic: value = integer / 2^exponent, one exponent per tensor (per feature for the
/// input). Every int32 accumulator is bounded below 2^31 for any int16 input (checked at
/// export). Paper critic: the inputs are int32 into a first layer summed in 64 bits (int16
/// weights with one exponent per input column), z = relu(hs + ha) stays int32 and the output
/// layer has int32 weights and a 64-bit accumulator, since trained Q values of two actions can
/// differ by 1e-4 of Q, below what int16 inputs, z or weights resolve.
struct Q15Net {
  std::vector<int> input_exp;  ///< Per observation feature (paper critic: int32 inputs).
  std::vector<QLayer> layers;  ///< As CriticNet::layers.
  std::vector<int> act_exp;    ///< The int16 activations after each requantization.
  std::vector<std::vector<std::int32_t>> action_path;  ///< Paper: at layers[1].acc_exp.
};
/// Formats from `r` with 25 % headroom: the largest exponent whose int16 range holds
/// 1.25 x the recorded maximum. Throws std::runtime_error when no format keeps an accumulator
/// bounded. O(parameters).
Q15Net quantize(const CriticNet& net, const Ranges& r);

/// Resources of one generated variant, counted from what export writes.
struct Figures {
  std::string variant;          ///< "f32" or "q15".
  std::size_t const_bytes = 0;  ///< Weights and tables (flash).
  std::size_t state_bytes = 0;  ///< sizeof(buckrl_state) (RAM kept between periods).
  std::size_t stack_bytes = 0;  ///< Activations on the stack per step.
  std::uint64_t macs = 0;       ///< Critic multiply-accumulates per agent step.
  std::uint64_t divisions = 0;  ///< Float divisions per agent step (pipeline).
  std::uint64_t other_ops = 0;  ///< Other float ops, compares and clamps per agent step.
  double cycles_m4 = 0.0;       ///< Estimated Cortex-M4F cycles per agent step (a model).
};

struct ExportResult {
  std::vector<std::string> files;  ///< Paths written.
  std::uint64_t updates = 0;       ///< The checkpoint's update count.
  Figures f32, q15;
  Q15Net q15_net;
  Ranges ranges;
  std::string formats;  ///< The Q15 formats, one line per tensor, for the report.
  /// Calibration runs that ended early (a collapse): their states up to then are used.
  std::vector<std::string> notes;
};

/// Writes DIR/buckrl_controller.h, buckrl_controller_f32.c and buckrl_controller_q15.c for the
/// policy of checkpoint `ckpt` (its embedded config is the MDP), the Q15 scales chosen from
/// the observations the C++ policy meets in closed loop on `calibration` scenarios. Throws
/// std::runtime_error or config::ConfigError naming the file.
ExportResult export_controller(const std::string& ckpt, const std::string& dir,
                               const std::vector<std::string>& calibration);

/// The scenarios export calibrates on by default: the paper's and the validation set.
std::vector<std::string> default_calibration();

}  // namespace buckrl::codegen
