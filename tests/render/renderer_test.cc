#include "common/render/renderer.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <set>

#include "common/scene/gltf_io.h"
#include "common/scene/house_generator.h"
#include "common/scene/semantics.h"
#include "tests/testing/fixtures.h"

namespace law::render {
namespace {

using geometry::Pose;
using geometry::Vec3;

std::unique_ptr<Renderer> Make(const scene::Mesh& m) {
  auto r = Renderer::Create(m);
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  return std::move(r).value();
}

Pose At(float x, float y, float z, float heading_deg) {
  return Pose{Vec3(x, y, z), geometry::QuatFromHeading(geometry::DegToRad(heading_deg))};
}

TEST(Renderer, DepthOfAWallAtAKnownDistanceWithinOneCentimetre) {
  // Inner face of the north wall at z = -2; the agent at the origin looks along -z.
  auto r = Make(testing::BoxRoom(-2, -2, 2, 2));
  CameraSpec cam;
  cam.width = cam.height = 128;
  std::vector<float> depth(128 * 128);
  std::vector<int32_t> cat(128 * 128);
  ASSERT_TRUE(r->Render(At(0, 0, 0, 0), cam, depth.data(), nullptr, cat.data()).ok());
  // Z-depth, not ray length: every pixel of the central half sees the wall at 2.00 m.
  for (int y = 32; y < 96; ++y)
    for (int x = 32; x < 96; ++x) {
      ASSERT_NEAR(depth[y * 128 + x] * cam.max_depth, 2.0f, 0.01f) << x << "," << y;
      ASSERT_EQ(cat[y * 128 + x], static_cast<int>(scene::Category::kWall));
    }
  // Turn 90 degrees left: the west wall's inner face at x = -2, also 2 m away.
  ASSERT_TRUE(r->Render(At(0.5f, 0, 0, 90), cam, depth.data(), nullptr).ok());
  EXPECT_NEAR(depth[64 * 128 + 64] * cam.max_depth, 2.5f, 0.01f);
}

TEST(Renderer, RgbIsTheTriangleColourWithHeadlightShading) {
  auto r = Make(testing::BoxRoom(-2, -2, 2, 2));  // walls (200, 100, 50)
  CameraSpec cam;
  cam.width = cam.height = 129;  // odd: the centre pixel's ray is the optical axis
  std::vector<uint8_t> rgb(129 * 129 * 3);
  ASSERT_TRUE(r->Render(At(0, 0, 0, 0), cam, nullptr, rgb.data()).ok());
  const uint8_t* c = &rgb[(64 * 129 + 64) * 3];
  // Facing the wall: cos = 1, shade = (0.35 + 0.65) * (1 - 0.025 * 2) = 0.95.
  EXPECT_NEAR(c[0], 190, 1);
  EXPECT_NEAR(c[1], 95, 1);
  EXPECT_NEAR(c[2], 47, 1);
}

TEST(Renderer, MissesAndFarHitsClipToMaxDepth) {
  scene::Mesh m;
  testing::AddFloor(&m, -20, -20, 20, 20);
  m.AddBox({-20, 0, -15.1f}, {20, 3, -15}, {});  // wall 15 m away, past max_depth 10
  auto r = Make(m);
  CameraSpec cam;
  cam.width = cam.height = 64;
  std::vector<float> depth(64 * 64);
  std::vector<uint8_t> rgb(64 * 64 * 3, 7);
  ASSERT_TRUE(r->Render(At(0, 0, 0, 0), cam, depth.data(), rgb.data()).ok());
  EXPECT_FLOAT_EQ(depth[5 * 64 + 32], 1.0f);  // above the wall top: a miss
  EXPECT_EQ(rgb[(5 * 64 + 32) * 3], 0);
  EXPECT_FLOAT_EQ(depth[31 * 64 + 32], 1.0f);  // the wall at 15 m, clipped
  EXPECT_LT(depth[63 * 64 + 32], 0.2f);        // the floor just ahead
}

TEST(Renderer, EveryPacketModeMatchesTheSingleRayLoop) {
  scene::HouseOptions o;
  o.seed = 3;
  auto house = scene::GenerateHouse(o);
  ASSERT_TRUE(house.ok());
  auto r = Make(house->mesh);
  for (auto [w, h] : {std::pair{128, 128}, std::pair{37, 23}}) {
    CameraSpec cam;
    cam.width = w;
    cam.height = h;
    const size_t n = static_cast<size_t>(w) * h;
    std::vector<float> d_ref(n), d(n);
    std::vector<uint8_t> c_ref(n * 3), c(n * 3);
    Pose pose = At(0.3f, 0.2f, 0.4f, 37);
    ASSERT_TRUE(r->Render(pose, cam, d_ref.data(), c_ref.data(), nullptr, TraceMode::kSingle).ok());
    for (TraceMode mode : {TraceMode::kPacket4, TraceMode::kPacket8, TraceMode::kPacket16}) {
      std::fill(d.begin(), d.end(), -1.0f);
      ASSERT_TRUE(r->Render(pose, cam, d.data(), c.data(), nullptr, mode).ok());
      int rgb_off = 0;
      for (size_t i = 0; i < n; ++i) {
        ASSERT_NEAR(d[i], d_ref[i], 1e-4f) << "pixel " << i << " mode " << static_cast<int>(mode);
        for (int k = 0; k < 3; ++k) rgb_off += std::abs(c[i * 3 + k] - c_ref[i * 3 + k]) > 1;
      }
      EXPECT_EQ(rgb_off, 0);
    }
  }
}

TEST(Renderer, PlaneFromHabitatTestAssetsHasTheFloorDepthOfEveryRow) {
  // plane.glb (habitat-sim's test assets, z-up): 200 m x 200 m, at y = 0 once
  // read with --up-axis z. The camera is 1.25 m above the origin with a 90-degree
  // field of view on 128x128 (focal length 64 px): the pixel row whose centre is
  // v px below the image centre sees the floor at z-depth 1.25 * 64 / v, and
  // every row above the centre sees nothing (depth 1, RGB black).
  scene::LoadOptions o;
  o.up_axis = 'z';
  auto plane = scene::LoadScene(testing::ThirdPartyScenePath("plane.glb"), o);
  ASSERT_TRUE(plane.ok()) << plane.status().ToString();
  auto r = Make(plane->mesh);
  CameraSpec cam;
  cam.width = cam.height = 128;
  std::vector<float> depth(128 * 128);
  std::vector<uint8_t> rgb(128 * 128 * 3);
  ASSERT_TRUE(r->Render(At(0, 0, 0, 30), cam, depth.data(), rgb.data()).ok());
  std::set<std::array<uint8_t, 3>> colours;
  for (int y = 0; y < 128; ++y) {
    const float v = y + 0.5f - 64.0f;
    for (int x = 0; x < 128; ++x) {
      const int i = y * 128 + x;
      if (v < 0) {
        ASSERT_EQ(depth[i], 1.0f) << x << "," << y;
        ASSERT_EQ(rgb[i * 3] + rgb[i * 3 + 1] + rgb[i * 3 + 2], 0) << x << "," << y;
      } else if (1.25f * 64.0f / v < cam.max_depth - 0.1f) {
        ASSERT_NEAR(depth[i] * cam.max_depth, 1.25f * 64.0f / v, 0.005f) << x << "," << y;
        colours.insert({rgb[i * 3], rgb[i * 3 + 1], rgb[i * 3 + 2]});
      }
    }
  }
  // One material, but shaded by angle and distance: not one flat colour.
  EXPECT_GE(colours.size(), 32u);
}

TEST(Renderer, BadPosesAndCamerasAreRejected) {
  auto r = Make(testing::BoxRoom(-2, -2, 2, 2));
  CameraSpec cam;
  std::vector<float> depth(128 * 128);
  const float nan = std::nanf("");
  EXPECT_EQ(r->Render(At(nan, 0, 0, 0), cam, depth.data(), nullptr).code(), core::StatusCode::kInvalidArgument);
  Pose bad_rot{Vec3::Zero(), geometry::Quat(nan, 0, 0, 0)};
  EXPECT_EQ(r->Render(bad_rot, cam, depth.data(), nullptr).code(), core::StatusCode::kInvalidArgument);
  cam.hfov_deg = 180;
  EXPECT_EQ(r->Render(At(0, 0, 0, 0), cam, depth.data(), nullptr).code(), core::StatusCode::kInvalidArgument);
  cam = CameraSpec{};
  cam.width = 0;
  EXPECT_EQ(r->Render(At(0, 0, 0, 0), cam, depth.data(), nullptr).code(), core::StatusCode::kInvalidArgument);
  EXPECT_EQ(Renderer::Create(scene::Mesh{}).status().code(), core::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace law::render
