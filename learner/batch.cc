#include "learner/batch.h"

namespace law::learner {

policy::EpisodeData ToEpisodeData(const store::TrajectoryRecord& t) {
  policy::EpisodeData e;
  e.tokens = t.instruction_tokens;
  e.steps = static_cast<int>(t.steps.size());
  bool second = !t.steps.empty();
  for (const auto& s : t.steps) second &= s.oracle_action_2 >= 0;
  for (const auto& s : t.steps) {
    e.depth.insert(e.depth.end(), s.depth.begin(), s.depth.end());
    e.rgb.insert(e.rgb.end(), s.rgb.begin(), s.rgb.end());
    e.prev_action.push_back(s.prev_action);
    e.oracle_action.push_back(s.oracle_action);
    if (second) e.oracle_action_2.push_back(s.oracle_action_2);
    e.progress.push_back(s.progress);
  }
  return e;
}

}  // namespace law::learner
