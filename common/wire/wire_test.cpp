#include "wire/wire.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "config/run_config.hpp"

namespace buckrl::wire {
namespace {

constexpr int kDim = 3;
constexpr std::uint64_t kMdp = 0x1234abcd5678ef90ULL;

struct Fixture {
  BatchBuilder builder{kDim, 8};
  buckrl_msg_TransitionBatch msg{};
  std::vector<float> o{0.1f, 0.2f, 0.3f}, x{0.4f, 0.5f, 0.6f};
  Fixture() {
    sim::PlantDraw d;
    d.p_cpl_w = 450.0;
    const auto slot = builder.add_plant(d);
    for (int i = 0; i < 4; ++i)
      builder.add({o, i % 3, 0.5f * i, 0.81f, x}, 0.25f, false, i == 3, slot);
    builder.view(msg, 7, 1, "run-a", kMdp, 42, 9);
  }
};

TEST(Wire, BuilderViewsItsBuffersAndValidates) {
  Fixture f;
  EXPECT_EQ(f.msg.actor_id, 7);
  EXPECT_STREQ(f.msg.run_id, "run-a");
  EXPECT_EQ(f.msg.seq, 42u);
  EXPECT_EQ(f.msg.action._length, 4u);
  EXPECT_EQ(f.msg.obs._length, 4u * kDim);
  EXPECT_EQ(f.msg.flags._buffer[3], 2);  // truncated
  EXPECT_EQ(f.msg.plants._buffer[0].p_cpl_w, 450.0);
  EXPECT_EQ(f.msg.mdp, kMdp);
  EXPECT_TRUE((validate_batch(f.msg, "run-a", kMdp, kDim, 3)).ok());
  rl::ReplayConfig rc;
  rc.capacity = 16;
  rl::PrioritizedReplay replay(rc, kDim, 1);
  EXPECT_EQ(insert_batch(
                f.msg, [&](const rl::TransitionView& t, double p) { return replay.insert(t, p); }),
            4u);
  EXPECT_EQ(replay.row(2).reward, 1.0f);
  EXPECT_EQ(replay.row(2).next_obs[1], 0.5f);
  EXPECT_NEAR(replay.leaf_priority(0), 0.25, 1e-6);
}

// Finite poison (the attack that drove the loss to 2.3e29): values beyond what the run's MDP
// can produce refuse the batch.
TEST(Wire, PoisonBeyondTheMdpsBoundsIsRefused) {
  const BatchBounds bounds{10.0, 100.0, 50.0};
  auto reason = [&](const std::function<void(Fixture&)>& spoil) {
    Fixture f;
    spoil(f);
    return validate_batch(f.msg, "run-a", kMdp, kDim, 3, bounds).message();
  };
  EXPECT_EQ(reason([](Fixture&) {}), "");
  EXPECT_NE(reason([](Fixture& f) { f.msg.reward._buffer[1] = 1e30f; }).find("a reward beyond"),
            std::string::npos);
  EXPECT_NE(reason([](Fixture& f) { f.msg.obs._buffer[0] = 1e30f; }).find("an observation"),
            std::string::npos);
  EXPECT_NE(reason([](Fixture& f) { f.msg.next_obs._buffer[3] = -1e30f; }).find("observation"),
            std::string::npos);
  EXPECT_NE(reason([](Fixture& f) { f.msg.priority._buffer[0] = 3e38f; }).find("priority"),
            std::string::npos);
}

// The default config's bounds: n-step x the largest per-step reward, with 1 % to spare.
TEST(Wire, BatchBoundsFollowTheRewardSection) {
  config::RunConfig c = config::load_run_config(config::default_config_path());
  const BatchBounds b = batch_bounds(c);
  EXPECT_NEAR(b.reward_abs, 1.01 * c.dqn.n_step * rl::reward_bound(c.reward, c.vref_v), 1e-9);
  EXPECT_GE(rl::reward_bound(c.reward, c.vref_v), c.reward.termination_penalty);
  EXPECT_GE(rl::reward_bound(c.reward, c.vref_v), c.reward.beta / c.reward.e_floor_v);
}

TEST(Wire, HostileBatchesAreRefusedWithTheReason) {
  auto reason = [](const std::function<void(Fixture&)>& spoil) {
    Fixture f;
    spoil(f);
    return validate_batch(f.msg, "run-a", kMdp, kDim, 3).message();
  };
  // The same shapes from another MDP (e.g. a constant against a feedback carrier).
  EXPECT_NE(reason([](Fixture& f) { f.msg.mdp ^= 1; }).find("MDP fingerprint"), std::string::npos);
  EXPECT_NE(reason([](Fixture& f) { f.msg.run_id[0] = 'X'; }).find("run id"), std::string::npos);
  EXPECT_NE(reason([](Fixture& f) { f.msg.obs_dim = 4; }).find("obs_dim"), std::string::npos);
  EXPECT_NE(reason([](Fixture& f) { f.msg.obs._length -= 1; }).find("lengths"), std::string::npos);
  EXPECT_NE(reason([](Fixture& f) { f.msg.obs._buffer[2] = std::nanf(""); }).find("non-finite"),
            std::string::npos);
  EXPECT_NE(reason([](Fixture& f) { f.msg.reward._buffer[1] = INFINITY; }).find("non-finite"),
            std::string::npos);
  EXPECT_NE(reason([](Fixture& f) { f.msg.action._buffer[0] = 3; }).find("action 3 out of range"),
            std::string::npos);
  EXPECT_NE(reason([](Fixture& f) { f.msg.action._buffer[0] = -1; }).find("out of range"),
            std::string::npos);
  EXPECT_NE(reason([](Fixture& f) { f.msg.discount._buffer[0] = 1.5f; }).find("discount"),
            std::string::npos);
  EXPECT_NE(reason([](Fixture& f) { f.msg.priority._buffer[0] = -0.1f; }).find("priority"),
            std::string::npos);
  EXPECT_NE(reason([](Fixture& f) { f.msg.priority._buffer[0] = std::nanf(""); }).find("priority"),
            std::string::npos);
  EXPECT_NE(reason([](Fixture& f) { f.msg.plant_index._buffer[0] = 5; }).find("plant index"),
            std::string::npos);
  EXPECT_NE(reason([](Fixture& f) { f.msg.action._length = 0; }).find("empty"), std::string::npos);
}

TEST(Wire, WeightsRoundTripAndMismatchesAreRefused) {
  rl::Architecture arch{rl::CriticKind::kPaper, kDim, 3, 1, {4, 8}};
  rl::Matrix feats(3, 1);
  feats << 0.2f, 0.5f, 0.8f;
  rl::Dqn dqn(rl::DqnConfig{}, rl::make_critic(arch, feats, 1));
  WeightsView v;
  buckrl_msg_Weights m{};
  v.view(dqn, "run-a", kMdp, 77, 5, m);
  EXPECT_EQ(m.learner_epoch, 77u);
  auto other = rl::make_critic(arch, feats, 2), other_target = other->clone();
  EXPECT_TRUE((validate_weights(m, "run-a", *other, kMdp)).ok());
  EXPECT_NE(validate_weights(m, "run-a", *other, kMdp + 1).message().find("MDP fingerprint"),
            std::string::npos);
  ASSERT_NE(other->params(), dqn.online().params());
  load_weights(m, *other, other_target.get());
  EXPECT_EQ(other->params(), dqn.online().params());
  EXPECT_EQ(other_target->params(), dqn.target().params());
  EXPECT_NE(validate_weights(m, "run-b", *other, kMdp).message().find("run id"), std::string::npos);
  rl::Architecture mlp{rl::CriticKind::kMlp, kDim, 3, 1, {16}};
  EXPECT_NE(validate_weights(m, "run-a", *rl::make_critic(mlp, feats, 1), kMdp)
                .message()
                .find("architecture"),
            std::string::npos);
  // The right architecture with a wrong length (a forged sample) is refused, not loaded.
  const auto full = m.online._length;
  m.online._length = m.target._length = full - 1;
  EXPECT_NE(validate_weights(m, "run-a", *other, kMdp).message().find("parameters, the critic has"),
            std::string::npos);
  m.online._length = m.target._length = full;
  dqn.online().params()[0] = std::nanf("");
  v.view(dqn, "run-a", kMdp, 77, 6, m);
  EXPECT_NE(validate_weights(m, "run-a", *other, kMdp).message().find("non-finite"),
            std::string::npos);
}

// A restarted learner's weights are taken whatever their version; an older learner's never.
TEST(Wire, NewerWeightsComeFromALaterLearnerOrALaterVersion) {
  EXPECT_TRUE(newer_weights(5, 1, 0, 0));      // nothing held
  EXPECT_TRUE(newer_weights(5, 3, 5, 2));      // same learner, newer version
  EXPECT_FALSE(newer_weights(5, 2, 5, 2));     // the same sample again
  EXPECT_FALSE(newer_weights(5, 1, 5, 900));   // same learner, older
  EXPECT_TRUE(newer_weights(6, 1, 5, 900));    // restarted learner, version 1
  EXPECT_FALSE(newer_weights(4, 1000, 5, 1));  // an older learner, however high its version
}

// A learner epoch far ahead of this host's clock is forged: taken, it would make every later
// real learner look older for good.
TEST(Wire, AnEpochFarAheadOfTheClockIsNotBelieved) {
  const std::uint64_t now = 1'800'000'000'000'000'000ULL;               // ns since 1970 (2027)
  EXPECT_TRUE(believable_epoch(now - 3'600'000'000'000ULL, now).ok());  // an hour ago
  EXPECT_TRUE(believable_epoch(now + 60'000'000'000ULL, now).ok());     // a clock a minute fast
  EXPECT_NE(believable_epoch(~0ULL, now).message().find("ahead of this host's clock"),
            std::string::npos);
  EXPECT_FALSE(believable_epoch(now + 3'600'000'000'000ULL, now).ok());  // an hour ahead
  EXPECT_FALSE(believable_epoch(0, now).ok());
  EXPECT_TRUE(believable_epoch(process_start_ns()).ok());  // this process's own
}

// Staleness counts the versions the actor has not acted on, across a learner restart too.
TEST(Wire, StalenessCountsUnactedVersionsAcrossALearnerRestart) {
  EXPECT_EQ(staleness(5, 7, 5, 7), 0u);    // acting on the newest
  EXPECT_EQ(staleness(5, 7, 5, 10), 3u);   // three publications not yet taken
  EXPECT_EQ(staleness(5, 7, 5, 3), 0u);    // an older stats sample says nothing new
  EXPECT_EQ(staleness(5, 900, 6, 4), 4u);  // a new learner's four versions, all unseen
  EXPECT_EQ(staleness(6, 4, 5, 900), 0u);  // the dead learner's stats trail in
  EXPECT_EQ(staleness(0, 0, 0, 0), 0u);    // nothing heard yet
}

}  // namespace
}  // namespace buckrl::wire
