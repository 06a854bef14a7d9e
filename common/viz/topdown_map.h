// Top-down maps of a scene: rooms (filled, named), walls, doors, objects and the
// navmesh, one panel per floor side by side; paths and markers can be drawn over.
#pragma once

#include <string>
#include <vector>

#include "common/image/canvas.h"
#include "common/nav/navmesh.h"
#include "common/scene/scene.h"

namespace law::viz {

struct MapOptions {
  float pixels_per_meter = 40.0f;
  float margin_m = 0.8f;
  bool draw_navmesh = true;
  bool draw_objects = true;
  bool draw_labels = true;
  int side_panel_px = 0;  // blank panel right of the map for text (instructions, legends)
};

class TopDownMap {
 public:
  // `nav` may be null. The scene must outlive the map.
  TopDownMap(const scene::Scene& scene, const nav::NavMesh* nav, const MapOptions& options = {});

  image::Canvas& canvas() { return canvas_; }
  int num_floors() const { return static_cast<int>(floor_y_.size()); }
  // Pixel of a world point, in the panel of the floor nearest to its height.
  image::Point2 ToPixel(const geometry::Vec3& p) const;
  void DrawPath(const std::vector<geometry::Vec3>& pts, image::Rgb color, float thickness);
  void DrawMarker(const geometry::Vec3& p, image::Rgb color, float radius_px);
  void DrawText(image::Point2 px, const std::string& text, float size, image::Rgb color);
  // Text wrapped to the side panel's width, starting `y` pixels from its top;
  // returns the y below the last line.
  float DrawPanelText(float y, const std::string& text, float size, image::Rgb color);
  core::Status Save(const std::string& png_path) const { return image::WritePng(png_path, canvas_.image()); }

 private:
  int FloorOf(float y) const;
  void DrawFloor(int f, const nav::NavMesh* nav);

  const scene::Scene& scene_;
  MapOptions opt_;
  geometry::Aabb bounds_;
  std::vector<float> floor_y_;
  int panel_w_ = 0, panel_h_ = 0;
  image::Canvas canvas_;
};

}  // namespace law::viz
