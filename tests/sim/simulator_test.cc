#include "common/sim/simulator.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/scene/house_generator.h"
#include "common/sim/vec_env.h"
#include "tests/testing/fixtures.h"

namespace law::sim {
namespace {

using geometry::Pose;
using geometry::Vec3;

std::shared_ptr<const World> OpenRoom() {
  scene::Scene s;
  s.mesh = testing::BoxRoom(-5, -5, 5, 5);
  auto w = World::FromScene(std::move(s));
  EXPECT_TRUE(w.ok()) << w.status().ToString();
  return std::move(w).value();
}

std::shared_ptr<const World> HouseWorld(uint64_t seed) {
  scene::HouseOptions o;
  o.seed = seed;
  auto w = World::FromScene(std::move(scene::GenerateHouse(o)).value());
  EXPECT_TRUE(w.ok()) << w.status().ToString();
  return std::move(w).value();
}

SimConfig SmallCamera() {
  SimConfig c;
  c.camera.width = c.camera.height = 32;
  return c;
}

TEST(Simulator, TwentyFourLeftTurnsReturnTheStartHeading) {
  Simulator sim(OpenRoom(), SmallCamera());
  const float start = geometry::DegToRad(20);
  ASSERT_TRUE(sim.Reset({Vec3::Zero(), geometry::QuatFromHeading(start)}).ok());
  for (int i = 1; i <= 24; ++i) {
    auto r = sim.Step(Action::kTurnLeft);
    ASSERT_TRUE(r.ok());
    float expect = geometry::WrapAngle(start + i * geometry::DegToRad(15));
    EXPECT_NEAR(geometry::WrapAngle(geometry::HeadingFromQuat(sim.pose().rotation) - expect), 0, 1e-4) << i;
  }
  EXPECT_NEAR(geometry::WrapAngle(geometry::HeadingFromQuat(sim.pose().rotation) - start), 0, 1e-4);
  // And right turns undo left turns.
  ASSERT_TRUE(sim.Step(Action::kTurnRight).ok());
  EXPECT_NEAR(geometry::WrapAngle(geometry::HeadingFromQuat(sim.pose().rotation) - (start - geometry::DegToRad(15))), 0,
              1e-4);
}

TEST(Simulator, ForwardMovesAQuarterMetreAlongTheHeading) {
  Simulator sim(OpenRoom(), SmallCamera());
  ASSERT_TRUE(sim.Reset({Vec3::Zero(), geometry::QuatFromHeading(geometry::DegToRad(90))}).ok());
  Vec3 p0 = sim.pose().position;
  auto r = sim.Step(Action::kMoveForward);
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->collided);
  Vec3 d = sim.pose().position - p0;
  EXPECT_NEAR(d.x(), -0.25f, 1e-3);  // heading 90 looks along -x
  EXPECT_NEAR(d.z(), 0.0f, 1e-3);
}

TEST(Simulator, WalkingIntoAWallCollidesAndStaysOnTheNavmesh) {
  Simulator sim(OpenRoom(), SmallCamera());
  ASSERT_TRUE(sim.Reset({Vec3(0, 0, -4), geometry::QuatFromHeading(0)}).ok());
  int collisions = 0;
  for (int i = 0; i < 10; ++i) {
    auto r = sim.Step(Action::kMoveForward);
    ASSERT_TRUE(r.ok());
    collisions += r->collided;
    EXPECT_TRUE(sim.world().navmesh().IsNavigable(sim.pose().position));
  }
  EXPECT_GE(collisions, 6);  // wall face at z = -5, eroded to -4.9: after 3-4 steps every step collides
  EXPECT_NEAR(sim.pose().position.z(), -4.9f, 0.06f);
}

TEST(Simulator, StopEndsTheEpisodeAndStepLimitIsEnforced) {
  Simulator sim(OpenRoom(), SmallCamera());
  ASSERT_TRUE(sim.Reset({Vec3::Zero(), geometry::Quat::Identity()}).ok());
  auto r = sim.Step(Action::kStop);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->stopped);
  EXPECT_TRUE(r->done);
  EXPECT_FALSE(sim.Step(Action::kTurnLeft).ok());  // after done

  SimConfig c = SmallCamera();
  c.render_rgb = c.render_depth = false;
  Simulator limited(OpenRoom(), c);
  ASSERT_TRUE(limited.Reset({Vec3::Zero(), geometry::Quat::Identity()}).ok());
  for (int i = 1; i <= 500; ++i) {
    auto s = limited.Step(Action::kTurnLeft);
    ASSERT_TRUE(s.ok());
    EXPECT_EQ(s->steps, i);
    EXPECT_EQ(s->done, i == 500);
    EXPECT_FALSE(s->stopped);
  }
  auto after = limited.Step(Action::kTurnLeft);
  EXPECT_EQ(after.status().code(), core::StatusCode::kInvalidArgument);
}

TEST(Simulator, BadResetsAreRejected) {
  Simulator sim(OpenRoom(), SmallCamera());
  EXPECT_FALSE(sim.Step(Action::kMoveForward).ok());  // before reset
  const float nan = std::nanf("");
  EXPECT_EQ(sim.Reset({Vec3(nan, 0, 0), geometry::Quat::Identity()}).code(), core::StatusCode::kInvalidArgument);
  EXPECT_EQ(sim.Reset({Vec3(0, 0, 0), geometry::Quat(0, 0, 0, 0)}).code(), core::StatusCode::kInvalidArgument);
  auto off = sim.Reset({Vec3(40, 0, 40), geometry::Quat::Identity()});
  EXPECT_EQ(off.code(), core::StatusCode::kNotFound);
  EXPECT_EQ(sim.Step(static_cast<Action>(9)).status().code(), core::StatusCode::kInvalidArgument);
}

TEST(VecEnv, BatchMatchesIndependentSimulators) {
  auto world = HouseWorld(2);
  SimConfig c = SmallCamera();
  const int k = 4;
  VecEnv env(std::vector<std::shared_ptr<const World>>(k, world), c, 2);
  std::vector<Simulator> solo;
  core::Rng rng(5);
  for (int i = 0; i < k; ++i) {
    Pose start{world->navmesh().RandomNavigablePoint(rng), geometry::QuatFromHeading(static_cast<float>(i))};
    ASSERT_TRUE(env.Reset(i, start).ok());
    solo.emplace_back(world, c);
    ASSERT_TRUE(solo.back().Reset(start).ok());
  }
  const size_t px = 32 * 32;
  std::vector<float> depth(px);
  std::vector<uint8_t> rgb(px * 3);
  for (int t = 0; t < 60; ++t) {
    std::vector<Action> actions(k);
    for (auto& a : actions) a = static_cast<Action>(rng.UniformInt(1, 3));
    ASSERT_TRUE(env.Step(actions).ok());
    for (int i = 0; i < k; ++i) {
      ASSERT_TRUE(solo[i].Step(actions[i], {depth.data(), rgb.data()}).ok());
      ASSERT_EQ(env.sim(i).pose().position, solo[i].pose().position);
      ASSERT_EQ(std::vector<float>(env.depth(i), env.depth(i) + px), depth);
      ASSERT_EQ(std::vector<uint8_t>(env.rgb(i), env.rgb(i) + px * 3), rgb);
    }
  }
  EXPECT_EQ(env.depth_batch().size(), k * px);
  EXPECT_FALSE(env.Step(std::vector<Action>(k - 1)).ok());
}

}  // namespace
}  // namespace law::sim
