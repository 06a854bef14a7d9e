// An R2R-like navigation graph of panorama nodes for a house: nodes about 2 m
// apart in every room and one in every doorway, edges where the straight segment
// between two nodes is navigable. Only the largest connected part is kept.
#pragma once

#include <vector>

#include "common/nav/navmesh.h"
#include "common/scene/semantics.h"

namespace law::datagen {

struct NavNode {
  geometry::Vec3 position;  // on the navmesh
  int room = -1;            // room id, -1 for a doorway node
  int door = -1;            // door id for a doorway node
};

class NavGraph {
 public:
  static NavGraph Build(const scene::SceneSemantics& sem, const nav::NavMesh& nav, float spacing = 2.0f);

  int size() const { return static_cast<int>(nodes_.size()); }
  const NavNode& node(int i) const { return nodes_[i]; }
  const std::vector<NavNode>& nodes() const { return nodes_; }
  const std::vector<std::pair<int, float>>& neighbours(int i) const { return adj_[i]; }
  int num_edges() const;
  // Shortest node sequence from a to b (both included); empty if none.
  std::vector<int> Route(int a, int b) const;
  float RouteLength(int a, int b) const { return dist_[a * size() + b]; }

 private:
  void AllPairs();
  std::vector<NavNode> nodes_;
  std::vector<std::vector<std::pair<int, float>>> adj_;
  std::vector<float> dist_;  // all-pairs graph distances
  std::vector<int> next_;    // next hop on the shortest route
};

}  // namespace law::datagen
