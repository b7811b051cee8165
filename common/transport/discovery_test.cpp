#include "transport/discovery.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <string>

#include "transport/topics.hpp"

namespace buckrl::transport {
namespace {

using namespace std::chrono_literals;

// Two real participants in this process on the loopback domain: the one that discovers sees
// the other by its name and pid, and its writer and reader with their topic and partition.
TEST(Discovery, SeesParticipantsAndEndpointsWithPartitions) {
  const std::string run = "disc-" + std::to_string(::getpid());
  Participant seen(0, {}, "unit-discovered"), looking(0, {}, "unit-looking");
  Topic<buckrl_msg_LearnerStats> topic(seen);
  const auto writer = make_writer(seen, topic, run);
  (void)writer;  // discovered, never written to
  auto reader = make_reader(seen, topic, run);
  Discovery d;
  for (int attempt = 0; attempt < 20; ++attempt) {  // discovery takes a moment, bounded here
    d = discover(looking, 100ms);
    const bool found = std::any_of(d.endpoints.begin(), d.endpoints.end(), [&](const auto& e) {
      return e.topic == std::string(TopicTraits<buckrl_msg_LearnerStats>::name) && !e.is_writer;
    });
    if (found) break;
  }
  const auto p = std::find_if(d.participants.begin(), d.participants.end(),
                              [](const auto& x) { return x.name == "unit-discovered"; });
  ASSERT_NE(p, d.participants.end()) << "participant not discovered";
  EXPECT_EQ(p->pid, std::to_string(::getpid()));
  EXPECT_FALSE(p->host.empty());
  EXPECT_FALSE(p->process.empty());
  int writers = 0, readers = 0;
  for (const auto& e : d.endpoints) {
    if (e.participant_guid != p->guid ||
        e.topic != std::string(TopicTraits<buckrl_msg_LearnerStats>::name))
      continue;
    EXPECT_EQ(e.partitions, std::vector<std::string>{run_partition(run)});
    (e.is_writer ? writers : readers)++;
  }
  EXPECT_EQ(writers, 1);
  EXPECT_EQ(readers, 1);
}

// The USER_DATA names the participant first, then host, pid and process: what a secured
// participant's discovery data would otherwise lack.
TEST(Discovery, UserdataCarriesNameHostPidAndProcess) {
  const std::string text = participant_userdata("unit-name");
  EXPECT_EQ(text.substr(0, text.find('\n')), "unit-name");
  EXPECT_NE(text.find(fmt::format("\npid={}\n", ::getpid())), std::string::npos) << text;
  EXPECT_NE(text.find("\nhost="), std::string::npos) << text;
  EXPECT_NE(text.find(fmt::format("\nprocess={}", program_invocation_short_name)),
            std::string::npos)
      << text;
}

}  // namespace
}  // namespace buckrl::transport
