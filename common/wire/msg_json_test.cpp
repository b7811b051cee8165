#include "wire/msg_json.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "wire/wire.hpp"

namespace buckrl::wire {
namespace {

template <class Seq, class T>
void view(Seq& s, std::vector<T>& v) {
  s._buffer = v.data();
  s._length = s._maximum = static_cast<uint32_t>(v.size());
  s._release = false;
}

/// Two transitions of three observations each, built as the actor builds them.
struct Batch {
  std::vector<float> o1{0.1f, -0.5f, 0.3f}, o2{0.2f, 0.9f, -0.1f}, next{0, 0, 0};
  BatchBuilder builder{3, 16};
  buckrl_msg_TransitionBatch m{};
  Batch() {
    sim::PlantDraw plant;
    plant.plant.vin_v = 200.0;
    const std::uint16_t slot = builder.add_plant(plant);
    builder.add({o1, 1, -0.25f, 0.9f, next}, 1.0f, false, false, slot);
    builder.add({o2, 2, 0.5f, 0.0f, next}, 2.0f, true, false, slot);
    builder.view(m, 3, 1, "exp1", 0xabcULL, 42, 7);
  }
};

TEST(MsgJson, BatchSummarizesArraysUnlessFull) {
  Batch b;
  const nlohmann::json j = to_json(b.m, false);
  EXPECT_EQ(j["run_id"], "exp1");
  EXPECT_EQ(j["actor_id"], 3);
  EXPECT_EQ(j["seq"], 42);
  EXPECT_EQ(j["mdp"], "0000000000000abc");
  EXPECT_EQ(j["transitions"], 2);
  EXPECT_EQ(j["obs"]["count"], 6);
  EXPECT_FLOAT_EQ(j["obs"]["min"].get<float>(), -0.5f);
  EXPECT_FLOAT_EQ(j["obs"]["max"].get<float>(), 0.9f);
  EXPECT_EQ(j["plants"][0]["vin_v"], 200.0);
  const nlohmann::json full = to_json(b.m, true);
  ASSERT_TRUE(full["action"].is_array());
  EXPECT_EQ(full["action"], nlohmann::json::array({1, 2}));
  EXPECT_EQ(full["obs"].size(), 6u);
}

TEST(MsgJson, EmptyArraysHaveACountAndNoBounds) {
  buckrl_msg_TransitionBatch m{};
  const nlohmann::json j = to_json(m, false);
  EXPECT_EQ(j["obs"]["count"], 0);
  EXPECT_FALSE(j["obs"].contains("min"));
}

TEST(MsgJson, EvalResultCarriesItsReportOrNullForBadJson) {
  buckrl_msg_EvalResult e{};
  std::strcpy(e.scenario, "paper-900w");
  std::string good = R"({"scenario": "paper-900w", "results": []})";
  e.json = good.data();
  EXPECT_EQ(to_json(e, false)["report"]["scenario"], "paper-900w");
  std::string bad = "{not json";
  e.json = bad.data();
  EXPECT_TRUE(to_json(e, false)["report"].is_discarded() || to_json(e, false)["report"].is_null());
  e.json = nullptr;
  EXPECT_TRUE(to_json(e, false)["report"].is_null());
}

TEST(MsgJson, WireBytesGrowWithThePayload) {
  Batch b;
  const std::size_t two = wire_bytes(b.m);
  b.builder.add({b.o1, 0, 0.0f, 0.9f, b.next}, 1.0f, false, false, 0);
  b.builder.view(b.m, 3, 1, "exp1", 0xabcULL, 43, 7);
  // One more transition: 2 x 3 observation floats, action, reward, discount, priority, flag,
  // plant index.
  EXPECT_EQ(wire_bytes(b.m), two + 6 * 4 + 4 + 4 + 4 + 4 + 1 + 2);
  buckrl_msg_Weights w{};
  std::vector<float> params(1000);
  view(w.online, params);
  view(w.target, params);
  EXPECT_GE(wire_bytes(w), 2 * 1000 * sizeof(float));
}

}  // namespace
}  // namespace buckrl::wire
