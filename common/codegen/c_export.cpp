#include "codegen/c_export.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>

#include "codegen/c_template.hpp"
#include "config/run_config.hpp"
#include "control/pi.hpp"
#include "eval/runner.hpp"
#include "eval/scenario.hpp"
#include "rl/checkpoint.hpp"
#include "train/policy_io.hpp"

namespace buckrl::codegen {

namespace fs = std::filesystem;

namespace {

constexpr double kHeadroom = 1.25;  // recorded maximum x this fits the int16 range
constexpr double kInt16Max = 32767.0;
constexpr double kAccLimit = 2147483647.0;

DenseLayer read_layer(const rl::Vector& p, std::size_t& at, int in, int out) {
  DenseLayer l;
  l.in = in;
  l.out = out;
  l.w.resize(static_cast<std::size_t>(in) * out);
  for (int c = 0; c < in; ++c)  // column-major in the critic, row-major here
    for (int r = 0; r < out; ++r) l.w[static_cast<std::size_t>(r) * in + c] = p[at++];
  for (int r = 0; r < out; ++r) l.b.push_back(p[at++]);
  return l;
}

// y = W x + b in float, the sum before the bias as the critic's Eigen products do it.
void dense(const DenseLayer& l, const float* x, float* y, bool relu) {
  for (int i = 0; i < l.out; ++i) {
    float acc = 0.0f;
    for (int j = 0; j < l.in; ++j) acc += l.at(i, j) * x[j];
    acc += l.b[i];
    y[i] = relu ? std::max(acc, 0.0f) : acc;
  }
}

// The float forward pass, calling `seen(k, value)` for quantized activation k.
template <class F>
void forward(const CriticNet& net, const float* obs, std::vector<float>& q, F seen) {
  std::vector<float> x(obs, obs + net.layers[0].in), y;
  if (net.kind == rl::CriticKind::kPaper) {
    const DenseLayer &l0 = net.layers[0], &l1 = net.layers[1], &lq = net.layers[2];
    std::vector<float> h1(l0.out), hs(l1.out), z(l1.out);
    dense(l0, x.data(), h1.data(), true);
    for (float v : h1) seen(0, v);
    dense(l1, h1.data(), hs.data(), false);
    q.assign(net.action_path.size(), 0.0f);
    for (std::size_t a = 0; a < net.action_path.size(); ++a) {
      for (int i = 0; i < l1.out; ++i) {
        z[i] = std::max(hs[i] + net.action_path[a][i], 0.0f);
        seen(1, z[i]);
      }
      dense(lq, z.data(), &q[a], false);
    }
    return;
  }
  for (std::size_t k = 0; k < net.layers.size(); ++k) {
    const bool last = k + 1 == net.layers.size();
    y.assign(net.layers[k].out, 0.0f);
    dense(net.layers[k], x.data(), y.data(), !last);
    if (!last)
      for (float v : y) seen(static_cast<int>(k), v);
    x = y;
  }
  q = x;
}

int exponent_for(double max_abs) {
  if (!(max_abs > 0.0)) return 14;
  const int e = static_cast<int>(std::floor(std::log2(kInt16Max / (kHeadroom * max_abs))));
  return std::clamp(e, -16, 14);
}

// The accumulator exponent g and the layer's integers: w_q[i][j] = round(w 2^(g - e_j)) must fit
// int16, and sum_j |w_q| 32768 + |b_q| must stay below 2^31 for any int16 input.
QLayer quantize_layer(const DenseLayer& l, const std::vector<int>& in_exp, const char* what) {
  int g = INT_MAX;
  for (int j = 0; j < l.in; ++j) {
    double m = 0.0;
    for (int i = 0; i < l.out; ++i) m = std::max(m, std::fabs(static_cast<double>(l.at(i, j))));
    if (m > 0.0)
      g = std::min(g, in_exp[j] + static_cast<int>(std::floor(std::log2(kInt16Max / m))));
  }
  if (g == INT_MAX) g = *std::min_element(in_exp.begin(), in_exp.end()) + 14;
  for (; g > -64; --g) {
    QLayer q;
    q.in = l.in;
    q.out = l.out;
    q.acc_exp = g;
    bool ok = true;
    for (int i = 0; i < l.out && ok; ++i) {
      double bound = 0.0;
      for (int j = 0; j < l.in; ++j) {
        const double v = std::nearbyint(std::ldexp(l.at(i, j), g - in_exp[j]));
        if (std::fabs(v) > kInt16Max) ok = false;
        q.w.push_back(static_cast<std::int16_t>(std::clamp(v, -kInt16Max, kInt16Max)));
        bound += std::fabs(v) * 32768.0;
      }
      const double b = std::nearbyint(std::ldexp(static_cast<double>(l.b[i]), g));
      bound += std::fabs(b);
      if (bound >= kAccLimit / 2) ok = false;  // half: the action path adds at most as much
      q.b.push_back(static_cast<std::int32_t>(std::clamp(b, -kAccLimit, kAccLimit)));
    }
    if (ok) return q;
  }
  throw std::runtime_error(fmt::format("export: no Q15 format bounds the {} accumulators", what));
}

// The paper critic's first layer on int32 inputs, summed in 64 bits: each input column j
// has its weights' own exponent we_j (the most int16 allows), the inputs then take
// e_j = G - we_j with G the largest accumulator exponent that keeps every input within
// 2^30 at 1.25 x its recorded maximum. Sets `in_exp` to the e_j. With int16 inputs and one
// exponent per layer, a column's weights kept 8 bits where another's input needed range, and
// the argmax of close Q values followed the rounding.
QLayer quantize_wide_input(const DenseLayer& l, const std::vector<double>& obs_max,
                           std::vector<int>& in_exp) {
  std::vector<int> we(l.in);
  int g = INT_MAX;
  for (int j = 0; j < l.in; ++j) {
    double m = 0.0;
    for (int i = 0; i < l.out; ++i) m = std::max(m, std::fabs(static_cast<double>(l.at(i, j))));
    we[j] =
        m > 0.0 ? std::clamp(static_cast<int>(std::floor(std::log2(kInt16Max / m))), -16, 30) : 14;
    const double x = kHeadroom * obs_max[j];
    const int cap =
        x > 0.0
            ? std::clamp(static_cast<int>(std::floor(std::log2(std::ldexp(1.0, 30) / x))), -16, 30)
            : 30;
    g = std::min(g, we[j] + cap);
  }
  QLayer q;
  q.in = l.in;
  q.out = l.out;
  q.acc_exp = g;
  in_exp.resize(l.in);
  for (int j = 0; j < l.in; ++j) in_exp[j] = g - we[j];
  for (int i = 0; i < l.out; ++i) {
    double bound = 0.0;
    for (int j = 0; j < l.in; ++j) {
      const double v = std::nearbyint(std::ldexp(l.at(i, j), we[j]));
      q.w.push_back(static_cast<std::int16_t>(std::clamp(v, -kInt16Max, kInt16Max)));
      bound += std::fabs(v) * std::ldexp(1.0, 31);
    }
    const double b = std::nearbyint(std::ldexp(static_cast<double>(l.b[i]), g));
    if (bound + std::fabs(b) >= std::ldexp(1.0, 62))
      throw std::runtime_error("export: no format bounds the Q15 first-layer accumulator");
    q.b64.push_back(static_cast<std::int64_t>(b));
  }
  return q;
}

// The paper critic's output layer as int32 weights on int32 z (exponent `z_exp`), summed in
// 64 bits; its bias, common to every action, is left out of the argmax. Where every z > 0,
// Q(a) - Q(b) = W2 (ha_a - ha_b) is the same in every state, and a trained policy can have it
// at 6e-5 of Q: int16 weights flipped its sign (the argmax agreed on 11 % of the steps). The
// exponent is the largest with |w_q| <= 2^30 and sum |w_q| <= 2^31, so with |z| < 2^31 the
// sum stays below 2^62.
QLayer quantize_wide_output(const DenseLayer& l, int z_exp) {
  for (int e = 62; e > -64; --e) {
    QLayer q;
    q.in = l.in;
    q.out = l.out;
    q.acc_exp = z_exp + e;
    double sum = 0.0, most = 0.0;
    for (float w : l.w) {
      const double v = std::nearbyint(std::ldexp(static_cast<double>(w), e));
      sum += std::fabs(v);
      most = std::max(most, std::fabs(v));
      q.w32.push_back(static_cast<std::int32_t>(std::clamp(v, -kAccLimit, kAccLimit)));
    }
    q.b.assign(static_cast<std::size_t>(l.out), 0);
    if (most <= std::ldexp(1.0, 30) && sum <= std::ldexp(1.0, 31)) return q;
  }
  throw std::runtime_error("export: no format bounds the Q15 output accumulator");
}

// A C float literal that reads back as the same float: 9 significant digits, and a decimal
// point or exponent so that "1" becomes "1.0f", not the invalid "1f".
std::string f(double v) {
  std::string s = fmt::format("{:.9g}", v);
  if (s.find_first_of(".en") == std::string::npos) s += ".0";
  return s + "f";
}

std::string floats(const std::vector<float>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + f(static_cast<double>(v[i]));
  return s.empty() ? "0.0f" : s;
}
template <class T>
std::string ints(const std::vector<T>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i)
    s += fmt::format("{}{}", i == 0 ? "" : (i % 12 == 0 ? ",\n    " : ", "),
                     static_cast<long long>(v[i]));
  return s.empty() ? "0" : s;
}

std::string rows(const DenseLayer& l) {
  std::string s;
  for (int i = 0; i < l.out; ++i)
    s += fmt::format("    {{{}}},\n", floats({l.w.begin() + static_cast<long>(i) * l.in,
                                              l.w.begin() + static_cast<long>(i + 1) * l.in}));
  return s;
}
std::string qrows(const QLayer& l) {
  std::string s;
  const auto row = [&](const auto& w, int i) {
    using T = typename std::decay_t<decltype(w)>::value_type;
    return ints(std::vector<T>(w.begin() + static_cast<long>(i) * l.in,
                               w.begin() + static_cast<long>(i + 1) * l.in));
  };
  for (int i = 0; i < l.out; ++i)
    s += fmt::format("    {{{}}},\n", l.w32.empty() ? row(l.w, i) : row(l.w32, i));
  return s;
}

std::string critic_f32(const CriticNet& net) {
  std::string s;
  auto layer = [&](const DenseLayer& l, int k) {
    s += fmt::format("static const float kW{}[{}][{}] = {{\n{}}};\n", k, l.out, l.in, rows(l));
    s += fmt::format("static const float kB{}[{}] = {{{}}};\n", k, l.out, floats(l.b));
  };
  s += "static void dense(const float *w, const float *b, int32_t in, int32_t out, const float "
       "*x,\n                  float *y, int relu) {\n"
       "  int32_t i, j;\n  for (i = 0; i < out; ++i) {\n    float acc = 0.0f;\n"
       "    for (j = 0; j < in; ++j) acc += w[i * in + j] * x[j];\n    acc += b[i];\n"
       "    y[i] = relu && acc < 0.0f ? 0.0f : acc;\n  }\n}\n\n";
  if (net.kind == rl::CriticKind::kPaper) {
    const int m = net.layers[0].out, n = net.layers[1].out;
    layer(net.layers[0], 0);
    layer(net.layers[1], 1);
    s += fmt::format(
        "/* The action path Wa a + ba, one row per action. */\n"
        "static const float kHa[NUM_ACTIONS][{}] = {{\n",
        n);
    for (const auto& h : net.action_path) s += fmt::format("    {{{}}},\n", floats(h));
    s += "};\n";
    layer(net.layers[2], 2);
    s += fmt::format(
        "\nstatic int32_t critic_argmax(const float *obs) {{\n"
        "  float h1[{0}], hs[{1}], z[{1}], q, best_q = 0.0f;\n  int32_t a, i, best = 0;\n"
        "  dense(&kW0[0][0], kB0, NUM_OBS, {0}, obs, h1, 1);\n"
        "  dense(&kW1[0][0], kB1, {0}, {1}, h1, hs, 0);\n"
        "  for (a = 0; a < NUM_ACTIONS; ++a) {{\n"
        "    for (i = 0; i < {1}; ++i) z[i] = hs[i] + kHa[a][i] > 0.0f ? hs[i] + kHa[a][i] : "
        "0.0f;\n"
        "    dense(&kW2[0][0], kB2, {1}, 1, z, &q, 0);\n"
        "    if (a == 0 || q > best_q) {{\n      best = a;\n      best_q = q;\n    }}\n  }}\n"
        "  return best;\n}}\n",
        m, n);
    return s;
  }
  int widest = 0;
  for (std::size_t k = 0; k < net.layers.size(); ++k) {
    layer(net.layers[k], static_cast<int>(k));
    widest = std::max(widest, net.layers[k].out);
  }
  s += fmt::format(
      "\nstatic int32_t critic_argmax(const float *obs) {{\n"
      "  float x[{0}], y[{0}];\n  int32_t i, a, best = 0;\n"
      "  for (i = 0; i < NUM_OBS; ++i) x[i] = obs[i];\n",
      std::max(widest, static_cast<int>(net.layers[0].in)));
  for (std::size_t k = 0; k < net.layers.size(); ++k) {
    const auto& l = net.layers[k];
    s += fmt::format("  dense(&kW{0}[0][0], kB{0}, {1}, {2}, x, y, {3});\n", k, l.in, l.out,
                     k + 1 < net.layers.size() ? 1 : 0);
    s += fmt::format("  for (i = 0; i < {}; ++i) x[i] = y[i];\n", l.out);
  }
  s +=
      "  for (a = 1; a < NUM_ACTIONS; ++a)\n    if (x[a] > x[best]) best = a;\n  return best;\n}\n";
  return s;
}

// The C helpers of the Q15 critics: int16 inputs and layers (kQ15Int16), and the paper
// critic's first layer on int32 inputs into 64-bit sums (kQ15Wide).
constexpr const char* kQ15Int16 =
    "static int16_t quantize(float x, float scale) {\n  float v = x * scale;\n"
    "  if (v > 32767.0f) v = 32767.0f;\n  if (v < -32768.0f) v = -32768.0f;\n"
    "  return (int16_t)(v >= 0.0f ? v + 0.5f : v - 0.5f);\n}\n\n"
    "/* relu, then from the accumulator's exponent down by `shift` bits (rounded) to int16. */\n"
    "static int16_t requantize(int32_t acc, int32_t shift) {\n  if (acc <= 0) return 0;\n"
    "  if (shift > 0) acc = (acc >> shift) + ((acc >> (shift - 1)) & 1);\n"
    "  else if (shift < 0) acc = acc > (32767 >> -shift) ? 32767 : acc * (1 << -shift);\n"
    "  return (int16_t)(acc > 32767 ? 32767 : acc);\n}\n\n";
constexpr const char* kQ15Dense =
    "static void dense(const int16_t *w, const int32_t *b, int32_t in, int32_t out, const "
    "int16_t *x,\n                  int32_t *acc) {\n  int32_t i, j;\n"
    "  for (i = 0; i < out; ++i) {\n    int32_t sum = b[i];\n"
    "    for (j = 0; j < in; ++j) sum += (int32_t)w[i * in + j] * (int32_t)x[j];\n"
    "    acc[i] = sum;\n  }\n}\n\n";
constexpr const char* kQ15Wide =
    "static int32_t quantize_wide(float x, float scale) {\n  float v = x * scale;\n"
    "  if (v > 1073741824.0f) v = 1073741824.0f;\n  if (v < -1073741824.0f) v = "
    "-1073741824.0f;\n  return (int32_t)(v >= 0.0f ? v + 0.5f : v - 0.5f);\n}\n\n"
    "/* relu, then down by `shift` > 0 bits (rounded) to int16. */\n"
    "static int16_t requantize_wide(int64_t acc, int32_t shift) {\n  if (acc <= 0) return 0;\n"
    "  acc = (acc >> shift) + ((acc >> (shift - 1)) & 1);\n"
    "  return (int16_t)(acc > 32767 ? 32767 : acc);\n}\n\n"
    "static void dense_wide(const int16_t *w, const int64_t *b, int32_t in, int32_t out,\n"
    "                       const int32_t *x, int64_t *acc) {\n  int32_t i, j;\n"
    "  for (i = 0; i < out; ++i) {\n    int64_t sum = b[i];\n"
    "    for (j = 0; j < in; ++j) sum += (int64_t)w[i * in + j] * x[j];\n"
    "    acc[i] = sum;\n  }\n}\n\n";

std::string q15_layer(const QLayer& l, int k) {
  std::string s = fmt::format("/* layer {}: accumulator exponent {} */\n", k, l.acc_exp);
  s += fmt::format("static const int16_t kW{}[{}][{}] = {{\n{}}};\n", k, l.out, l.in, qrows(l));
  if (l.b64.empty())
    s += fmt::format("static const int32_t kB{}[{}] = {{{}}};\n", k, l.out, ints(l.b));
  else
    s += fmt::format("static const int64_t kB{}[{}] = {{{}}};\n", k, l.out, ints(l.b64));
  return s;
}

std::string q15_input_scales(const Q15Net& q, const char* what) {
  std::vector<float> scales;
  for (int e : q.input_exp) scales.push_back(static_cast<float>(std::ldexp(1.0, e)));
  return fmt::format(
      "/* Q15: value = integer / 2^exponent per tensor. Inputs are scaled by 2^exp per feature\n"
      " * and saturated, {}. */\nstatic const float kInScale[NUM_OBS] = {{{}}};\n\n",
      what, floats(scales));
}

// The paper critic: int32 inputs into a 64-bit first layer (quantize_wide_input), int16 h1
// and hidden weights, int32 z and output weights into a 64-bit sum.
std::string critic_q15_paper(const CriticNet& net, const Q15Net& q) {
  const int m = net.layers[0].out, n = net.layers[1].out;
  std::string s = q15_input_scales(q, "as int32") + kQ15Wide + kQ15Dense;
  s += q15_layer(q.layers[0], 0) + q15_layer(q.layers[1], 1);
  s += fmt::format(
      "/* The action path Wa a + ba per action, at layer 1's exponent. */\n"
      "static const int32_t kHa[NUM_ACTIONS][{}] = {{\n",
      n);
  for (const auto& h : q.action_path) s += fmt::format("    {{{}}},\n", ints(h));
  s += "};\n";
  s += fmt::format(
      "/* output layer: int32 weights on int32 z, 64-bit accumulator at 2^{} (the bias, common "
      "to\n * every action, is left out of the argmax) */\n"
      "static const int32_t kW2[1][{}] = {{\n{}}};\n",
      q.layers[2].acc_exp, n, qrows(q.layers[2]));
  s += fmt::format(
      "\nstatic int32_t critic_argmax(const float *obs) {{\n"
      "  int32_t x[NUM_OBS], hs[{1}], z;\n  int16_t h1[{0}];\n"
      "  int64_t acc1[{0}], qa, best_q = 0;\n  int32_t a, i, best = 0;\n"
      "  for (i = 0; i < NUM_OBS; ++i) x[i] = quantize_wide(obs[i], kInScale[i]);\n"
      "  dense_wide(&kW0[0][0], kB0, NUM_OBS, {0}, x, acc1);\n"
      "  for (i = 0; i < {0}; ++i) h1[i] = requantize_wide(acc1[i], {2});\n"
      "  dense(&kW1[0][0], kB1, {0}, {1}, h1, hs);\n"
      "  for (a = 0; a < NUM_ACTIONS; ++a) {{\n"
      "    for (qa = 0, i = 0; i < {1}; ++i) {{\n      z = hs[i] + kHa[a][i];\n"
      "      if (z > 0) qa += (int64_t)kW2[0][i] * z;\n    }}\n"
      "    if (a == 0 || qa > best_q) {{\n      best = a;\n      best_q = qa;\n    }}\n  }}\n"
      "  return best;\n}}\n",
      m, n, q.layers[0].acc_exp - q.act_exp[0]);
  return s;
}

std::string critic_q15(const CriticNet& net, const Q15Net& q) {
  if (net.kind == rl::CriticKind::kPaper) return critic_q15_paper(net, q);
  std::string s = q15_input_scales(q, "as int16") + kQ15Int16 + kQ15Dense;
  int widest = static_cast<int>(net.layers[0].in);
  for (std::size_t k = 0; k < q.layers.size(); ++k) {
    s += q15_layer(q.layers[k], static_cast<int>(k));
    widest = std::max(widest, q.layers[k].out);
  }
  s += fmt::format(
      "\nstatic int32_t critic_argmax(const float *obs) {{\n"
      "  int16_t x[{0}];\n  int32_t acc[{0}];\n  int32_t i, a, best = 0;\n"
      "  for (i = 0; i < NUM_OBS; ++i) x[i] = quantize(obs[i], kInScale[i]);\n",
      widest);
  for (std::size_t k = 0; k < q.layers.size(); ++k) {
    const auto& l = q.layers[k];
    s += fmt::format("  dense(&kW{0}[0][0], kB{0}, {1}, {2}, x, acc);\n", k, l.in, l.out);
    if (k + 1 < q.layers.size())
      s += fmt::format("  for (i = 0; i < {}; ++i) x[i] = requantize(acc[i], {});\n", l.out,
                       l.acc_exp - q.act_exp[k]);
  }
  s += "  for (a = 1; a < NUM_ACTIONS; ++a)\n    if (acc[a] > acc[best]) best = a;\n"
       "  return best;\n}\n";
  return s;
}

std::string fill(std::string text, const std::map<std::string, std::string>& values) {
  for (const auto& [k, v] : values) {
    const std::string key = "@" + k + "@";
    for (auto at = text.find(key); at != std::string::npos; at = text.find(key, at + v.size()))
      text.replace(at, key.size(), v);
  }
  if (auto at = text.find('@'); at != std::string::npos)
    throw std::logic_error("export: unfilled placeholder at " + text.substr(at, 24));
  return text;
}

// Runs the C++ policy on `scenarios` and keeps every observation it decided on.
class Recorder final : public control::Controller {
 public:
  explicit Recorder(rl::DqnPolicy& p, std::vector<std::vector<float>>& out) : p_(p), out_(out) {}
  void reset() override { p_.reset(); }
  double update(const control::Measurement& m) override {
    const std::uint64_t before = p_.agent_steps();
    const double d = p_.update(m);
    if (p_.agent_steps() != before) {
      const auto& o = p_.last_observation();
      out_.emplace_back(o.data(), o.data() + o.size());
    }
    return d;
  }
  std::string name() const override { return p_.name(); }

 private:
  rl::DqnPolicy& p_;
  std::vector<std::vector<float>>& out_;
};

std::uint64_t pipeline_divisions(const config::RunConfig& c) {
  std::uint64_t d = 1 + c.observation.features.size();  // dvo/dt, and one scaling per feature
  if (c.actions.mode == rl::ActionConfig::Mode::kCarrier) d += 1;      // (m - xi) / zeta
  if (c.actions.signal == rl::ActionConfig::Signal::kCascade) d += 1;  // load-current estimate
  if (c.actions.signal == rl::ActionConfig::Signal::kFeedback) d += 3;
  return d;
}

std::uint64_t pipeline_ops(const config::RunConfig& c) {
  // Counted from the template: subtractions, products, compares and clamps outside divisions.
  std::uint64_t ops = 12 + 4 * c.observation.features.size() + 6;
  if (c.actions.signal == rl::ActionConfig::Signal::kCascade) ops += 2 * 14 + 24;
  if (c.actions.signal == rl::ActionConfig::Signal::kFeedback) ops += 16;
  return ops;
}

}  // namespace

CriticNet critic_net(const rl::Critic& critic, const Eigen::MatrixXf& action_features) {
  const rl::Architecture& a = critic.arch();
  const rl::Vector& p = critic.params();
  CriticNet net;
  net.kind = a.kind;
  std::size_t at = 0;
  if (a.kind == rl::CriticKind::kPaper) {
    const int m = a.hidden[0], n = a.hidden[1];
    net.layers.push_back(read_layer(p, at, a.obs_dim, m));
    net.layers.push_back(read_layer(p, at, m, n));
    const DenseLayer act = read_layer(p, at, a.action_dim, n);
    net.layers.push_back(read_layer(p, at, n, 1));
    for (int k = 0; k < a.num_actions; ++k) {
      std::vector<float> h(n);
      dense(act, action_features.row(k).eval().data(), h.data(), false);
      net.action_path.push_back(h);
    }
  } else {
    int in = a.obs_dim;
    for (int h : a.hidden) {
      net.layers.push_back(read_layer(p, at, in, h));
      in = h;
    }
    net.layers.push_back(read_layer(p, at, in, a.num_actions));
  }
  if (at != static_cast<std::size_t>(p.size()))
    throw std::logic_error(fmt::format("export: read {} of {} parameters", at, p.size()));
  return net;
}

Ranges record_ranges(const CriticNet& net, const std::vector<std::vector<float>>& obs) {
  Ranges r;
  r.obs_max.assign(net.layers[0].in, 0.0);
  r.act_max.assign(net.kind == rl::CriticKind::kPaper ? 2 : net.layers.size() - 1, 0.0);
  std::vector<float> q;
  for (const auto& o : obs) {
    for (std::size_t j = 0; j < r.obs_max.size(); ++j)
      r.obs_max[j] = std::max(r.obs_max[j], std::fabs(static_cast<double>(o[j])));
    forward(net, o.data(), q,
            [&](int k, float v) { r.act_max[k] = std::max(r.act_max[k], std::fabs(double(v))); });
    ++r.samples;
  }
  return r;
}

Q15Net quantize(const CriticNet& net, const Ranges& r) {
  Q15Net q;
  for (double m : r.obs_max) q.input_exp.push_back(exponent_for(m));
  for (double m : r.act_max) q.act_exp.push_back(exponent_for(m));
  std::vector<int> in = q.input_exp;
  if (net.kind == rl::CriticKind::kPaper) {
    q.layers.push_back(quantize_wide_input(net.layers[0], r.obs_max, q.input_exp));
    q.act_exp[0] = std::min(q.act_exp[0], q.layers[0].acc_exp - 1);  // a shift of >= 1
    q.layers.push_back(quantize_layer(
        net.layers[1], std::vector<int>(net.layers[1].in, q.act_exp[0]), "state FC(N)"));
    const int s = q.layers[1].acc_exp;
    for (const auto& h : net.action_path) {
      std::vector<std::int32_t> v;
      for (float x : h) {
        const double y = std::nearbyint(std::ldexp(static_cast<double>(x), s));
        if (std::fabs(y) >= kAccLimit / 2)
          throw std::runtime_error("export: the action path does not fit its Q15 accumulator");
        v.push_back(static_cast<std::int32_t>(y));
      }
      q.action_path.push_back(v);
    }
    // z = relu(hs + ha) stays int32 at hs's exponent and the output layer accumulates in 64
    // bits (one SMLAL per MAC on a Cortex-M4): the actions' Q values can differ by less than
    // an int16 step of z (1/500 of its range in trained runs), and int16 z lost the argmax.
    // The output bias is common to every action, so the argmax leaves it out.
    q.act_exp[1] = s;
    q.layers.push_back(quantize_wide_output(net.layers[2], s));
    return q;
  }
  for (std::size_t k = 0; k < net.layers.size(); ++k) {
    q.layers.push_back(quantize_layer(net.layers[k], in, "dense"));
    if (k + 1 < net.layers.size()) {
      q.act_exp[k] = std::min(q.act_exp[k], q.layers[k].acc_exp);
      in.assign(net.layers[k + 1].in, q.act_exp[k]);
    }
  }
  return q;
}

std::vector<std::string> default_calibration() {
  return {"paper-500w",    "paper-900w", "paper-startup", "val-mixed-a", "val-mixed-b",
          "val-startup-c", "val-step-d", "val-step-e",    "val-step-f"};
}

namespace {

// Runs `policy` in closed loop on the calibration scenarios and records every observation it
// meets: the Q15 scales come from these.
std::vector<std::vector<float>> calibrate(rl::DqnPolicy& policy,
                                          const std::vector<std::string>& calibration,
                                          ExportResult& out) {
  std::vector<std::vector<float>> obs;
  sim::SimulatorOptions opt;
  for (const auto& name : calibration) {
    Recorder rec(policy, obs);
    const eval::RunResult r = eval::run_scenario(eval::load_scenario(name), rec, opt);
    if (r.status != eval::RunStatus::kOk)
      out.notes.push_back(fmt::format("calibration on {} ended early ({}): {}", name,
                                      eval::to_string(r.status), r.message));
  }
  if (obs.empty()) throw std::runtime_error("export: the calibration recorded no state");
  return obs;
}

// The template's values: the observation, the action table and the law of config `c`.
std::map<std::string, std::string> template_values(const config::RunConfig& c,
                                                   const rl::ActionSpace& actions,
                                                   const std::string& banner) {
  const rl::ActionConfig& ac = c.actions;
  const rl::ObservationConfig& oc = c.observation;
  const bool carrier = ac.mode == rl::ActionConfig::Mode::kCarrier;
  // The action features are the config's (xi, zeta) pairs as floats, in the modulator's order.
  std::vector<float> xi, zeta, duties;
  for (int a = 0; a < actions.size(); ++a) {
    duties.push_back(static_cast<float>(actions.duty(a)));
    xi.push_back(carrier ? actions.features()(a, 0) : 0.0f);
    zeta.push_back(carrier ? actions.features()(a, 1) : 1.0f);
  }
  std::string feature_list;
  for (std::size_t i = 0; i < oc.features.size(); ++i)
    feature_list += fmt::format("{}{}", i ? ", " : "", static_cast<int>(oc.features[i]));
  const int signal = !carrier                                           ? 0
                     : ac.signal == rl::ActionConfig::Signal::kCascade  ? 2
                     : ac.signal == rl::ActionConfig::Signal::kFeedback ? 1
                                                                        : 0;
  const double agent_dt_s = c.env.periods_per_step * c.plant.period_s();
  control::PiConfig law = ac.cascade;  // the MDP runs the law once per agent step
  law.sample_period_s = agent_dt_s;
  return {{"BANNER", banner},
          {"FREQUENCY_HZ", fmt::format("{:g}", c.plant.switching_frequency_hz)},
          {"NUM_OBS", std::to_string(oc.features.size())},
          {"NUM_ACTIONS", std::to_string(actions.size())},
          {"PERIODS_PER_STEP", std::to_string(c.env.periods_per_step)},
          {"SIGNAL", std::to_string(signal)},
          {"CARRIER", carrier ? "1" : "0"},
          {"LAW_AT_STARTUP", ac.law_at_startup ? "1" : "0"},
          {"TOWARD_VREF", ac.override_toward_vref ? "1" : "0"},
          {"ONCE_PER_EXCURSION", ac.override_once_per_excursion ? "1" : "0"},
          // The field only where the rule is on: other exports keep their size to the byte.
          {"EXCURSION_STATE", ac.override_once_per_excursion
                                  ? "  int32_t handed_back;      /* cascade: the law has run in "
                                    "this excursion */\n"
                                  : ""},
          {"AGENT_DT_S", f(agent_dt_s)},
          {"VREF_V", f(oc.vref_v)},
          {"FEATURES", feature_list},
          {"VO_SCALE_V", f(oc.vo_scale_v)},
          {"E_SCALE_V", f(oc.e_scale_v)},
          {"E_CLIP", f(oc.e_clip)},
          {"DVDT_SCALE", f(oc.dvdt_scale_v_per_s)},
          {"IL_SCALE_A", f(oc.il_scale_a)},
          {"E_INT_SCALE", f(oc.e_int_scale_v_s)},
          {"XI", floats(xi)},
          {"ZETA", floats(zeta)},
          {"DUTIES", floats(duties)},
          {"MODULATION", f(ac.modulation)},
          {"CURRENT_LIMIT_A", f(ac.current_limit_a)},
          {"KP", f(ac.kp_per_v)},
          {"KD", f(ac.kd_s_per_v)},
          {"KI", f(ac.ki_per_v_s)},
          {"INTEGRAL_BAND_V", f(ac.integral_band_v)},
          {"INTEGRAL_LIMIT", f(ac.integral_limit)},
          {"KVP", f(ac.cascade.kvp)},
          {"KVI", f(ac.cascade.kvi)},
          {"KCP", f(ac.cascade.kcp)},
          {"KCI", f(ac.cascade.kci)},
          {"CURRENT_MAX_A", f(ac.cascade.current_max_a)},
          {"CURRENT_MIN_A", f(ac.cascade.current_min_a)},
          {"SOFT_START_GAIN", f(control::soft_start_step(law))},
          {"SOFT_START_SNAP_V", f(control::kSoftStartSnapV)},
          {"LAW_BAND_V", f(ac.law_band_v)},
          {"LAW_SETTLE_S", f(ac.law_settle_s)},
          {"CAPACITANCE_F", f(ac.cascade_capacitance_f)}};
}

// The header and both variants' sources into `dir`, their paths into out.files.
void write_sources(const std::string& dir, std::map<std::string, std::string> v,
                   const CriticNet& net, ExportResult& out) {
  fs::create_directories(dir);
  auto write = [&](const std::string& name, const std::string& text) {
    const fs::path p = fs::path(dir) / name;
    std::ofstream o(p);
    o << text;
    if (!o) throw std::runtime_error("export: cannot write " + p.string());
    out.files.push_back(p.string());
  };
  write("buckrl_controller.h", fill(kHeaderTemplate, v));
  v["VARIANT"] = "f32";
  v["CRITIC"] = critic_f32(net);
  write("buckrl_controller_f32.c", fill(kSourceTemplate, v));
  v["VARIANT"] = "q15";
  v["CRITIC"] = critic_q15(net, out.q15_net);
  write("buckrl_controller_q15.c", fill(kSourceTemplate, v));
}

// Resources per agent step, counted from what was written, and a Cortex-M4F cycle model.
void count_resources(const config::RunConfig& c, const CriticNet& net, std::uint64_t num_actions,
                     ExportResult& out) {
  const std::uint64_t num_features = c.observation.features.size();
  std::uint64_t macs = 0, weights = 0, biases = 0, widest = 0;
  for (const auto& l : net.layers) {
    const std::uint64_t times =
        net.kind == rl::CriticKind::kPaper && &l == &net.layers.back() ? num_actions : 1;
    macs += times * static_cast<std::uint64_t>(l.in) * l.out;
    weights += static_cast<std::uint64_t>(l.in) * l.out;
    biases += l.out;
    widest = std::max<std::uint64_t>(widest, l.out);
  }
  const std::uint64_t path =
      net.action_path.size() * (net.action_path.empty() ? 0 : net.action_path[0].size());
  const std::uint64_t tables = 8 + 3 * num_actions + num_features;  // features, xi, zeta, duties
  const std::uint64_t relus = net.kind == rl::CriticKind::kPaper
                                  ? net.layers[0].out + path
                                  : macs / std::max<std::uint64_t>(1, widest);
  const std::uint64_t divisions = pipeline_divisions(c), ops = pipeline_ops(c);
  // buckrl_state: 17 four-byte fields, handed_back with one override per excursion, and two
  // buckrl_pi of 8 (a test holds this to the compiled sizeof).
  const std::size_t state_bytes =
      4 * (17 + (c.actions.override_once_per_excursion ? 1 : 0) + 2 * 8);
  out.f32 = {"f32",
             4 * (weights + biases + path + tables),
             state_bytes,
             4 * (num_features + 3 * widest),
             macs,
             divisions,
             ops + relus + num_actions,
             0.0};
  // The paper critic's output weights are int32 (quantize_wide_output), its first layer's
  // bias int64, its inputs int32 and first sums int64 (quantize_wide_input).
  const bool paper = net.kind == rl::CriticKind::kPaper;
  const std::uint64_t wide = paper ? net.layers.back().in : 0;
  const std::uint64_t first = paper ? net.layers.front().out : 0;
  out.q15 = {"q15",
             2 * weights + 2 * wide + 4 * first + 4 * (biases + path) + 4 * (tables + num_features),
             state_bytes,
             4 * num_features + 2 * (num_features + widest) + 4 * 2 * widest +
                 (paper ? 2 * num_features + 4 * first : 0),
             macs,
             divisions,
             ops + relus + num_actions + 2 * num_features,
             0.0};
  // Cortex-M4F model: VDIV.F32 14 cycles; a float MAC in a loop about 4 (two loads, VMLA), a
  // Q15 MAC about 3 (two LDRSH, SMLABB); other ops 2; 80 cycles of call and loop overhead.
  out.f32.cycles_m4 = 4.0 * macs + 14.0 * divisions + 2.0 * out.f32.other_ops + 80.0;
  out.q15.cycles_m4 = 3.0 * macs + 14.0 * divisions + 2.0 * out.q15.other_ops + 80.0;
}

// The Q15 formats in words, for EXPORT.md.
std::string describe_formats(const rl::ObservationConfig& oc, const CriticNet& net,
                             const ExportResult& out) {
  const auto& qn = out.q15_net;
  std::string s = fmt::format("input ({} per feature, value = integer / 2^exp): ",
                              net.kind == rl::CriticKind::kPaper ? "int32" : "int16");
  for (std::size_t j = 0; j < oc.features.size(); ++j)
    s += fmt::format("{}{} 2^{} (max |x| {:.3g})", j ? ", " : "", rl::to_string(oc.features[j]),
                     qn.input_exp[j], out.ranges.obs_max[j]);
  s += "\n";
  for (std::size_t k = 0; k < qn.layers.size(); ++k)
    s += fmt::format("layer {} ({} -> {}): {} at 2^{}\n", k, qn.layers[k].in, qn.layers[k].out,
                     !qn.layers[k].b64.empty()
                         ? "int16 weights (one exponent per input), 64-bit accumulator"
                     : qn.layers[k].w32.empty() ? "int16 weights, int32 accumulator"
                                                : "int32 weights, 64-bit accumulator",
                     qn.layers[k].acc_exp);
  for (std::size_t k = 0; k < qn.act_exp.size(); ++k)
    s += fmt::format("activation {}: {} at 2^{} (recorded max {:.3g})\n", k,
                     net.kind == rl::CriticKind::kPaper && k == 1
                         ? "int32 (z = relu(hs + ha), into a 64-bit "
                           "output accumulator)"
                         : "int16",
                     qn.act_exp[k], out.ranges.act_max[k]);
  return s;
}

}  // namespace

ExportResult export_controller(const std::string& ckpt, const std::string& dir,
                               const std::vector<std::string>& calibration) {
  const config::RunConfig c = train::checkpoint_config(ckpt);
  if (c.actions.toc_action)
    throw std::runtime_error(
        "export: actions.toc_action (the action that hands an excursion to toc) has no C "
        "implementation yet; export a policy trained without it");
  auto policy = train::load_policy(ckpt);
  const rl::ActionSpace& actions = policy->actions();
  const CriticNet net = critic_net(policy->critic(), actions.features());
  ExportResult out;
  const std::vector<std::vector<float>> obs = calibrate(*policy, calibration, out);
  out.ranges = record_ranges(net, obs);
  out.q15_net = quantize(net, out.ranges);
  const rl::CheckpointMeta meta = rl::read_checkpoint_meta(ckpt);
  out.updates = meta.updates;
  const std::string banner = fmt::format(
      "Generated by buckrl export from {} ({} updates, MDP fingerprint {:016x}); do not edit",
      fs::path(ckpt).filename().string(), meta.updates, config::mdp_fingerprint(c));
  write_sources(dir, template_values(c, actions, banner), net, out);
  count_resources(c, net, static_cast<std::uint64_t>(actions.size()), out);
  out.formats = describe_formats(c.observation, net, out);
  return out;
}

}  // namespace buckrl::codegen
