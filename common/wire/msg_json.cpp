#include "wire/msg_json.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstring>

namespace buckrl::wire {

namespace {
template <class Seq>
nlohmann::json seq(const Seq& s, bool full) {
  if (full) {
    nlohmann::json a = nlohmann::json::array();
    for (uint32_t i = 0; i < s._length; ++i) a.push_back(s._buffer[i]);
    return a;
  }
  nlohmann::json j{{"count", s._length}};
  if (s._length > 0) {
    j["min"] = *std::min_element(s._buffer, s._buffer + s._length);
    j["max"] = *std::max_element(s._buffer, s._buffer + s._length);
  }
  return j;
}
template <class Seq>
std::size_t bytes(const Seq& s) {
  return 4 + s._length * sizeof(*s._buffer);
}
}  // namespace

nlohmann::json to_json(const buckrl_msg_TransitionBatch& m, bool full) {
  nlohmann::json plants = nlohmann::json::array();
  for (uint32_t i = 0; i < m.plants._length; ++i) {
    const auto& p = m.plants._buffer[i];
    plants.push_back({{"vin_v", p.vin_v},
                      {"inductance_h", p.inductance_h},
                      {"capacitance_f", p.capacitance_f},
                      {"load_resistance_ohm", p.load_resistance_ohm},
                      {"p_cpl_w", p.p_cpl_w}});
  }
  return {{"actor_id", m.actor_id},
          {"run_id", m.run_id},
          {"incarnation", m.incarnation},
          {"seq", m.seq},
          {"weights_version", m.weights_version},
          {"mdp", fmt::format("{:016x}", m.mdp)},
          {"obs_dim", m.obs_dim},
          {"transitions", m.action._length},
          {"obs", seq(m.obs, full)},
          {"next_obs", seq(m.next_obs, full)},
          {"action", seq(m.action, full)},
          {"reward", seq(m.reward, full)},
          {"discount", seq(m.discount, full)},
          {"priority", seq(m.priority, full)},
          {"plants", plants}};
}

nlohmann::json to_json(const buckrl_msg_Weights& m, bool full) {
  nlohmann::json hidden = nlohmann::json::array();
  for (uint32_t i = 0; i < m.arch.hidden._length; ++i) hidden.push_back(m.arch.hidden._buffer[i]);
  return {{"run_id", m.run_id},
          {"learner_epoch", m.learner_epoch},
          {"version", m.version},
          {"target_version", m.target_version},
          {"updates", m.updates},
          {"arch",
           {{"kind", m.arch.kind},
            {"obs_dim", m.arch.obs_dim},
            {"num_actions", m.arch.num_actions},
            {"action_dim", m.arch.action_dim},
            {"hidden", hidden},
            {"mdp", fmt::format("{:016x}", m.arch.mdp)}}},
          {"online", seq(m.online, full)},
          {"target", seq(m.target, full)}};
}

nlohmann::json to_json(const buckrl_msg_ActorStats& m, bool) {
  return {{"actor_id", m.actor_id},
          {"run_id", m.run_id},
          {"host", m.host},
          {"pid", m.pid},
          {"env_steps", m.env_steps},
          {"episodes", m.episodes},
          {"env_steps_per_s", m.env_steps_per_s},
          {"mean_return", m.mean_return},
          {"epsilon", m.epsilon},
          {"weights_version", m.weights_version},
          {"staleness", m.staleness},
          {"incarnation", m.incarnation},
          {"batches_sent", m.batches_sent},
          {"send_failures", m.send_failures}};
}

nlohmann::json to_json(const buckrl_msg_LearnerStats& m, bool) {
  return {{"run_id", m.run_id},
          {"host", m.host},
          {"pid", m.pid},
          {"updates", m.updates},
          {"inserted", m.inserted},
          {"replay_size", m.replay_size},
          {"updates_per_s", m.updates_per_s},
          {"inserts_per_s", m.inserts_per_s},
          {"loss", m.loss},
          {"mean_q", m.mean_q},
          {"weights_version", m.weights_version},
          {"rejected", m.rejected},
          {"dropped", m.dropped},
          {"actors_alive", m.actors_alive},
          {"actors_gone", m.actors_gone},
          {"actors_sending", m.actors_sending},
          {"learner_epoch", m.learner_epoch},
          {"owed_updates", m.owed_updates},
          {"max_owed_updates", m.max_owed_updates},
          {"finished", m.finished}};
}

nlohmann::json to_json(const buckrl_msg_Join& m, bool) {
  return {{"run_id", m.run_id}, {"incarnation", m.incarnation}, {"host", m.host}, {"pid", m.pid}};
}

nlohmann::json to_json(const buckrl_msg_Assignment& m, bool) {
  return {{"run_id", m.run_id},
          {"incarnation", m.incarnation},
          {"actor_index", m.actor_index},
          {"num_actors", m.num_actors},
          {"learner_epoch", m.learner_epoch}};
}

nlohmann::json to_json(const buckrl_msg_EvalResult& m, bool) {
  nlohmann::json report = nlohmann::json::parse(m.json ? m.json : "null", nullptr, false);
  return {{"run_id", m.run_id},
          {"weights_version", m.weights_version},
          {"updates", m.updates},
          {"scenario", m.scenario},
          {"report", report}};
}

std::size_t wire_bytes(const buckrl_msg_TransitionBatch& m) {
  return 96 + bytes(m.obs) + bytes(m.next_obs) + bytes(m.action) + bytes(m.reward) +
         bytes(m.discount) + bytes(m.flags) + bytes(m.priority) + bytes(m.plant_index) + 4 +
         m.plants._length * 40;
}
std::size_t wire_bytes(const buckrl_msg_Weights& m) {
  return 120 + bytes(m.online) + bytes(m.target);
}
std::size_t wire_bytes(const buckrl_msg_ActorStats&) { return sizeof(buckrl_msg_ActorStats); }
std::size_t wire_bytes(const buckrl_msg_LearnerStats&) { return sizeof(buckrl_msg_LearnerStats); }
std::size_t wire_bytes(const buckrl_msg_Join&) { return sizeof(buckrl_msg_Join); }
std::size_t wire_bytes(const buckrl_msg_Assignment&) { return sizeof(buckrl_msg_Assignment); }
std::size_t wire_bytes(const buckrl_msg_EvalResult& m) {
  return 160 + (m.json ? std::strlen(m.json) : 0);
}

}  // namespace buckrl::wire
