// The service's protocol in one place: the wire version, what the learner
// commands (Control.phase), the phase it reports (LearnerStatus.phase), the
// state an actor reports (ActorStatus.state), their names, and the liveness
// rule every reader of the status topics applies. The numbers are the values
// on the wire (idl/law_wire.idl carries them as uint8); a value a peer sends
// is turned into an enum only through FromWire, which refuses the others.
#pragma once

#include <cstdint>
#include <optional>

namespace law::wire {

// Bumped whenever a type in idl/law_wire.idl changes. Control and the status
// samples carry it; a reader refuses a sample of another version with a
// message naming both.
inline constexpr uint32_t kWireVersion = 2;

// Control.phase: what the learner tells every actor to do now.
enum class Command : uint8_t { kCollect = 0, kPause = 1, kStop = 2 };
// LearnerStatus.phase: what the learner is doing.
enum class LearnerPhase : uint8_t { kCollect = 0, kDrain = 1, kTrain = 2, kDone = 3 };
// ActorStatus.state: what an actor is doing.
enum class ActorState : uint8_t {
  kWaitLearner = 0,  // no run control yet, no ack of where to continue, or back-pressure
  kWaitWeights = 1,  // the iteration's weights have not arrived
  kCollecting = 2,
  kPaused = 3,  // sync mode: its episodes finished and sent, until the next iteration
  kFlushing = 4,
  kStopped = 5,
  kEvaluating = 6,
};

// Every status topic is written at 1 Hz; a peer whose last status is older than
// this is silent (stuck, cut off or gone) and is not waited for.
inline constexpr double kStatusPeriodSeconds = 1.0;
inline constexpr double kLivenessSeconds = 3.0;

template <class E>
struct WireEnumTraits;
template <>
struct WireEnumTraits<Command> {
  static constexpr uint8_t kCount = 3;
};
template <>
struct WireEnumTraits<LearnerPhase> {
  static constexpr uint8_t kCount = 4;
};
template <>
struct WireEnumTraits<ActorState> {
  static constexpr uint8_t kCount = 7;
};

// The enum a wire value stands for, or nullopt for a value no peer of this
// wire version sends.
template <class E>
constexpr std::optional<E> FromWire(uint8_t v) {
  if (v >= WireEnumTraits<E>::kCount) return std::nullopt;
  return static_cast<E>(v);
}
template <class E>
constexpr uint8_t ToWire(E e) {
  return static_cast<uint8_t>(e);
}

// Short names (law top, metrics files, logs).
const char* Name(Command c);
const char* Name(LearnerPhase p);
const char* Name(ActorState s);
// An actor state in words ("waiting for learner"), as the actor's metrics file has it.
const char* Describe(ActorState s);

}  // namespace law::wire
