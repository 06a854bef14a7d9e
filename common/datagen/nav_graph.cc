#include "common/datagen/nav_graph.h"

#include <algorithm>
#include <cmath>
#include <deque>

namespace law::datagen {

using geometry::Vec3;

namespace {

// A navmesh point of the main island at (x, z) on the floor at height y, if any
// (moving up to 0.6 m off a spot covered by furniture).
bool FindSpot(const nav::NavMesh& nav, float x, float y, float z, Vec3* out) {
  const float offsets[][2] = {{0, 0},       {0.4f, 0},      {-0.4f, 0},    {0, 0.4f},    {0, -0.4f},
                              {0.6f, 0.6f}, {-0.6f, -0.6f}, {0.6f, -0.6f}, {-0.6f, 0.6f}};
  for (const auto& o : offsets) {
    auto s = nav.Snap(Vec3(x + o[0], y + 0.2f, z + o[1]), 0.15f);
    if (!s.ok() || nav.IslandId(*s) != 0) continue;
    if (std::fabs(s->x() - (x + o[0])) > 0.2f || std::fabs(s->z() - (z + o[1])) > 0.2f) continue;
    *out = *s;
    return true;
  }
  return false;
}

}  // namespace

NavGraph NavGraph::Build(const scene::SceneSemantics& sem, const nav::NavMesh& nav, float spacing) {
  NavGraph g;
  auto far_enough = [&](const Vec3& p) {
    for (const auto& n : g.nodes_)
      if ((n.position - p).norm() < 0.9f) return false;
    return true;
  };
  for (const auto& d : sem.doors) {
    Vec3 p;
    if (FindSpot(nav, d.position.x(), d.position.y(), d.position.z(), &p) && far_enough(p))
      g.nodes_.push_back({p, -1, d.id});
  }
  for (const auto& r : sem.rooms) {
    float x0 = INFINITY, x1 = -INFINITY, z0 = INFINITY, z1 = -INFINITY;
    for (const auto& q : r.polygon) {
      x0 = std::min(x0, q.x());
      x1 = std::max(x1, q.x());
      z0 = std::min(z0, q.y());
      z1 = std::max(z1, q.y());
    }
    x0 += 0.6f;
    x1 -= 0.6f;
    z0 += 0.6f;
    z1 -= 0.6f;
    if (x1 < x0 || z1 < z0) continue;
    int nx = std::max(1, static_cast<int>(std::lround((x1 - x0) / spacing)) + 1);
    int nz = std::max(1, static_cast<int>(std::lround((z1 - z0) / spacing)) + 1);
    for (int i = 0; i < nx; ++i)
      for (int k = 0; k < nz; ++k) {
        float x = nx == 1 ? (x0 + x1) / 2 : x0 + (x1 - x0) * i / (nx - 1);
        float z = nz == 1 ? (z0 + z1) / 2 : z0 + (z1 - z0) * k / (nz - 1);
        Vec3 p;
        if (!FindSpot(nav, x, r.floor_y, z, &p) || !far_enough(p)) continue;
        g.nodes_.push_back({p, sem.RoomAt(p), -1});
      }
  }
  const int n = g.size();
  g.adj_.assign(n, {});
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b) {
      float e = (g.nodes_[a].position - g.nodes_[b].position).norm();
      if (e > 1.6f * spacing) continue;
      float geo = nav.GeodesicDistance(g.nodes_[a].position, g.nodes_[b].position);
      if (!std::isfinite(geo) || geo > e * 1.02f + 0.05f) continue;  // the straight segment is walkable
      g.adj_[a].push_back({b, geo});
      g.adj_[b].push_back({a, geo});
    }
  // Keep the largest connected component.
  std::vector<int> comp(n, -1);
  int best = -1, best_size = 0, c = 0;
  for (int s = 0; s < n; ++s) {
    if (comp[s] >= 0) continue;
    int size = 0;
    std::deque<int> q{s};
    comp[s] = c;
    while (!q.empty()) {
      int u = q.front();
      q.pop_front();
      ++size;
      for (auto [v, w] : g.adj_[u])
        if (comp[v] < 0) {
          comp[v] = c;
          q.push_back(v);
        }
    }
    if (size > best_size) {
      best_size = size;
      best = c;
    }
    ++c;
  }
  std::vector<int> remap(n, -1);
  NavGraph kept;
  for (int i = 0; i < n; ++i)
    if (comp[i] == best) {
      remap[i] = kept.size();
      kept.nodes_.push_back(g.nodes_[i]);
    }
  kept.adj_.assign(kept.size(), {});
  for (int i = 0; i < n; ++i)
    if (remap[i] >= 0)
      for (auto [v, w] : g.adj_[i]) kept.adj_[remap[i]].push_back({remap[v], w});
  kept.AllPairs();
  return kept;
}

int NavGraph::num_edges() const {
  int e = 0;
  for (const auto& a : adj_) e += static_cast<int>(a.size());
  return e / 2;
}

void NavGraph::AllPairs() {
  const int n = size();
  dist_.assign(static_cast<size_t>(n) * n, INFINITY);
  next_.assign(static_cast<size_t>(n) * n, -1);
  for (int i = 0; i < n; ++i) {
    dist_[i * n + i] = 0;
    next_[i * n + i] = i;
    for (auto [j, w] : adj_[i]) {
      dist_[i * n + j] = w;
      next_[i * n + j] = j;
    }
  }
  for (int k = 0; k < n; ++k)
    for (int i = 0; i < n; ++i) {
      if (!std::isfinite(dist_[i * n + k])) continue;
      for (int j = 0; j < n; ++j) {
        float d = dist_[i * n + k] + dist_[k * n + j];
        if (d < dist_[i * n + j] - 1e-6f) {
          dist_[i * n + j] = d;
          next_[i * n + j] = next_[i * n + k];
        }
      }
    }
}

std::vector<int> NavGraph::Route(int a, int b) const {
  const int n = size();
  if (a < 0 || b < 0 || a >= n || b >= n || next_[a * n + b] < 0) return {};
  std::vector<int> r = {a};
  while (a != b) {
    a = next_[a * n + b];
    r.push_back(a);
  }
  return r;
}

}  // namespace law::datagen
