// QoS of every topic, one profile per topic, all here (the table in
// docs/ARCHITECTURE.md "Topics and QoS" gives the reasons). Readers and writers
// of a topic use the same profile.
#pragma once

#include <dds/dds.h>

#include <memory>

#include "common/wire/topics.h"

namespace law::wire {

struct QosDeleter {
  void operator()(dds_qos_t* q) const { dds_delete_qos(q); }
};
using QosPtr = std::unique_ptr<dds_qos_t, QosDeleter>;

// Reliable, keep-all, volatile: an actor's outbox (not DDS history) keeps a
// trajectory until the learner acks it, so a late learner gets it by resend.
QosPtr TrajectoryQos();
// Reliable, transient-local, keep-last 1 per actor: the latest durable state.
QosPtr AckQos();
// Reliable, transient-local, keep-last 1 (durability service too): a late
// actor gets the current weights at once.
QosPtr WeightsQos();
// Reliable, transient-local, keep-last 1: the current phase.
QosPtr ControlQos();
// Best-effort, volatile, keep-last 1 per key: 1 Hz status, the newest wins.
QosPtr StatusQos();
// Reliable, transient-local, keep-last 16 per eval actor: a
// restarted learner still gets the recent results.
QosPtr EvalQos();

QosPtr MakeQos(Topic t);
// A reader's own history depth where it differs from the writer's (0: the
// same): the actor's readers of control, weights and acks keep the last 4, so
// a sample a stranger writes right after the learner's does not replace the
// learner's before the actor has taken (and checked) both.
int ReaderDepth(Topic t);
// The most instances (actor ids) a reader of a keyed topic keeps (0: no limit,
// the topic is not keyed). Readers that many actors write to (the learner's
// trajectories, statuses and eval results) keep 16,384, four times the
// registry's actors; an actor's ack reader, of its own partition, 64. A sample
// of a new instance beyond the limit is rejected by DDS; an instance goes when
// its writers have and its last sample is taken.
int32_t ReaderInstances(Topic t);

// How long a reliable write may block when readers are behind.
inline constexpr double kMaxBlockingSeconds = 1.0;

}  // namespace law::wire
