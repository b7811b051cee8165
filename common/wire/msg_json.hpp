#pragma once
/// JSON views of the DDS messages, for `buckrl monitor echo` and logs. Large arrays are
/// summarized (count, min, max) unless `full` is set.

#include <nlohmann/json.hpp>

#include "buckrl.h"

namespace buckrl::wire {

nlohmann::json to_json(const buckrl_msg_TransitionBatch& m, bool full);
nlohmann::json to_json(const buckrl_msg_Weights& m, bool full);
nlohmann::json to_json(const buckrl_msg_ActorStats& m, bool full);
nlohmann::json to_json(const buckrl_msg_LearnerStats& m, bool full);
nlohmann::json to_json(const buckrl_msg_EvalResult& m, bool full);
nlohmann::json to_json(const buckrl_msg_Join& m, bool full);
nlohmann::json to_json(const buckrl_msg_Assignment& m, bool full);

/// Approximate serialized size (bytes) of a sample, for `monitor hz` bandwidth.
std::size_t wire_bytes(const buckrl_msg_TransitionBatch& m);
std::size_t wire_bytes(const buckrl_msg_Weights& m);
std::size_t wire_bytes(const buckrl_msg_ActorStats& m);
std::size_t wire_bytes(const buckrl_msg_LearnerStats& m);
std::size_t wire_bytes(const buckrl_msg_EvalResult& m);
std::size_t wire_bytes(const buckrl_msg_Join& m);
std::size_t wire_bytes(const buckrl_msg_Assignment& m);

}  // namespace buckrl::wire
