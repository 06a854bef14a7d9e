// A triangle mesh whose every triangle carries a room id, a category id and a
// colour. Procedural houses fill all three; a loaded Matterport3D/HM3D scene has
// room and category -1 and takes colours from its materials.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "common/geometry/geometry.h"

namespace law::scene {

using geometry::Vec3;
using Rgb = std::array<uint8_t, 3>;

inline constexpr int32_t kNoLabel = -1;

struct TriangleLabel {
  int32_t room = kNoLabel;
  int32_t category = kNoLabel;
  Rgb color = {160, 160, 160};
  bool operator==(const TriangleLabel&) const = default;
};

struct Mesh {
  std::vector<Vec3> positions;
  std::vector<std::array<uint32_t, 3>> triangles;  // counter-clockwise seen from outside
  std::vector<TriangleLabel> labels;               // one per triangle

  size_t num_triangles() const { return triangles.size(); }
  geometry::Aabb Bounds() const;
  Vec3 TriangleNormal(size_t t) const;  // unit normal (zero for a degenerate triangle)

  // An axis-aligned box [lo, hi] with outward faces; each face has its own vertices.
  void AddBox(const Vec3& lo, const Vec3& hi, const TriangleLabel& label);
  // A quad a-b-c-d (counter-clockwise seen from the side it faces).
  void AddQuad(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d, const TriangleLabel& label);
  void Append(const Mesh& other);
};

}  // namespace law::scene
