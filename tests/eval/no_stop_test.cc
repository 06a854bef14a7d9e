// How the episodes without a STOP end, from hand-built walks.
#include <gtest/gtest.h>

#include "common/eval/evaluator.h"

namespace law::eval {
namespace {

// A walk: `moves` forward steps of 0.25 m along x, then `still` steps of
// `tail` actions that leave the agent where it is.
EpisodeResult Walk(int moves, int still, std::vector<int> tail, bool stopped = false) {
  EpisodeResult r;
  r.stopped = stopped;
  r.positions = {geometry::Vec3::Zero()};
  for (int i = 0; i < moves; ++i) {
    r.positions.push_back(geometry::Vec3(0.25f * (i + 1), 0, 0));
    r.actions.push_back(1);
  }
  for (int i = 0; i < still; ++i) {
    r.positions.push_back(r.positions.back());
    r.actions.push_back(tail[i % tail.size()]);
  }
  return r;
}

TEST(NoStopEnds, ClassifiesWhatTheAgentDidOnceItLastMoved) {
  std::vector<EpisodeResult> rs = {
      Walk(10, 1, {0}, /*stopped=*/true),  // a STOP: not counted
      Walk(5, 60, {2, 3}),                 // left, right, left, ... in place
      Walk(5, 50, {3}),                    // spinning right for exactly 50 steps
      Walk(8, 70, {1}),                    // forward into a wall
      Walk(2, 60, {1, 1, 2}),              // both
      Walk(100, 0, {1}),                   // still moving at the end
      Walk(10, 49, {2, 3}),                // one step short of stuck
  };
  EpisodeResult failed = Walk(3, 60, {2, 3});
  failed.status = core::Status::Unavailable("unreachable");
  rs.push_back(failed);  // errors are left out
  EpisodeResult no_actions = Walk(3, 60, {2, 3});
  no_actions.actions.clear();
  rs.push_back(no_actions);  // so are results written before actions were recorded
  const NoStopEnds e = CountNoStopEnds(rs);
  EXPECT_EQ(e.episodes, 7);
  EXPECT_EQ(e.no_stop, 6);
  EXPECT_EQ(e.turning, 2);
  EXPECT_EQ(e.pressing_forward, 1);
  EXPECT_EQ(e.both, 1);
  EXPECT_EQ(e.moving, 2);
  EXPECT_EQ(NoStopLine(e),
            "no STOP: 6 of 7 episodes; stuck 50+ steps turning in place 2, pressing forward 1, both 1; moving 2");
  const auto s = NoStopSummary(e);
  EXPECT_DOUBLE_EQ(s.at("no_stop"), 6.0 / 7);
  EXPECT_DOUBLE_EQ(s.at("no_stop_turning"), 2.0 / 7);
  EXPECT_DOUBLE_EQ(s.at("no_stop_pressing_forward"), 1.0 / 7);
  // A shorter threshold calls the 49-step tail stuck too.
  EXPECT_EQ(CountNoStopEnds(rs, 49).turning, 3);
  EXPECT_TRUE(NoStopSummary(NoStopEnds{}).empty());
}

}  // namespace
}  // namespace law::eval
