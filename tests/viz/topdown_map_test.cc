#include "common/viz/topdown_map.h"

#include <gtest/gtest.h>

#include "common/scene/house_generator.h"

namespace law::viz {
namespace {

TEST(TopDownMap, PanelsPerFloorAndPixelsLandInTheirRooms) {
  scene::HouseOptions o;
  o.seed = 4;
  o.floors = 2;
  auto s = scene::GenerateHouse(o);
  ASSERT_TRUE(s.ok());
  auto nav = nav::NavMesh::Build(s->mesh);
  ASSERT_TRUE(nav.ok());
  MapOptions mo;
  mo.pixels_per_meter = 20;
  TopDownMap map(*s, nav->get(), mo);
  EXPECT_EQ(map.num_floors(), 2);
  const auto bounds = s->mesh.Bounds();
  const int panel_w = static_cast<int>(std::ceil((bounds.Size().x() + 2 * mo.margin_m) * mo.pixels_per_meter));
  EXPECT_EQ(map.canvas().image().width, 2 * panel_w);
  // A point on the upper floor maps into the second panel, the same (x, z) below into the first.
  geometry::Vec3 p(bounds.Center().x(), 3.2f, bounds.Center().z());
  auto up = map.ToPixel(p);
  p.y() = 0.2f;
  auto down = map.ToPixel(p);
  EXPECT_NEAR(up.x - down.x, panel_w, 1e-3);
  EXPECT_NEAR(up.y, down.y, 1e-3);
  // Drawing a marker changes exactly the pixels around it.
  auto before = map.canvas().image().pixels;
  map.DrawMarker(p, {255, 0, 0}, 3);
  const uint8_t* c = map.canvas().image().At(static_cast<int>(down.x), static_cast<int>(down.y));
  EXPECT_EQ(c[0], 255);
  EXPECT_EQ(c[1], 0);
  EXPECT_NE(before, map.canvas().image().pixels);
}

}  // namespace
}  // namespace law::viz
