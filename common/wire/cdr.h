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

}  // namespace law::wire
