#include "common/scene/mesh.h"

namespace law::scene {

geometry::Aabb Mesh::Bounds() const {
  geometry::Aabb box;
  for (const auto& p : positions) box.Extend(p);
  return box;
}

Vec3 Mesh::TriangleNormal(size_t t) const {
  const auto& tri = triangles[t];
  Vec3 n = (positions[tri[1]] - positions[tri[0]]).cross(positions[tri[2]] - positions[tri[0]]);
  float len = n.norm();
  return len > 0 ? Vec3(n / len) : Vec3::Zero();
}

void Mesh::AddQuad(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d, const TriangleLabel& label) {
  auto base = static_cast<uint32_t>(positions.size());
  positions.insert(positions.end(), {a, b, c, d});
  triangles.push_back({base, base + 1, base + 2});
  triangles.push_back({base, base + 2, base + 3});
  labels.push_back(label);
  labels.push_back(label);
}

void Mesh::AddBox(const Vec3& lo, const Vec3& hi, const TriangleLabel& label) {
  const float x0 = lo.x(), y0 = lo.y(), z0 = lo.z(), x1 = hi.x(), y1 = hi.y(), z1 = hi.z();
  AddQuad({x0, y1, z0}, {x0, y1, z1}, {x1, y1, z1}, {x1, y1, z0}, label);  // +y (top)
  AddQuad({x0, y0, z0}, {x1, y0, z0}, {x1, y0, z1}, {x0, y0, z1}, label);  // -y
  AddQuad({x1, y0, z0}, {x1, y1, z0}, {x1, y1, z1}, {x1, y0, z1}, label);  // +x
  AddQuad({x0, y0, z0}, {x0, y0, z1}, {x0, y1, z1}, {x0, y1, z0}, label);  // -x
  AddQuad({x0, y0, z1}, {x1, y0, z1}, {x1, y1, z1}, {x0, y1, z1}, label);  // +z
  AddQuad({x0, y0, z0}, {x0, y1, z0}, {x1, y1, z0}, {x1, y0, z0}, label);  // -z
}

void Mesh::Append(const Mesh& other) {
  auto base = static_cast<uint32_t>(positions.size());
  positions.insert(positions.end(), other.positions.begin(), other.positions.end());
  for (const auto& t : other.triangles) triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  labels.insert(labels.end(), other.labels.begin(), other.labels.end());
}

}  // namespace law::scene
