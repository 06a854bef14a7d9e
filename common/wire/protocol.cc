#include "common/wire/protocol.h"

namespace law::wire {

const char* Name(Command c) {
  switch (c) {
    case Command::kCollect:
      return "collect";
    case Command::kPause:
      return "pause";
    case Command::kStop:
      return "stop";
  }
  return "?";
}

const char* Name(LearnerPhase p) {
  switch (p) {
    case LearnerPhase::kCollect:
      return "collect";
    case LearnerPhase::kDrain:
      return "drain";
    case LearnerPhase::kTrain:
      return "train";
    case LearnerPhase::kDone:
      return "done";
  }
  return "?";
}

const char* Name(ActorState s) {
  switch (s) {
    case ActorState::kWaitLearner:
      return "no-learner";
    case ActorState::kWaitWeights:
      return "no-weights";
    case ActorState::kCollecting:
      return "collect";
    case ActorState::kPaused:
      return "paused";
    case ActorState::kFlushing:
      return "flush";
    case ActorState::kStopped:
      return "stopped";
    case ActorState::kEvaluating:
      return "eval";
  }
  return "?";
}

const char* Describe(ActorState s) {
  switch (s) {
    case ActorState::kWaitLearner:
      return "waiting for learner";
    case ActorState::kWaitWeights:
      return "waiting for weights";
    case ActorState::kCollecting:
      return "collecting";
    case ActorState::kPaused:
      return "paused";
    case ActorState::kFlushing:
      return "flushing";
    case ActorState::kStopped:
      return "stopped";
    case ActorState::kEvaluating:
      return "evaluating";
  }
  return "?";
}

}  // namespace law::wire
