// The record contract: what a trajectory record must satisfy before it is
// stored or trained on, and the vocabulary every input check of the service
// refuses with (the refusal kinds, bounds on sender-chosen sizes, field checks).
// The wire contract (common/wire/contract.h) checks DDS samples with it; the
// trainer and `law store labels` check stored records with it, without DDS.
//
// The checks are pure functions (a value and its bounds in, nothing or a
// refusal kind with a message out). Messages quote sender-chosen text only
// through core::Printable, so they are valid UTF-8 and bounded.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "common/store/trajectory.h"

namespace law::store {

// Why a sample was refused.
enum class Refusal : uint8_t {
  kMalformed,    // the bytes do not parse (CDR, protobuf)
  kSchema,       // a record of another schema version (another build)
  kWireVersion,  // a status or control sample of another wire version
  kIdentity,     // the writer's partition does not name the actor the sample claims
  kRun,          // another run's id
  kOversized,    // a record above service.max_record_bytes
  kSeq,          // a seq so far above the actor's watermark that the ledger would keep a hole for it
  kHeader,       // the sample's key fields and its record's disagree
  kEpisode,      // not an episode of the training split, or in another scene
  kSensors,      // image sizes other than the policy's
  kVersion,      // a weights version newer than the learner has published
  kSteps,        // no step, or more than collect.max_steps + 1
  kTokens,       // a token outside [0, vocab), or more than kMaxTokens of them
  kProgress,     // a progress target outside [0, 1]
  kAction,       // an action outside STOP..TURN_RIGHT
  kImage,        // image sizes or bytes that do not fit together
  kText,         // a string that is not valid UTF-8 or is too long
  kNumber,       // a number that is not finite or outside its range (status, outcome, beta, state)
  kMetrics,      // an evaluation metric that is not finite or outside its range
  kSupervision,  // a run control's supervision that does not parse (or a law-N beyond its bound)
  kWeights,      // weights that are not the actor's policy: CRC, architecture, non-finite values
  kAck,          // an ack covering seqs the actor has not sent
  kInternal,     // checking or storing it threw: a bug, contained to this sample
};
inline constexpr size_t kNumRefusals = static_cast<size_t>(Refusal::kInternal) + 1;
const char* Name(Refusal r);

// Bounds on sender-chosen sizes.
inline constexpr size_t kMaxTokens = 512;    // instruction tokens (VLN-CE pads R2R to 200; RxR needs more)
inline constexpr size_t kMaxIdBytes = 256;   // episode and scene ids
inline constexpr size_t kMaxNameBytes = 64;  // split, oracle and supervision names

struct Refused {
  Refusal kind;
  std::string message;
};

// What a record must satisfy for training to use it.
struct RecordContract {
  int max_steps = 500;  // collect.max_steps: an episode records at most max_steps + 1 states
  int vocab_size = 2504;
  int depth_size = 64, rgb_size = 64;  // the policy's inputs
};
// nullopt when training can use the record `s` (ValidateTrajectory's summary).
std::optional<Refused> CheckRecord(const store::TrajectorySummary& s, const RecordContract& c);
// The refusal kind of a decoder's fault (store::DecodeTrajectory / ValidateTrajectory).
Refusal FromRecordFault(store::RecordFault f);

// The field checks every contract is written with: nullopt when `s` is valid
// UTF-8 of at most `max_bytes` (kText), when `v` is finite and in [lo, hi].
std::optional<Refused> CheckTextField(std::string_view what, std::string_view s, size_t max_bytes);
std::optional<Refused> CheckNumberField(std::string_view what, double v, double lo, double hi,
                                        Refusal kind = Refusal::kNumber);
// The first refusal of a list of checks (callables returning optional<Refused>).
template <class... C>
std::optional<Refused> FirstRefusal(C&&... checks) {
  std::optional<Refused> out;
  ((out ? void() : void(out = checks())), ...);
  return out;
}

}  // namespace law::store
