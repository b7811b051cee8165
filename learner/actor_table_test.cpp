#include "learner/actor_table.hpp"

#include <gtest/gtest.h>

namespace buckrl::learner {
namespace {

TEST(ActorTable, CountsGapsAsDropsWithinAnIncarnation) {
  ActorTable t;
  ActorInfo& a = *t.find_or_add(0);
  EXPECT_TRUE(t.on_batch(a, 111, 0, 1).accepted);
  EXPECT_TRUE(t.on_batch(a, 111, 1, 1).accepted);
  const SequenceVerdict v = t.on_batch(a, 111, 5, 2);  // 2, 3, 4 lost on the way
  EXPECT_TRUE(v.accepted);
  EXPECT_EQ(v.dropped, 3u);
  EXPECT_EQ(t.dropped(), 3u);
  EXPECT_EQ(a.batches, 3u);
  EXPECT_EQ(a.acting_version, 2u);
}

// A new learner meets an actor mid-run (its seq at 15406), or an actor restarts (seq 0 again):
// neither counts the batches before it as dropped.
TEST(ActorTable, ANewIncarnationStartsCountingAtItsFirstBatch) {
  ActorTable t;
  ActorInfo& a = *t.find_or_add(3);
  EXPECT_EQ(t.on_batch(a, 111, 15406, 1).dropped, 0u);
  EXPECT_FALSE(t.on_batch(a, 111, 15406, 1).restarted);
  const SequenceVerdict restarted = t.on_batch(a, 222, 0, 1);
  EXPECT_TRUE(restarted.accepted);
  EXPECT_TRUE(restarted.restarted);
  EXPECT_EQ(t.dropped(), 0u);
}

TEST(ActorTable, RefusesRepeatsStepsBackAndForgedJumps) {
  ActorTable t;
  ActorInfo& a = *t.find_or_add(1);
  ASSERT_TRUE(t.on_batch(a, 9, 10, 1).accepted);
  EXPECT_FALSE(t.on_batch(a, 9, 10, 1).accepted);  // the same again
  EXPECT_FALSE(t.on_batch(a, 9, 4, 1).accepted);   // back
  const SequenceVerdict forged = t.on_batch(a, 9, std::uint64_t{1} << 62, 1);
  EXPECT_FALSE(forged.accepted);
  EXPECT_NE(forged.why.find("sequence"), std::string::npos);
  EXPECT_EQ(t.dropped(), 0u);  // was 4.6e18
  EXPECT_EQ(t.refused(), 3u);
  EXPECT_EQ(a.rejected, 3u);
  EXPECT_TRUE(t.on_batch(a, 9, 11 + ActorTable::kMaxGap, 1).accepted);  // the largest gap
}

// A stranger's participant that copied an actor's incarnation (readable on the assignment
// and stats topics) and sends sequence 500000: refused and counted, the actor's sequence
// untouched, its own next batch taken with no drop; the stranger cannot take over the id with
// stats while the actor lives, and a restart after its liveliness is lost binds anew.
TEST(ActorTable, BatchesAndStatsFromAnotherParticipantCannotMoveAnActor) {
  ActorTable t;
  ActorInfo& a = *t.find_or_add(3);
  const std::uint64_t real = 0x11, stranger = 0x22, inc = 777;
  ASSERT_TRUE(t.on_stats(a, inc, "h", 1, 0, 0.0, 0.1, /*writer=*/5, real));
  ASSERT_TRUE(t.on_batch(a, inc, 0, 1, real).accepted);
  const SequenceVerdict forged = t.on_batch(a, inc, 500000, 1, stranger);
  EXPECT_FALSE(forged.accepted);
  EXPECT_NE(forged.why.find("not 11 that announced"), std::string::npos) << forged.why;
  EXPECT_EQ(a.next_seq, 1u);
  const SequenceVerdict next = t.on_batch(a, inc, 1, 1, real);
  EXPECT_TRUE(next.accepted);
  EXPECT_EQ(next.dropped, 0u);
  EXPECT_EQ(t.dropped(), 0u);
  EXPECT_FALSE(t.on_stats(a, inc + 1, "evil", 9, 0, 0.0, 0.1, 6, stranger));  // ignored
  EXPECT_EQ(a.announced, inc);
  EXPECT_EQ(a.participant, real);
  EXPECT_EQ(t.foreign(), 2u);
  EXPECT_EQ(a.foreign, 2u);
  // The actor's process ends (liveliness lost) and a new one announces: bound anew.
  t.on_writer_gone(5);
  const std::uint64_t restarted = 0x33;
  EXPECT_TRUE(t.on_stats(a, inc + 5, "h", 2, 0, 0.0, 0.1, 7, restarted));
  EXPECT_TRUE(t.on_batch(a, inc + 5, 0, 1, restarted).accepted);
  EXPECT_FALSE(t.on_batch(a, inc + 5, 1, 1, real).accepted);  // the dead process's
}

TEST(ActorTable, IsBoundedAndRefusesNegativeIds) {
  ActorTable t(2);
  EXPECT_NE(t.find_or_add(0), nullptr);
  EXPECT_NE(t.find_or_add(7), nullptr);
  EXPECT_NE(t.find_or_add(0), nullptr);  // known ids still found
  EXPECT_EQ(t.find_or_add(8), nullptr);
  EXPECT_EQ(t.find_or_add(-1), nullptr);
  EXPECT_EQ(t.actors().size(), 2u);
  EXPECT_EQ(t.refused(), 2u);
}

TEST(ActorTable, JoinsLeavesAndReturns) {
  ActorTable t;
  ActorInfo& a = *t.find_or_add(0);
  ActorInfo& b = *t.find_or_add(1);
  EXPECT_EQ(t.gone(), 0u);  // known by batches only: neither alive nor gone
  EXPECT_FALSE(ActorTable::announced(a, 77));
  EXPECT_TRUE(t.on_stats(a, 77, "h", 10, 5, -2.0, 0.4, 1001));
  EXPECT_FALSE(t.on_stats(a, 77, "h", 10, 6, -1.0, 0.4, 1001));  // already alive
  EXPECT_TRUE(ActorTable::announced(a, 77));
  EXPECT_FALSE(ActorTable::announced(a, 78));  // another process under the same id
  EXPECT_TRUE(t.on_stats(b, 88, "h", 11, 4, -3.0, 0.1, 1002));
  EXPECT_EQ(t.alive(), 2u);
  EXPECT_EQ(t.sending(), 0u);  // announced, no batch yet
  EXPECT_TRUE(t.on_batch(b, 88, 0, 1).accepted);
  EXPECT_EQ(t.sending(), 1u);
  EXPECT_EQ(t.episodes(), 10u);
  EXPECT_DOUBLE_EQ(t.mean_return(), -2.0);
  EXPECT_DOUBLE_EQ(t.mean_epsilon(), 0.25);
  EXPECT_EQ(t.on_writer_gone(1002), std::vector<std::int32_t>{1});
  EXPECT_TRUE(t.on_writer_gone(1002).empty());  // told once
  EXPECT_EQ(t.alive(), 1u);
  EXPECT_EQ(t.gone(), 1u);
  EXPECT_EQ(t.sending(), 0u);                                  // its sender is gone
  EXPECT_TRUE(t.on_stats(b, 99, "h", 12, 0, 0.0, 0.1, 1003));  // restarted: joins again
  EXPECT_TRUE(ActorTable::announced(b, 99));
  EXPECT_EQ(t.gone(), 0u);
}

}  // namespace
}  // namespace buckrl::learner
