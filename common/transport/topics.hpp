#pragma once
/// buckrl's DDS topics: names, types and the QoS chosen for each, and the run partition.
///
/// Topic, type: QoS (the same on writer and reader); why.
/// - buckrl_weights, Weights: reliable, transient-local, keep-last 1;
///   late joiners get the newest.
/// - buckrl_transitions, TransitionBatch: reliable, volatile, keep-last 256 per actor;
///   an actor never blocks on a slow learner: the oldest unsent batch is dropped, visible as
///   a gap in `seq`.
/// - buckrl_actor_stats, ActorStats: reliable, transient-local, keep-last 1 per actor,
///   automatic liveliness 1 s; an actor's first sample announces it (the learner takes batches
///   only from announced actor incarnations), and a dead actor is reported about 1 s after it
///   dies.
/// - buckrl_learner_stats, LearnerStats: reliable, keep-last 1, liveliness 1 s;
///   the same for the learner.
/// - buckrl_join, Join: reliable, transient-local, keep-last 1 per actor process; an actor
///   without an index asks for one, and a learner that starts later still hears it.
/// - buckrl_assignment, Assignment: reliable, transient-local, keep-last 1 per actor process;
///   the learner's answer.
/// - buckrl_eval, EvalResult: reliable, transient-local, keep-last 8;
///   the last evaluations for late monitors.
///
/// Every publisher and subscriber carries the partition "buckrl.RUN_ID": runs with different
/// run ids never exchange data even on one domain (each sample's run_id is checked too).

#include <string>

#include "buckrl.h"
#include "transport/dds.hpp"
#include "util/status.hpp"

namespace buckrl::transport {

template <class T>
struct TopicTraits;

#define BUCKRL_TOPIC(type, topic_name)                                         \
  template <>                                                                  \
  struct TopicTraits<type> {                                                   \
    static const dds_topic_descriptor_t* descriptor() { return &type##_desc; } \
    static constexpr const char* name = topic_name;                            \
  };
BUCKRL_TOPIC(buckrl_msg_Weights, "buckrl_weights")
BUCKRL_TOPIC(buckrl_msg_TransitionBatch, "buckrl_transitions")
BUCKRL_TOPIC(buckrl_msg_ActorStats, "buckrl_actor_stats")
BUCKRL_TOPIC(buckrl_msg_LearnerStats, "buckrl_learner_stats")
BUCKRL_TOPIC(buckrl_msg_EvalResult, "buckrl_eval")
BUCKRL_TOPIC(buckrl_msg_Join, "buckrl_join")
BUCKRL_TOPIC(buckrl_msg_Assignment, "buckrl_assignment")
#undef BUCKRL_TOPIC

std::string run_partition(const std::string& run_id);
/// Ok if `run_id` is usable (1-63 chars of [A-Za-z0-9_.-]), else an error with the reason.
Status validate_run_id(const std::string& run_id);

/// Fills `q` with the QoS of topic `T` (same on writer and reader).
template <class T>
void topic_qos(Qos& q);

/// A typed endpoint pair on one run: topic + publisher/subscriber in the run's partition.
template <class T>
class Topic : public TopicBase {
 public:
  explicit Topic(Participant& p)
      : TopicBase(p, TopicTraits<T>::name, TopicTraits<T>::descriptor(), qos()) {}
  static const Qos& qos() {
    static const Qos* q = [] {
      auto* x = new Qos;
      topic_qos<T>(*x);
      return x;
    }();
    return *q;
  }
};

template <class T>
Writer<T> make_writer(Participant& p, Topic<T>& topic, const std::string& run_id) {
  Qos pub;
  pub.partition(run_partition(run_id));
  return Writer<T>(p, topic, pub, Topic<T>::qos());
}

template <class T>
std::unique_ptr<Reader<T>> make_reader(Participant& p, Topic<T>& topic, const std::string& run_id) {
  Qos sub;
  sub.partition(run_partition(run_id));
  return std::make_unique<Reader<T>>(p, topic, sub, Topic<T>::qos());
}

/// Every buckrl topic on one participant, created once: the learner, actors and monitor each
/// read or write some of them. Must not outlive the participant.
struct Topics {
  explicit Topics(Participant& p)
      : batches(p),
        weights(p),
        actor_stats(p),
        learner_stats(p),
        evals(p),
        joins(p),
        assignments(p) {}
  Topic<buckrl_msg_TransitionBatch> batches;
  Topic<buckrl_msg_Weights> weights;
  Topic<buckrl_msg_ActorStats> actor_stats;
  Topic<buckrl_msg_LearnerStats> learner_stats;
  Topic<buckrl_msg_EvalResult> evals;
  Topic<buckrl_msg_Join> joins;
  Topic<buckrl_msg_Assignment> assignments;
};

}  // namespace buckrl::transport
