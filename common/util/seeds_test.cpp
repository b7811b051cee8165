#include "util/seeds.hpp"

#include <gtest/gtest.h>

#include <set>

namespace buckrl::util {
namespace {

// No lane of the local trainer or of 64 actors with 4096 lanes each shares a plant or event
// seed with another, nor with any process's exploration stream or the replay's.
TEST(Seeds, NoTwoStreamsOfARunCoincide) {
  for (std::uint64_t run : {1ULL, 3ULL, 123456789ULL}) {
    std::set<std::uint64_t> seen;
    std::size_t expected = 0;
    auto add_process = [&](const ProcessSeeds& p) {
      for (std::uint64_t lane = 0; lane < 4096; ++lane) {
        seen.insert(env_seed(p.env_base, lane));
        seen.insert(env_event_seed(p.env_base, lane));
        expected += 2;
      }
      seen.insert(p.exploration);
      ++expected;
    };
    add_process(local_seeds(run, 0));
    for (int k = 0; k < 64; ++k) add_process(actor_seeds(run, k));
    seen.insert(replay_seed(run));
    ++expected;
    EXPECT_EQ(seen.size(), expected) << "run seed " << run;
  }
}

TEST(Seeds, ResumeShiftsTheEnvironmentsNotTheExploration) {
  EXPECT_EQ(local_seeds(5, 0).env_base, 5u);
  EXPECT_EQ(local_seeds(5, 1000).env_base, 1005u);
  EXPECT_EQ(local_seeds(5, 1000).exploration, local_seeds(5, 0).exploration);
}

// Every process builds the same initial critic: an actor's version 0 is the learner's.
TEST(Seeds, CriticSeedIsTheRunSeed) { EXPECT_EQ(critic_seed(42), 42u); }

}  // namespace
}  // namespace buckrl::util
