#include "transport/topics.hpp"

#include <chrono>

namespace buckrl::transport {

using namespace std::chrono_literals;

std::string run_partition(const std::string& run_id) { return "buckrl." + run_id; }

Status validate_run_id(const std::string& run_id) {
  if (run_id.empty() || run_id.size() > 63)
    return Status::error("run id must have 1 to 63 characters");
  for (char c : run_id)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.'))
      return Status::error("run id may hold only letters, digits, '_', '-' and '.'");
  return {};
}

template <>
void topic_qos<buckrl_msg_Weights>(Qos& q) {
  q.reliable(1s).transient_local().keep_last(1);
}
template <>
void topic_qos<buckrl_msg_TransitionBatch>(Qos& q) {
  q.reliable(100ms).volatile_durability().keep_last(256);
}
template <>
void topic_qos<buckrl_msg_ActorStats>(Qos& q) {
  // Transient-local: a learner that matches late still gets every actor's announcement.
  // Liveliness by topic: an actor writes its stats every 0.5 s, and that is its sign of life;
  // an automatic lease made every actor process send liveliness messages to every other
  // process every 0.8 s (Cyclone's PMD), which grew as N^2 with N actors.
  q.reliable(100ms).transient_local().keep_last(1).liveliness_manual_by_topic(1500ms);
}
template <>
void topic_qos<buckrl_msg_LearnerStats>(Qos& q) {
  q.reliable(100ms).volatile_durability().keep_last(1).liveliness_automatic(1s);
}
template <>
void topic_qos<buckrl_msg_EvalResult>(Qos& q) {
  q.reliable(1s).transient_local().keep_last(8);
}

template <>
void topic_qos<buckrl_msg_Join>(Qos& q) {
  q.reliable(1s).transient_local().keep_last(1);
}
template <>
void topic_qos<buckrl_msg_Assignment>(Qos& q) {
  q.reliable(1s).transient_local().keep_last(1);
}

}  // namespace buckrl::transport
