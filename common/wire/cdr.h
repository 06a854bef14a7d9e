// The learner's in-place view of a trajectory sample: its serialized CDR
// (idl/law_wire.idl's @final Trajectory) parsed where it lies in DDS's receive
// buffer, without Cyclone's deserialisation into a copy. Needs no DDS runtime.
#pragma once

#include <cstdint>
#include <string_view>

#include "common/core/status.h"

namespace law::wire {

// A trajectory sample read where it lies in DDS's receive buffer: its fields,
// and `record` a view of the bytes (no deserialisation into a law_wire_Trajectory,
// which would copy the ~1 MB record once more).
struct TrajectoryView {
  uint32_t actor_id = 0;
  uint64_t run_id = 0, seq = 0, policy_version = 0;
  uint32_t iteration = 0;
  std::string_view record;
};
// Parses the serialized law_wire_Trajectory (idl/law_wire.idl, @final): the 4-byte
// encapsulation header, then XCDR1 (8-byte alignment) or XCDR2 (4-byte), either
// byte order. An error names what does not fit.
core::Result<TrajectoryView> ParseTrajectoryCdr(std::string_view cdr);

// Whether Cyclone may deserialise `cdr` (a serialized sample, from its 4-byte
// encapsulation header on) into a sample: only XCDR1 (CDR_BE 0x0000, CDR_LE
// 0x0001), what the service's writers write. Every other encoding is refused
// before Cyclone's deserialiser sees it: for XCDR2 big-endian (0x0006) that
// deserialiser (0.10.2) reads 256 bytes past its buffer on an Ack the fuzzer
// found (tests/fuzz/corpus/ack/regress-xcdr2-be-overread). `what`: the sample's topic.
core::Status CheckDeserialisable(std::string_view cdr, std::string_view what);

}  // namespace law::wire
