// Transport benchmark with real processes: a forked publisher streams pre-built transition
// batches (or weights) over Cyclone DDS on loopback; this process ingests them exactly as the
// learner does (validate, insert into a 1e6 prioritized replay) and reports the rate. Also the
// weights broadcast latency (write -> take, same host clock). Prints figures and ratios against
// the 500 k transitions/s target, with DDS Security off and then on (a keystore made
// for the run), and the ratios of the two.
#include <fmt/format.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <random>
#include <thread>
#include <vector>

#include "buckrl.h"
#include "rl/critic.hpp"
#include "rl/nstep.hpp"
#include "rl/replay.hpp"
#include "security/security.hpp"
#include "transport/topics.hpp"
#include "wire/wire.hpp"

using namespace buckrl;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

constexpr int kDim = 6, kActions = 18;

/// Security off (domain 0), or on with a fresh keystore (its own domain, since Cyclone wants one
/// security setting per domain within a process).
struct Mode {
  std::uint32_t domain = 0;
  std::string keystore;
} g_mode;

transport::NetworkConfig net(const char* role) {
  transport::NetworkConfig n;
  n.security_dir = g_mode.keystore;
  n.security_role = role;
  return n;
}
constexpr std::uint64_t kMdp = 0x6275636b726cULL;  // any fingerprint, the same on both ends

void publisher(const std::string& run, int batch, double seconds) {
  transport::Participant pp(g_mode.domain, net("actor"), "bench-publisher");
  transport::Topic<buckrl_msg_TransitionBatch> t(pp);
  auto w = transport::make_writer(pp, t, run);
  wire::BatchBuilder b(kDim, batch);
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-1, 1);
  std::vector<float> o(kDim), x(kDim);
  sim::PlantDraw d;
  const auto plant = b.add_plant(d);
  for (int i = 0; i < batch; ++i) {
    for (int k = 0; k < kDim; ++k) o[k] = u(rng), x[k] = u(rng);
    b.add({o, i % kActions, u(rng), 0.9f, x}, 0.5f, false, false, plant);
  }
  buckrl_msg_TransitionBatch m{};
  // Wait for the reader, then stream.
  while (w.matched_readers() == 0) std::this_thread::sleep_for(10ms);
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  std::uint64_t seq = 0;
  while (Clock::now() < end) {
    b.view(m, 0, 1, run, kMdp, seq++, 1);
    // A write that timed out leaves a sequence gap: the reader counts it as dropped.
    if (!w.write(m).ok()) continue;
  }
}

double ingest(int batch, double seconds, std::uint64_t& dropped_out) {
  const std::string run = fmt::format("bench-{}", ::getpid());
  const pid_t child = fork();
  if (child == 0) {
    publisher(run, batch, seconds);
    _exit(0);
  }
  transport::Participant pp(g_mode.domain, net("learner"), "bench-learner");
  transport::Topic<buckrl_msg_TransitionBatch> t(pp);
  auto r = transport::make_reader(pp, t, run);
  rl::ReplayConfig rc;
  rc.capacity = 1'000'000;
  rl::PrioritizedReplay replay(rc, kDim, 1);
  std::uint64_t n = 0, next_seq = 0, dropped = 0;
  Clock::time_point first{};
  Clock::time_point last{};
  int status = 0;
  while (waitpid(child, &status, WNOHANG) == 0 || r->wait(50ms)) {
    r->wait(50ms);
    r->take(64, [&](const buckrl_msg_TransitionBatch& b, const transport::SampleMeta& m) {
      if (!m.valid || !wire::validate_batch(b, run, kMdp, kDim, kActions).ok()) return;
      if (n == 0) first = Clock::now();
      if (b.seq > next_seq) dropped += b.seq - next_seq;
      next_seq = b.seq + 1;
      n += wire::insert_batch(
          b, [&](const rl::TransitionView& t, double p) { return replay.insert(t, p); });
      last = Clock::now();
    });
  }
  dropped_out = dropped;
  const double dt = std::chrono::duration<double>(last - first).count();
  return dt > 0 ? n / dt : 0.0;
}

/// Median weights latency (us), 0 if nothing arrived.
double weights_latency() {
  const std::string run = fmt::format("benchw-{}", ::getpid());
  const pid_t child = fork();
  rl::Architecture arch{rl::CriticKind::kMlp, kDim, kActions, 1, {64, 64}};
  if (child == 0) {
    transport::Participant pp(g_mode.domain, net("learner"), "bench-weights-publisher");
    transport::Topic<buckrl_msg_Weights> t(pp);
    auto w = transport::make_writer(pp, t, run);
    rl::Dqn dqn(rl::DqnConfig{}, rl::make_critic(arch, rl::Matrix::Zero(kActions, 1), 1));
    wire::WeightsView v;
    buckrl_msg_Weights m{};
    while (w.matched_readers() == 0) std::this_thread::sleep_for(10ms);
    std::this_thread::sleep_for(200ms);
    for (int k = 1; k <= 200; ++k) {
      v.view(dqn, run, kMdp, wire::process_start_ns(), k, m);
      if (!w.write(m).ok()) std::fprintf(stderr, "weights version %d not sent\n", k);
      std::this_thread::sleep_for(5ms);
    }
    std::this_thread::sleep_for(500ms);
    _exit(0);
  }
  transport::Participant pp(g_mode.domain, net("actor"), "bench-weights-reader");
  transport::Topic<buckrl_msg_Weights> t(pp);
  auto r = transport::make_reader(pp, t, run);
  std::vector<double> lat;
  int status = 0;
  std::size_t bytes = 0;
  while (waitpid(child, &status, WNOHANG) == 0) {
    r->wait(20ms);
    r->take(4, [&](const buckrl_msg_Weights& w, const transport::SampleMeta& m) {
      if (!m.valid) return;
      const std::int64_t now_ns = dds_time();
      lat.push_back((now_ns - m.source_timestamp_ns) * 1e-3);
      bytes = 8 * w.online._length;
    });
  }
  std::sort(lat.begin(), lat.end());
  if (lat.empty()) {
    fmt::print("weights broadcast: nothing received\n");
    return 0.0;
  }
  fmt::print(
      "weights broadcast ({} KB, MLP 64-64 online + target): median {:.0f} us, p90 {:.0f} us over "
      "{} versions\n",
      bytes / 1024, lat[lat.size() / 2], lat[lat.size() * 9 / 10], lat.size());
  return lat[lat.size() / 2];
}

struct Figures {
  double ingest_256 = 0.0, weights_median_us = 0.0;
};

Figures run_all() {
  Figures f;
  for (int batch : {64, 256, 1024}) {
    std::uint64_t dropped = 0;
    const double rate = ingest(batch, 3.0, dropped);
    if (batch == 256) f.ingest_256 = rate;
    fmt::print(
        "ingest, batches of {:>4}: {:>9.0f} transitions/s into a 1e6 replay ({:.2f} x the 500 k/s "
        "target), {} batches dropped by keep-last\n",
        batch, rate, rate / 500e3, dropped);
  }
  f.weights_median_us = weights_latency();
  return f;
}

}  // namespace

int main() {
  fmt::print("security off:\n");
  const Figures off = run_all();
  // The same with DDS Security (authentication, access control, encrypted data), a keystore
  // made for this run.
  g_mode.domain = 7;
  g_mode.keystore = fmt::format("/tmp/buckrl-bench-keystore-{}", ::getpid());
  security::init_keystore(g_mode.keystore, 2);
  fmt::print("security on ({}):\n", g_mode.keystore);
  const Figures on = run_all();
  std::filesystem::remove_all(g_mode.keystore);
  fmt::print("security on / off: ingest at batch 256 {:.2f} x, weights median latency {:.2f} x\n",
             off.ingest_256 > 0 ? on.ingest_256 / off.ingest_256 : 0.0,
             off.weights_median_us > 0 ? on.weights_median_us / off.weights_median_us : 0.0);
  return 0;
}
