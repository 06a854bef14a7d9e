#include "common/wire/qos.h"

namespace law::wire {

namespace {

QosPtr Reliable() {
  QosPtr q(dds_create_qos());
  dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_SECS(1) * kMaxBlockingSeconds);
  return q;
}

// Transient-local keep-last `depth`: the writer's history and the durability
// service (which is what a late joiner is served from) agree.
QosPtr LatestState(int depth) {
  QosPtr q = Reliable();
  dds_qset_durability(q.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, depth);
  dds_qset_durability_service(q.get(), 0, DDS_HISTORY_KEEP_LAST, depth, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED,
                              DDS_LENGTH_UNLIMITED);
  return q;
}

}  // namespace

QosPtr TrajectoryQos() {
  QosPtr q = Reliable();
  dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_ALL, 0);
  // A reader holds at most 64 untaken samples (the learner takes as they come);
  // beyond that reliable delivery holds the writer back.
  dds_qset_resource_limits(q.get(), 64, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  return q;
}

QosPtr AckQos() { return LatestState(1); }
QosPtr WeightsQos() { return LatestState(1); }
QosPtr ControlQos() { return LatestState(1); }
QosPtr EvalQos() { return LatestState(16); }

QosPtr StatusQos() {
  QosPtr q(dds_create_qos());
  dds_qset_reliability(q.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 1);
  return q;
}

QosPtr MakeQos(Topic t) {
  switch (t) {
    case Topic::kTrajectories:
      return TrajectoryQos();
    case Topic::kAcks:
      return AckQos();
    case Topic::kWeights:
      return WeightsQos();
    case Topic::kControl:
      return ControlQos();
    case Topic::kActorStatus:
    case Topic::kLearnerStatus:
      return StatusQos();
    case Topic::kEvalResults:
      return EvalQos();
  }
  return QosPtr(dds_create_qos());
}

int ReaderDepth(Topic t) { return t == Topic::kControl || t == Topic::kWeights || t == Topic::kAcks ? 4 : 0; }

int32_t ReaderInstances(Topic t) {
  switch (t) {
    case Topic::kTrajectories:
    case Topic::kActorStatus:
    case Topic::kEvalResults:
      return 16384;
    case Topic::kAcks:
      return 64;
    case Topic::kWeights:
    case Topic::kControl:
    case Topic::kLearnerStatus:
      return 0;
  }
  return 0;
}

}  // namespace law::wire
