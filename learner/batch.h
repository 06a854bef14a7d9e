// Record -> training batch: the learner's view of a stored trajectory.
#pragma once

#include "common/policy/policy.h"
#include "common/store/trajectory.h"

namespace law::learner {

// Per step: the observation, the previous taken action, the oracle label(s) and
// the progress target. The second label is kept only if every step has one.
policy::EpisodeData ToEpisodeData(const store::TrajectoryRecord& t);

}  // namespace law::learner
