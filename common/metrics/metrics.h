// VLN metrics, per episode and aggregated: TL, NE, OS, SR, SPL, nDTW, SDTW, WA.
// Definitions follow VLN-CE and the LAW paper (../shared/DESIGN.md section 4),
// except that DTW is exact (VLN-CE uses fastdtw, an approximation). Per episode
// also where it ended relative to the described route (not aggregated).
#pragma once

#include <cmath>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "common/geometry/geometry.h"

namespace law::metrics {

using geometry::Vec3;
// Geodesic distance between two points (INFINITY when unreachable).
using GeodesicFn = std::function<float(const Vec3&, const Vec3&)>;

struct MetricParams {
  float success_distance = 3.0f;    // SR, OS, and the nDTW normaliser
  float waypoint_threshold = 0.5f;  // WA
};

struct EpisodeMetrics {
  float tl = 0;     // trajectory length (sum of Euclidean steps)
  float ne = 0;     // geodesic distance from the final position to the goal
  bool os = false;  // NE < success distance at some step
  bool success = false;
  float spl = 0;
  float ndtw = 0;
  float sdtw = 0;
  float wa = 0;  // fraction of reference_path waypoints visited
  // Where the episode ended against the dense reference (a polyline through its
  // points): the Euclidean distance from the final position to its nearest point,
  // and the share of the reference's length before that point (NaN without one).
  float route_distance = NAN;
  float route_progress = NAN;
};

struct EpisodeInput {
  std::vector<Vec3> positions;  // agent positions, start first, one per step
  bool stopped = false;         // the agent called STOP
  Vec3 goal = Vec3::Zero();
  float start_goal_geodesic = 0;      // d in SPL
  std::vector<Vec3> reference_dense;  // gt locations (nDTW reference)
  std::vector<Vec3> waypoints;        // reference_path (WA)
};

// Exact DTW with Euclidean point distance (O(|a| |b|) time, O(|b|) memory).
double Dtw(const std::vector<Vec3>& a, const std::vector<Vec3>& b);
// exp(-DTW(P, R) / (|R| * success_distance)), P with consecutive repeats removed.
double Ndtw(const std::vector<Vec3>& positions, const std::vector<Vec3>& reference, float success_distance = 3.0f);

EpisodeMetrics Evaluate(const EpisodeInput& in, const GeodesicFn& geodesic, const MetricParams& params = {});

// The point of the polyline `path` nearest `p`: its Euclidean distance and the
// share of the path's length before it (1 for a path of one point or of length 0).
struct RoutePoint {
  float distance = NAN;
  float progress = NAN;
};
RoutePoint NearestOnPath(const std::vector<Vec3>& path, const Vec3& p);

// Each metric's mean over episodes (NE over those with a finite NE; infinite
// when none has one). Zeros for no episodes.
struct MetricMeans {
  size_t episodes = 0;
  double tl = 0, ne = 0, os = 0, success = 0, spl = 0, ndtw = 0, sdtw = 0, wa = 0;
  // Under results.json's keys: "episodes", "tl", "ne", "os", "success", "spl", "ndtw", "sdtw", "wa".
  std::map<std::string, double> ToMap() const;
};
MetricMeans Aggregate(const std::vector<EpisodeMetrics>& m);

}  // namespace law::metrics
