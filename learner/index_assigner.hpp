#pragma once
/// The learner's hand-out of actor indices to actor processes that ask for one (the Join
/// topic): docker-compose scales identical containers, so an index (its epsilon and seeds)
/// must be chosen at run time. The lowest index no live actor holds is given, so a container
/// restarted after a crash takes its dead predecessor's index.
///
/// Contract: not thread-safe; every method O(grants + held indices); at most `max_grants`
/// grants are kept (a flood of forged joins is refused, not stored).

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "wire/wire.hpp"

namespace buckrl::learner {

using wire::IndexGrant;

class IndexAssigner {
 public:
  /// `expected_actors`: how many actors the run's epsilons are spread over (>= 1).
  /// `unannounced_grace_s`: a grant whose actor never shows up in the stats is freed after it.
  explicit IndexAssigner(int expected_actors, std::size_t max_grants = 1024,
                         double unannounced_grace_s = 30.0);

  /// Actor process `incarnation` asks at `now_s` (a monotonic clock, s). `held(i)`: whether a
  /// live actor that was not given its index here (started with --actor-index) holds index i.
  /// The same incarnation asking again gets the same grant. Empty when the table is full.
  std::optional<IndexGrant> assign(std::uint64_t incarnation, double now_s,
                                   const std::function<bool(std::int32_t)>& held);
  /// The actor holding `index` announced itself as process `incarnation`: its grant is kept
  /// until release_index.
  void announced(std::int32_t index, std::uint64_t incarnation);
  /// The actor holding `index` is gone (its liveliness was lost): the index is free again.
  /// Returns the incarnation whose grant was dropped, if any.
  std::optional<std::uint64_t> release_index(std::int32_t index);
  /// Frees grants unannounced for longer than the grace; returns their incarnations.
  std::vector<std::uint64_t> expire(double now_s);

  std::size_t grants() const { return grants_.size(); }

 private:
  struct Grant {
    IndexGrant g;
    double at_s = 0.0;
    bool announced = false;
  };
  bool granted(std::int32_t index) const;

  int expected_;
  std::size_t max_grants_;
  double grace_s_;
  std::map<std::uint64_t, Grant> grants_;  // by incarnation
};

}  // namespace buckrl::learner
