#include "learner/index_assigner.hpp"

#include <algorithm>
#include <stdexcept>
#include <vector>

namespace buckrl::learner {

IndexAssigner::IndexAssigner(int expected_actors, std::size_t max_grants,
                             double unannounced_grace_s)
    : expected_(expected_actors), max_grants_(max_grants), grace_s_(unannounced_grace_s) {
  if (expected_actors < 1) throw std::invalid_argument("IndexAssigner: expected_actors < 1");
}

bool IndexAssigner::granted(std::int32_t index) const {
  return std::any_of(grants_.begin(), grants_.end(),
                     [&](const auto& kv) { return kv.second.g.index == index; });
}

std::optional<IndexGrant> IndexAssigner::assign(std::uint64_t incarnation, double now_s,
                                                const std::function<bool(std::int32_t)>& held) {
  if (auto it = grants_.find(incarnation); it != grants_.end()) return it->second.g;
  if (grants_.size() >= max_grants_) return std::nullopt;
  std::int32_t i = 0;
  while (granted(i) || held(i)) ++i;  // ends: at most grants + held indices are taken
  Grant g;
  g.g = {i, std::max<std::int32_t>(expected_, i + 1)};
  g.at_s = now_s;
  grants_[incarnation] = g;
  return g.g;
}

void IndexAssigner::announced(std::int32_t index, std::uint64_t incarnation) {
  if (auto it = grants_.find(incarnation); it != grants_.end() && it->second.g.index == index)
    it->second.announced = true;
}

std::optional<std::uint64_t> IndexAssigner::release_index(std::int32_t index) {
  for (auto it = grants_.begin(); it != grants_.end(); ++it)
    if (it->second.g.index == index) {
      const std::uint64_t inc = it->first;
      grants_.erase(it);
      return inc;
    }
  return std::nullopt;
}

std::vector<std::uint64_t> IndexAssigner::expire(double now_s) {
  std::vector<std::uint64_t> gone;
  for (auto it = grants_.begin(); it != grants_.end();)
    if (!it->second.announced && now_s - it->second.at_s > grace_s_) {
      gone.push_back(it->first);
      it = grants_.erase(it);
    } else {
      ++it;
    }
  return gone;
}

}  // namespace buckrl::learner
