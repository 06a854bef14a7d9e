#include "common/metrics/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace law::metrics {

double Dtw(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  if (a.empty() || b.empty()) return std::numeric_limits<double>::infinity();
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> prev(b.size() + 1, inf), cur(b.size() + 1, inf);
  prev[0] = 0;
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = inf;
    for (size_t j = 1; j <= b.size(); ++j) {
      double cost = (a[i - 1] - b[j - 1]).cast<double>().norm();
      cur[j] = cost + std::min({prev[j], cur[j - 1], prev[j - 1]});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

double Ndtw(const std::vector<Vec3>& positions, const std::vector<Vec3>& reference, float success_distance) {
  std::vector<Vec3> p;
  for (const auto& x : positions)
    if (p.empty() || x != p.back()) p.push_back(x);
  if (p.empty() || reference.empty()) return 0.0;
  return std::exp(-Dtw(p, reference) / (static_cast<double>(reference.size()) * success_distance));
}

RoutePoint NearestOnPath(const std::vector<Vec3>& path, const Vec3& p) {
  RoutePoint out;
  if (path.empty()) return out;
  const Eigen::Vector3d q = p.cast<double>();
  double best = (q - path[0].cast<double>()).norm(), best_at = 0, length = 0;
  for (size_t i = 1; i < path.size(); ++i) {
    const Eigen::Vector3d a = path[i - 1].cast<double>(), ab = path[i].cast<double>() - a;
    const double len = ab.norm();
    const double t = len > 0 ? std::clamp((q - a).dot(ab) / (len * len), 0.0, 1.0) : 0.0;
    const double d = (q - (a + t * ab)).norm();
    if (d < best) {
      best = d;
      best_at = length + t * len;
    }
    length += len;
  }
  out.distance = static_cast<float>(best);
  out.progress = length > 0 ? static_cast<float>(best_at / length) : 1.0f;
  return out;
}

EpisodeMetrics Evaluate(const EpisodeInput& in, const GeodesicFn& geodesic, const MetricParams& params) {
  EpisodeMetrics m;
  if (in.positions.empty()) return m;
  for (size_t i = 1; i < in.positions.size(); ++i) m.tl += (in.positions[i] - in.positions[i - 1]).norm();
  m.ne = geodesic(in.positions.back(), in.goal);
  for (const auto& p : in.positions) {
    // Geodesic >= Euclidean: only points within the radius in a straight line can count.
    if ((p - in.goal).norm() < params.success_distance && geodesic(p, in.goal) < params.success_distance) {
      m.os = true;
      break;
    }
  }
  m.success = in.stopped && m.ne < params.success_distance;
  const float d = in.start_goal_geodesic;
  m.spl = m.success ? (d > 0 || m.tl > 0 ? d / std::max(d, m.tl) : 1.0f) : 0.0f;
  m.ndtw = static_cast<float>(Ndtw(in.positions, in.reference_dense, params.success_distance));
  m.sdtw = m.success ? m.ndtw : 0.0f;
  if (!in.waypoints.empty()) {
    int hit = 0;
    for (const auto& w : in.waypoints) {
      for (const auto& p : in.positions)
        if ((p - w).norm() < params.waypoint_threshold && geodesic(p, w) < params.waypoint_threshold) {
          ++hit;
          break;
        }
    }
    m.wa = static_cast<float>(hit) / static_cast<float>(in.waypoints.size());
  }
  const RoutePoint end = NearestOnPath(in.reference_dense, in.positions.back());
  m.route_distance = end.distance;
  m.route_progress = end.progress;
  return m;
}

MetricMeans Aggregate(const std::vector<EpisodeMetrics>& ms) {
  MetricMeans s;
  s.episodes = ms.size();
  if (ms.empty()) return s;
  int finite_ne = 0;
  for (const auto& m : ms) {
    s.tl += m.tl;
    if (std::isfinite(m.ne)) {
      s.ne += m.ne;
      ++finite_ne;
    }
    s.os += m.os;
    s.success += m.success;
    s.spl += m.spl;
    s.ndtw += m.ndtw;
    s.sdtw += m.sdtw;
    s.wa += m.wa;
  }
  const double n = static_cast<double>(ms.size());
  for (double* v : {&s.tl, &s.os, &s.success, &s.spl, &s.ndtw, &s.sdtw, &s.wa}) *v /= n;
  s.ne = finite_ne ? s.ne / finite_ne : std::numeric_limits<double>::infinity();
  return s;
}

std::map<std::string, double> MetricMeans::ToMap() const {
  return {{"episodes", static_cast<double>(episodes)},
          {"tl", tl},
          {"ne", ne},
          {"os", os},
          {"success", success},
          {"spl", spl},
          {"ndtw", ndtw},
          {"sdtw", sdtw},
          {"wa", wa}};
}

}  // namespace law::metrics
