#include "transport/dds.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <map>
#include <thread>

#include "transport/topics.hpp"

namespace buckrl::transport {
namespace {

using namespace std::chrono_literals;

TEST(CycloneConfig, LoopbackByDefaultPeersAndInterfaceWhenGiven) {
  unsetenv("CYCLONEDDS_URI");
  const std::string local = cyclone_config_xml({});
  EXPECT_NE(local.find("<NetworkInterface name=\"lo\"/>"), std::string::npos) << local;
  EXPECT_NE(local.find("<Peer address=\"127.0.0.1\"/>"), std::string::npos);
  EXPECT_NE(local.find("<AllowMulticast>false</AllowMulticast>"), std::string::npos);
  EXPECT_NE(local.find("<MaxAutoParticipantIndex>120</MaxAutoParticipantIndex>"),
            std::string::npos);
  NetworkConfig net;
  net.peers = {"10.0.0.1", "hostb"};
  net.interface = "eth1";
  const std::string multi = cyclone_config_xml(net);
  EXPECT_NE(multi.find("<Peer address=\"10.0.0.1\"/><Peer address=\"hostb\"/>"), std::string::npos);
  EXPECT_NE(multi.find("<NetworkInterface name=\"eth1\"/>"), std::string::npos);
  EXPECT_EQ(multi.find("127.0.0.1"), std::string::npos);
  setenv("CYCLONEDDS_URI", "file:///nonexistent.xml", 1);
  EXPECT_EQ(cyclone_config_xml(net), "");  // the user's file wins
  unsetenv("CYCLONEDDS_URI");
}

// --multicast: multicast on, no loopback default, no participant-index limit without peers.
TEST(CycloneConfig, MulticastLeavesTheInterfaceToCycloneAndDropsTheIndexLimit) {
  unsetenv("CYCLONEDDS_URI");
  NetworkConfig net;
  net.multicast = true;
  const std::string m = cyclone_config_xml(net);
  EXPECT_NE(m.find("<AllowMulticast>true</AllowMulticast>"), std::string::npos) << m;
  EXPECT_EQ(m.find("<NetworkInterface"), std::string::npos) << m;
  EXPECT_EQ(m.find("127.0.0.1"), std::string::npos) << m;
  EXPECT_NE(m.find("<ParticipantIndex>none</ParticipantIndex>"), std::string::npos) << m;
  net.interface = "eth0";
  net.peers = {"10.0.0.9"};
  const std::string mp = cyclone_config_xml(net);
  EXPECT_NE(mp.find("<NetworkInterface name=\"eth0\"/>"), std::string::npos) << mp;
  EXPECT_NE(mp.find("<ParticipantIndex>auto</ParticipantIndex>"), std::string::npos) << mp;
}

TEST(RunId, ValidatesCharactersAndLength) {
  EXPECT_TRUE((validate_run_id("exp-1.a_b")).ok());
  EXPECT_FALSE((validate_run_id("")).ok());
  EXPECT_FALSE((validate_run_id("has space")).ok());
  EXPECT_FALSE((validate_run_id(std::string(64, 'a'))).ok());
  EXPECT_EQ(run_partition("x"), "buckrl.x");
}

TEST(Dds, WriterToReaderAcrossTwoParticipantsAndPartitionsSeparate) {
  const std::string run = "unit-" + std::to_string(::getpid());
  Participant a(0, {}, "unit-a"), b(0, {}, "unit-b");
  Topic<buckrl_msg_LearnerStats> ta(a), tb(b);
  auto w = make_writer(a, ta, run);
  auto r = make_reader(b, tb, run);
  auto other = make_reader(b, tb, run + "-other");
  // Wait for discovery (bounded).
  for (int i = 0; i < 100 && w.matched_readers() == 0; ++i) std::this_thread::sleep_for(50ms);
  ASSERT_EQ(w.matched_readers(), 1u) << "the other partition's reader must not match";
  buckrl_msg_LearnerStats s{};
  std::snprintf(s.run_id, sizeof s.run_id, "%s", run.c_str());
  s.updates = 1234;
  ASSERT_TRUE(w.write(s).ok());
  std::uint64_t got = 0;
  for (int i = 0; i < 50 && got == 0; ++i) {
    r->wait(100ms);
    r->take(4, [&](const buckrl_msg_LearnerStats& x, const SampleMeta& m) {
      if (m.valid) got = x.updates;
    });
  }
  EXPECT_EQ(got, 1234u);
  // The other partition's reader waits as long as the matching one needed and more: a
  // sample that does not come in 500 ms after the first one arrived is not coming.
  int seen_by_other = 0;
  for (int i = 0; i < 5; ++i) {
    other->wait(100ms);
    other->take(
        4, [&](const buckrl_msg_LearnerStats&, const SampleMeta& m) { seen_by_other += m.valid; });
  }
  EXPECT_EQ(seen_by_other, 0);
  EXPECT_GE(r->status().matched_writers, 1u);
}

// Every sample names its writer's participant: the same for two writers of one participant
// (an actor's stats and batches), another for a second participant (a stranger).
TEST(Dds, SamplesNameTheirWritersParticipant) {
  const std::string run = "unit-pp-" + std::to_string(::getpid());
  Participant a(0, {}, "unit-a"), stranger(0, {}, "unit-s"), b(0, {}, "unit-b");
  Topic<buckrl_msg_LearnerStats> ta(a), ts(stranger), tb(b);
  auto w1 = make_writer(a, ta, run), w2 = make_writer(a, ta, run),
       w3 = make_writer(stranger, ts, run);
  auto r = make_reader(b, tb, run);
  for (int i = 0; i < 300 && r->status().matched_writers < 3; ++i)
    std::this_thread::sleep_for(50ms);
  ASSERT_EQ(r->status().matched_writers, 3u);
  buckrl_msg_LearnerStats s{};
  std::snprintf(s.run_id, sizeof s.run_id, "%s", run.c_str());
  std::map<std::uint64_t, std::uint64_t> participant_of_update;  // updates -> participant
  // One at a time: the topic keeps the last sample of its one instance.
  for (auto [w, n] : {std::pair{&w1, 1}, {&w2, 2}, {&w3, 3}}) {
    s.updates = n;
    ASSERT_TRUE(w->write(s).ok());
    for (int i = 0; i < 50 && !participant_of_update.contains(n); ++i) {
      r->wait(100ms);
      r->take(8, [&](const buckrl_msg_LearnerStats& x, const SampleMeta& m) {
        if (m.valid) participant_of_update[x.updates] = m.participant;
      });
    }
  }
  ASSERT_EQ(participant_of_update.size(), 3u);
  EXPECT_NE(participant_of_update[1], 0u);
  EXPECT_EQ(participant_of_update[1], participant_of_update[2]);
  EXPECT_NE(participant_of_update[1], participant_of_update[3]);
}

TEST(Dds, ErrorsCarryTheRetcodeText) {
  try {
    check(DDS_RETCODE_BAD_PARAMETER, "dds_something");
    FAIL() << "no throw";
  } catch (const DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("dds_something"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("Bad Parameter"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace buckrl::transport
