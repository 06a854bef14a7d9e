#include "common/viz/topdown_map.h"

#include <algorithm>
#include <cmath>

namespace law::viz {
namespace {

using geometry::Vec3;
using image::Point2;
using image::Rgb;

std::vector<float> FloorHeights(const scene::Scene& s, const geometry::Aabb& b) {
  std::vector<float> ys;
  if (s.semantics) {
    for (const auto& r : s.semantics->rooms)
      if (std::none_of(ys.begin(), ys.end(), [&](float y) { return std::fabs(y - r.floor_y) < 0.5f; }))
        ys.push_back(r.floor_y);
    std::sort(ys.begin(), ys.end());
  }
  if (ys.empty()) ys.push_back(b.min.y());
  return ys;
}

int PanelSize(float extent, const MapOptions& o) {
  return static_cast<int>(std::ceil((extent + 2 * o.margin_m) * o.pixels_per_meter));
}

}  // namespace

TopDownMap::TopDownMap(const scene::Scene& scene, const nav::NavMesh* nav, const MapOptions& options)
    : scene_(scene),
      opt_(options),
      bounds_(scene.mesh.Bounds()),
      floor_y_(FloorHeights(scene, bounds_)),
      panel_w_(PanelSize(bounds_.Size().x(), options)),
      panel_h_(PanelSize(bounds_.Size().z(), options)),
      canvas_(panel_w_ * static_cast<int>(floor_y_.size()) + options.side_panel_px,
              std::max(panel_h_, options.side_panel_px > 0 ? 480 : 0), {250, 250, 250}) {
  for (int f = 0; f < num_floors(); ++f) DrawFloor(f, nav);
}

int TopDownMap::FloorOf(float y) const {
  int best = 0;
  for (int f = 1; f < num_floors(); ++f)
    if (y >= floor_y_[f] - 0.3f) best = f;
  return best;
}

Point2 TopDownMap::ToPixel(const Vec3& p) const {
  int f = FloorOf(p.y());
  return {f * panel_w_ + (p.x() - bounds_.min.x() + opt_.margin_m) * opt_.pixels_per_meter,
          (p.z() - bounds_.min.z() + opt_.margin_m) * opt_.pixels_per_meter};
}

void TopDownMap::DrawFloor(int f, const nav::NavMesh* nav) {
  const float y0 = floor_y_[f];
  const float y1 = f + 1 < num_floors() ? floor_y_[f + 1] : INFINITY;
  auto px = [&](float x, float z) { return ToPixel(Vec3(x, y0 + 0.01f, z)); };
  const auto& mesh = scene_.mesh;
  // Floors: every upward triangle of this storey, in its colour.
  for (size_t t = 0; t < mesh.num_triangles(); ++t) {
    const auto& tri = mesh.triangles[t];
    Vec3 c = (mesh.positions[tri[0]] + mesh.positions[tri[1]] + mesh.positions[tri[2]]) / 3.0f;
    if (c.y() < y0 - 0.05f || c.y() >= y1 - 0.05f) continue;
    Vec3 n = mesh.TriangleNormal(t);
    const int cat = mesh.labels[t].category;
    bool is_floor = cat == static_cast<int>(scene::Category::kFloor) || (cat < 0 && n.y() > 0.7f && c.y() < y0 + 0.3f);
    if (!is_floor) continue;
    std::vector<Point2> poly;
    for (uint32_t v : tri) poly.push_back(px(mesh.positions[v].x(), mesh.positions[v].z()));
    auto col = mesh.labels[t].color;
    Rgb light = {static_cast<uint8_t>(155 + col[0] * 0.39), static_cast<uint8_t>(155 + col[1] * 0.39),
                 static_cast<uint8_t>(155 + col[2] * 0.39)};
    canvas_.FillPolygon(poly, light);
  }
  if (nav && opt_.draw_navmesh) {
    auto tris = nav->Triangles();
    for (size_t i = 0; i + 2 < tris.size(); i += 3) {
      float cy = (tris[i].y() + tris[i + 1].y() + tris[i + 2].y()) / 3;
      if (FloorOf(cy) != f) continue;
      canvas_.FillPolygon(
          {px(tris[i].x(), tris[i].z()), px(tris[i + 1].x(), tris[i + 1].z()), px(tris[i + 2].x(), tris[i + 2].z())},
          {60, 170, 230}, 0.28f);
    }
  }
  // Objects, stairs and walls by their top faces, lowest first so taller ones
  // cover lower ones; an unlabelled mesh's walls as outlines of vertical faces.
  std::vector<std::pair<float, size_t>> order;
  for (size_t t = 0; t < mesh.num_triangles(); ++t) {
    const int cat = mesh.labels[t].category;
    if (cat == static_cast<int>(scene::Category::kFloor) || cat == static_cast<int>(scene::Category::kCeiling))
      continue;
    if (cat > static_cast<int>(scene::Category::kStairs) && !opt_.draw_objects) continue;
    const auto& tri = mesh.triangles[t];
    Vec3 c = (mesh.positions[tri[0]] + mesh.positions[tri[1]] + mesh.positions[tri[2]]) / 3.0f;
    // Top faces sit at or above their floor; a storey's wall tops reach the next floor.
    if (c.y() <= y0 || c.y() > y1 + 0.005f) continue;
    order.emplace_back(c.y(), t);
  }
  std::sort(order.begin(), order.end());
  for (const auto& [cy, t] : order) {
    const auto& tri = mesh.triangles[t];
    const int cat = mesh.labels[t].category;
    const Vec3 n = mesh.TriangleNormal(t);
    std::vector<Point2> poly;
    for (uint32_t v : tri) poly.push_back(px(mesh.positions[v].x(), mesh.positions[v].z()));
    if (cat >= 0) {
      if (n.y() < 0.5f) continue;
      canvas_.FillPolygon(poly,
                          cat == static_cast<int>(scene::Category::kWall) ? Rgb{40, 40, 45} : mesh.labels[t].color);
    } else if (std::fabs(n.y()) < 0.3f && cy > y0 + 1.0f) {
      canvas_.Polyline({poly[0], poly[1], poly[2], poly[0]}, 1.5f, {40, 40, 45});
    }
  }
  if (!scene_.semantics || !opt_.draw_labels) return;
  const auto& sem = *scene_.semantics;
  for (const auto& d : sem.doors) {
    if (FloorOf(d.position.y()) != f) continue;
    Vec3 a = d.position, b = d.position;
    (d.axis == 0 ? a.x() : a.z()) -= d.width / 2;
    (d.axis == 0 ? b.x() : b.z()) += d.width / 2;
    canvas_.Line(ToPixel(a), ToPixel(b), 5.0f, {230, 140, 20});
  }
  for (const auto& r : sem.rooms) {
    if (r.floor != f || r.polygon.empty()) continue;
    float cx = 0, cz = 0;
    for (const auto& p : r.polygon) {
      cx += p.x();
      cz += p.y();
    }
    cx /= r.polygon.size();
    cz /= r.polygon.size();
    std::string label = r.name + " " + std::to_string(r.id);
    const float size = std::max(12.0f, opt_.pixels_per_meter * 0.38f);
    Point2 c = px(cx, cz);
    float w = canvas_.TextWidth(label, size);
    canvas_.FillPolygon({{c.x - w / 2 - 3, c.y - size / 2 - 2},
                         {c.x + w / 2 + 3, c.y - size / 2 - 2},
                         {c.x + w / 2 + 3, c.y + size / 2 + 3},
                         {c.x - w / 2 - 3, c.y + size / 2 + 3}},
                        {255, 255, 255}, 0.75f);
    canvas_.Text({c.x - w / 2, c.y - size / 2}, label, size, {20, 20, 20});
  }
  if (num_floors() > 1) canvas_.Text({f * panel_w_ + 6.0f, 4.0f}, "floor " + std::to_string(f), 18, {0, 0, 0});
}

void TopDownMap::DrawPath(const std::vector<Vec3>& pts, Rgb color, float thickness) {
  // One polyline per floor panel: a path that changes floors is not drawn across panels.
  std::vector<Point2> px;
  int floor = pts.empty() ? 0 : FloorOf(pts.front().y());
  for (const auto& p : pts) {
    if (FloorOf(p.y()) != floor) {
      canvas_.Polyline(px, thickness, color);
      px.clear();
      floor = FloorOf(p.y());
    }
    px.push_back(ToPixel(p));
  }
  canvas_.Polyline(px, thickness, color);
}

void TopDownMap::DrawMarker(const Vec3& p, Rgb color, float radius_px) { canvas_.Disc(ToPixel(p), radius_px, color); }

void TopDownMap::DrawText(Point2 px, const std::string& text, float size, Rgb color) {
  canvas_.Text(px, text, size, color);
}

float TopDownMap::DrawPanelText(float y, const std::string& text, float size, Rgb color) {
  const float x0 = static_cast<float>(panel_w_ * num_floors() + 10);
  const float width = static_cast<float>(opt_.side_panel_px - 20);
  std::string line, word;
  auto flush = [&] {
    if (line.empty()) return;
    canvas_.Text({x0, y}, line, size, color);
    y += size * 1.25f;
    line.clear();
  };
  for (size_t i = 0; i <= text.size(); ++i) {
    if (i == text.size() || text[i] == ' ') {
      std::string candidate = line.empty() ? word : line + " " + word;
      if (!line.empty() && canvas_.TextWidth(candidate, size) > width) {
        flush();
        line = word;
      } else {
        line = candidate;
      }
      word.clear();
    } else {
      word.push_back(text[i]);
    }
  }
  flush();
  return y;
}

}  // namespace law::viz
