#include "common/nav/navmesh.h"

#include <DetourCommon.h>
#include <DetourNavMesh.h>
#include <DetourNavMeshBuilder.h>
#include <DetourNavMeshQuery.h>
#include <Recast.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <deque>
#include <mutex>
#include <numeric>

#include "common/core/fileio.h"
#include "common/core/framing.h"
#include "common/core/log.h"

namespace law::nav {
namespace {

using core::Result;
using core::Status;

constexpr uint16_t kWalkableFlag = 0x01;
constexpr uint16_t kLargestIslandFlag = 0x02;
constexpr int kMaxNodes = 16384;
constexpr int kMaxPath = 4096;
constexpr uint32_t kCacheMagic = core::FourCC("LAWN");
constexpr uint32_t kCacheVersion = 2;  // 1: hand-framed header, before core framing

template <typename T, void (*F)(T*)>
struct Deleter {
  void operator()(T* p) const {
    if (p) F(p);
  }
};
using HeightfieldPtr = std::unique_ptr<rcHeightfield, Deleter<rcHeightfield, rcFreeHeightField>>;
using CompactPtr = std::unique_ptr<rcCompactHeightfield, Deleter<rcCompactHeightfield, rcFreeCompactHeightfield>>;
using ContourPtr = std::unique_ptr<rcContourSet, Deleter<rcContourSet, rcFreeContourSet>>;
using PolyMeshPtr = std::unique_ptr<rcPolyMesh, Deleter<rcPolyMesh, rcFreePolyMesh>>;
using DetailPtr = std::unique_ptr<rcPolyMeshDetail, Deleter<rcPolyMeshDetail, rcFreePolyMeshDetail>>;
using DtNavMeshPtr = std::unique_ptr<dtNavMesh, Deleter<dtNavMesh, dtFreeNavMesh>>;
using DtQueryPtr = std::unique_ptr<dtNavMeshQuery, Deleter<dtNavMeshQuery, dtFreeNavMeshQuery>>;

bool Finite(const Vec3& v) { return v.allFinite(); }

// Recast/Detour reports through rcContext; we route its errors to our logger.
class LogContext : public rcContext {
 public:
  LogContext() : rcContext(true) {}

 protected:
  void doLog(const rcLogCategory category, const char* msg, const int) override {
    if (category == RC_LOG_ERROR) core::Logger("nav")->warn("recast: {}", msg);
  }
};

}  // namespace

uint32_t NavMeshSettings::Hash() const {
  const float f[] = {cell_size,
                     cell_height,
                     agent_height,
                     agent_radius,
                     agent_max_climb,
                     agent_max_slope,
                     region_min_size,
                     region_merge_size,
                     edge_max_len,
                     edge_max_error,
                     verts_per_poly,
                     detail_sample_dist,
                     detail_sample_max_error,
                     filter_low_hanging_obstacles ? 1.0f : 0.0f,
                     filter_ledge_spans ? 1.0f : 0.0f,
                     filter_walkable_low_height_spans ? 1.0f : 0.0f};
  return core::Crc32(std::string_view(reinterpret_cast<const char*>(f), sizeof(f)));
}

struct NavMesh::Impl {
  // Constant after construction.
  DtNavMeshPtr nav;
  std::vector<uint8_t> tile_data;       // a copy kept for Serialize
  std::vector<int> poly_island;         // per polygon index in the tile
  std::vector<float> island_area;       // by island id (sorted by decreasing area)
  std::vector<float> largest_cum_area;  // cumulative areas of the largest island's polygons
  std::vector<int> largest_polys;
  dtPolyRef base_ref = 0;
  dtQueryFilter filter;  // walkable polygons
  // A Detour query object with the path buffers of one query, borrowed per call
  // so a path query allocates nothing; entries are protected by pool_mu.
  struct Query {
    DtQueryPtr q;
    std::vector<dtPolyRef> polys;  // kMaxPath polygon refs of findPath
    std::vector<float> corners;    // kMaxPath * 3 coordinates of findStraightPath
  };
  std::mutex pool_mu;
  std::vector<std::unique_ptr<Query>> pool;

  class Borrowed {
   public:
    explicit Borrowed(Impl* impl) : impl_(impl) {
      {
        std::lock_guard<std::mutex> lock(impl_->pool_mu);
        if (!impl_->pool.empty()) {
          q_ = std::move(impl_->pool.back());
          impl_->pool.pop_back();
        }
      }
      if (!q_) {  // more queries at once than ever before: a new entry, allocated outside the lock
        q_ = std::make_unique<Query>();
        q_->q.reset(dtAllocNavMeshQuery());
        q_->q->init(impl_->nav.get(), kMaxNodes);
        q_->polys.resize(kMaxPath);
        q_->corners.resize(kMaxPath * 3);
      }
    }
    ~Borrowed() {
      std::lock_guard<std::mutex> lock(impl_->pool_mu);
      impl_->pool.push_back(std::move(q_));
    }
    Borrowed(const Borrowed&) = delete;
    Borrowed& operator=(const Borrowed&) = delete;
    dtNavMeshQuery* operator->() { return q_->q.get(); }
    dtNavMeshQuery* get() { return q_->q.get(); }
    dtPolyRef* polys() { return q_->polys.data(); }
    float* corners() { return q_->corners.data(); }

   private:
    Impl* impl_;
    std::unique_ptr<Query> q_;
  };

  const dtMeshTile* Tile() const { return static_cast<const dtNavMesh*>(nav.get())->getTile(0); }
  int PolyIndex(dtPolyRef ref) const {
    unsigned int salt, it, ip;
    nav->decodePolyId(ref, salt, it, ip);
    return static_cast<int>(ip);
  }

  dtPolyRef Nearest(Borrowed& q, const Vec3& p, const float ext[3], float out[3]) {
    dtPolyRef ref = 0;
    if (dtStatusFailed(q->findNearestPoly(p.data(), ext, &filter, &ref, out))) return 0;
    return ref;
  }
  dtPolyRef Nearest(const Vec3& p, const float ext[3], float out[3]) {
    Borrowed q(this);
    return Nearest(q, p, ext, out);
  }

  // Why a path query failed; kOk when q.corners() holds the path's corners.
  enum class PathResult { kOk, kStartOff, kGoalOff, kUnreachable, kIncomplete, kStraightFailed };
  // Shortest path from a to b (both snapped) into the borrowed buffers: *ncorners
  // corners in q.corners(), a first and b last. Allocates nothing.
  PathResult Path(Borrowed& q, const Vec3& a, const Vec3& b, int* ncorners, dtStatus* status) {
    const float ext[3] = {0.5f, 2.0f, 0.5f};
    Vec3 sa, sb;
    const dtPolyRef ra = Nearest(q, a, ext, sa.data());
    if (!ra) return PathResult::kStartOff;
    const dtPolyRef rb = Nearest(q, b, ext, sb.data());
    if (!rb) return PathResult::kGoalOff;
    if (poly_island[PolyIndex(ra)] != poly_island[PolyIndex(rb)]) return PathResult::kUnreachable;
    int npolys = 0;
    *status = q->findPath(ra, rb, sa.data(), sb.data(), &filter, q.polys(), &npolys, kMaxPath);
    if (dtStatusFailed(*status) || npolys == 0 || q.polys()[npolys - 1] != rb) return PathResult::kIncomplete;
    *status =
        q->findStraightPath(sa.data(), sb.data(), q.polys(), npolys, q.corners(), nullptr, nullptr, ncorners, kMaxPath);
    if (dtStatusFailed(*status) || *ncorners == 0) return PathResult::kStraightFailed;
    return PathResult::kOk;
  }

  // Horizontal (x-z) area in m^2. dtTriArea2D is the 2D cross product, twice the
  // triangle's area (hence the 0.5; fan triangles of a convex polygon share a sign).
  float PolyArea(const dtMeshTile* tile, const dtPoly& poly) const {
    float twice = 0;
    const float* v0 = &tile->verts[poly.verts[0] * 3];
    for (int k = 2; k < poly.vertCount; ++k)
      twice += dtTriArea2D(v0, &tile->verts[poly.verts[k - 1] * 3], &tile->verts[poly.verts[k] * 3]);
    return 0.5f * std::fabs(twice);
  }

  // Connected components over polygon links; islands renumbered by area.
  void ComputeIslands() {
    const dtMeshTile* tile = Tile();
    const int n = tile->header->polyCount;
    poly_island.assign(n, -1);
    std::vector<float> area;
    for (int s = 0; s < n; ++s) {
      if (poly_island[s] >= 0 || tile->polys[s].getType() != DT_POLYTYPE_GROUND) continue;
      int id = static_cast<int>(area.size());
      area.push_back(0);
      std::deque<int> queue{s};
      poly_island[s] = id;
      while (!queue.empty()) {
        int p = queue.front();
        queue.pop_front();
        const dtPoly& poly = tile->polys[p];
        area[id] += PolyArea(tile, poly);
        for (unsigned int l = poly.firstLink; l != DT_NULL_LINK; l = tile->links[l].next) {
          int nb = PolyIndex(tile->links[l].ref);
          if (nb >= 0 && nb < n && poly_island[nb] < 0) {
            poly_island[nb] = id;
            queue.push_back(nb);
          }
        }
      }
    }
    std::vector<int> order(area.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return area[a] > area[b]; });
    std::vector<int> rank(area.size());
    island_area.resize(area.size());
    for (size_t r = 0; r < order.size(); ++r) {
      rank[order[r]] = static_cast<int>(r);
      island_area[r] = area[order[r]];
    }
    float cum = 0;
    for (int p = 0; p < n; ++p) {
      if (poly_island[p] < 0) continue;
      poly_island[p] = rank[poly_island[p]];
      dtPolyRef ref = base_ref | static_cast<dtPolyRef>(p);
      unsigned short flags = kWalkableFlag | (poly_island[p] == 0 ? kLargestIslandFlag : 0);
      nav->setPolyFlags(ref, flags);
      if (poly_island[p] == 0) {
        cum += PolyArea(tile, tile->polys[p]);
        largest_polys.push_back(p);
        largest_cum_area.push_back(cum);
      }
    }
  }
};

NavMesh::NavMesh(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
NavMesh::~NavMesh() = default;

Result<std::unique_ptr<NavMesh::Impl>> NavMesh::ImplFromTileData(std::vector<uint8_t> data, const std::string& origin) {
  auto impl = std::make_unique<NavMesh::Impl>();
  impl->tile_data = std::move(data);
  impl->nav.reset(dtAllocNavMesh());
  // Detour takes ownership of the buffer it is given; hand it a copy it can free.
  auto* owned = static_cast<unsigned char*>(dtAlloc(static_cast<int>(impl->tile_data.size()), DT_ALLOC_PERM));
  std::memcpy(owned, impl->tile_data.data(), impl->tile_data.size());
  dtStatus st = impl->nav->init(owned, static_cast<int>(impl->tile_data.size()), DT_TILE_FREE_DATA);
  if (dtStatusFailed(st)) {
    dtFree(owned);
    return Status::Corruption("{}: Detour refused the navmesh data (status 0x{:x})", origin, st);
  }
  impl->base_ref = static_cast<const dtNavMesh*>(impl->nav.get())->getPolyRefBase(impl->Tile());
  impl->filter.setIncludeFlags(kWalkableFlag);
  impl->filter.setExcludeFlags(0);
  return impl;
}

Result<std::unique_ptr<NavMesh>> NavMesh::Build(const scene::Mesh& mesh, const NavMeshSettings& s) {
  if (mesh.triangles.empty()) return Status::Unavailable("cannot build a navmesh: the scene has no triangles");
  LogContext ctx;
  const int nverts = static_cast<int>(mesh.positions.size());
  const int ntris = static_cast<int>(mesh.triangles.size());
  const float* verts = mesh.positions.front().data();
  static_assert(sizeof(Vec3) == 3 * sizeof(float), "Vec3 must be packed");
  std::vector<int> tris(static_cast<size_t>(ntris) * 3);
  for (int t = 0; t < ntris; ++t)
    for (int k = 0; k < 3; ++k) {
      uint32_t v = mesh.triangles[t][k];
      if (v >= static_cast<uint32_t>(nverts))
        return Status::InvalidArgument("triangle {} names vertex {} of {}", t, v, nverts);
      // Same winding as glTF: (b - a) x (c - a) points out of the front face, and
      // Recast marks a triangle walkable when that normal points up.
      tris[t * 3 + k] = static_cast<int>(v);
    }

  rcConfig cfg{};
  cfg.cs = s.cell_size;
  cfg.ch = s.cell_height;
  cfg.walkableSlopeAngle = s.agent_max_slope;
  cfg.walkableHeight = static_cast<int>(std::ceil(s.agent_height / cfg.ch));
  cfg.walkableClimb = static_cast<int>(std::floor(s.agent_max_climb / cfg.ch));
  cfg.walkableRadius = static_cast<int>(std::ceil(s.agent_radius / cfg.cs));
  cfg.maxEdgeLen = static_cast<int>(s.edge_max_len / s.cell_size);
  cfg.maxSimplificationError = s.edge_max_error;
  cfg.minRegionArea = static_cast<int>(s.region_min_size * s.region_min_size);
  cfg.mergeRegionArea = static_cast<int>(s.region_merge_size * s.region_merge_size);
  cfg.maxVertsPerPoly = static_cast<int>(s.verts_per_poly);
  cfg.detailSampleDist = s.detail_sample_dist < 0.9f ? 0 : s.cell_size * s.detail_sample_dist;
  cfg.detailSampleMaxError = s.cell_height * s.detail_sample_max_error;
  rcCalcBounds(verts, nverts, cfg.bmin, cfg.bmax);
  rcCalcGridSize(cfg.bmin, cfg.bmax, cfg.cs, &cfg.width, &cfg.height);
  if (cfg.width <= 0 || cfg.height <= 0 || static_cast<int64_t>(cfg.width) * cfg.height > 200'000'000)
    return Status::InvalidArgument(
        "scene bounds (x {:.3f} m, z {:.3f} m across; y is up) give a {}x{} cell grid at {} m cells: a navmesh needs "
        "at least one cell along x and z and at most 200 million",
        cfg.bmax[0] - cfg.bmin[0], cfg.bmax[2] - cfg.bmin[2], cfg.width, cfg.height, cfg.cs);

  HeightfieldPtr hf(rcAllocHeightfield());
  if (!rcCreateHeightfield(&ctx, *hf, cfg.width, cfg.height, cfg.bmin, cfg.bmax, cfg.cs, cfg.ch))
    return Status::Internal("rcCreateHeightfield failed");
  std::vector<unsigned char> areas(ntris, 0);
  rcMarkWalkableTriangles(&ctx, cfg.walkableSlopeAngle, verts, nverts, tris.data(), ntris, areas.data());
  if (!rcRasterizeTriangles(&ctx, verts, nverts, tris.data(), areas.data(), ntris, *hf, cfg.walkableClimb))
    return Status::Internal("rcRasterizeTriangles failed");
  if (s.filter_low_hanging_obstacles) rcFilterLowHangingWalkableObstacles(&ctx, cfg.walkableClimb, *hf);
  if (s.filter_ledge_spans) rcFilterLedgeSpans(&ctx, cfg.walkableHeight, cfg.walkableClimb, *hf);
  if (s.filter_walkable_low_height_spans) rcFilterWalkableLowHeightSpans(&ctx, cfg.walkableHeight, *hf);

  CompactPtr chf(rcAllocCompactHeightfield());
  if (!rcBuildCompactHeightfield(&ctx, cfg.walkableHeight, cfg.walkableClimb, *hf, *chf))
    return Status::Internal("rcBuildCompactHeightfield failed");
  hf.reset();
  if (!rcErodeWalkableArea(&ctx, cfg.walkableRadius, *chf)) return Status::Internal("rcErodeWalkableArea failed");
  if (!rcBuildDistanceField(&ctx, *chf)) return Status::Internal("rcBuildDistanceField failed");
  if (!rcBuildRegions(&ctx, *chf, 0, cfg.minRegionArea, cfg.mergeRegionArea))
    return Status::Internal("rcBuildRegions failed");
  ContourPtr cset(rcAllocContourSet());
  if (!rcBuildContours(&ctx, *chf, cfg.maxSimplificationError, cfg.maxEdgeLen, *cset))
    return Status::Internal("rcBuildContours failed");
  PolyMeshPtr pmesh(rcAllocPolyMesh());
  if (!rcBuildPolyMesh(&ctx, *cset, cfg.maxVertsPerPoly, *pmesh)) return Status::Internal("rcBuildPolyMesh failed");
  if (pmesh->npolys == 0)
    return Status::Unavailable("scene has no navigable floor for an agent of height {} m and radius {} m",
                               s.agent_height, s.agent_radius);
  DetailPtr dmesh(rcAllocPolyMeshDetail());
  if (!rcBuildPolyMeshDetail(&ctx, *pmesh, *chf, cfg.detailSampleDist, cfg.detailSampleMaxError, *dmesh))
    return Status::Internal("rcBuildPolyMeshDetail failed");
  for (int i = 0; i < pmesh->npolys; ++i) pmesh->flags[i] = pmesh->areas[i] == RC_WALKABLE_AREA ? kWalkableFlag : 0;

  dtNavMeshCreateParams params{};
  params.verts = pmesh->verts;
  params.vertCount = pmesh->nverts;
  params.polys = pmesh->polys;
  params.polyAreas = pmesh->areas;
  params.polyFlags = pmesh->flags;
  params.polyCount = pmesh->npolys;
  params.nvp = pmesh->nvp;
  params.detailMeshes = dmesh->meshes;
  params.detailVerts = dmesh->verts;
  params.detailVertsCount = dmesh->nverts;
  params.detailTris = dmesh->tris;
  params.detailTriCount = dmesh->ntris;
  params.walkableHeight = s.agent_height;
  params.walkableRadius = s.agent_radius;
  params.walkableClimb = s.agent_max_climb;
  rcVcopy(params.bmin, pmesh->bmin);
  rcVcopy(params.bmax, pmesh->bmax);
  params.cs = cfg.cs;
  params.ch = cfg.ch;
  params.buildBvTree = true;
  unsigned char* data = nullptr;
  int size = 0;
  if (!dtCreateNavMeshData(&params, &data, &size))
    return Status::Internal("dtCreateNavMeshData failed ({} polygons, {} vertices)", pmesh->npolys, pmesh->nverts);
  std::vector<uint8_t> bytes(data, data + size);
  dtFree(data);
  LAW_ASSIGN_OR_RETURN(auto impl, ImplFromTileData(std::move(bytes), "built navmesh"));
  impl->ComputeIslands();
  auto nav = std::unique_ptr<NavMesh>(new NavMesh(std::move(impl)));
  nav->settings_hash_ = s.Hash();
  return nav;
}

std::string NavMesh::CachePathFor(const std::string& scene_path) {
  std::string p = scene_path;
  auto dot = p.rfind('.');
  auto slash = p.rfind('/');
  if (dot != std::string::npos && (slash == std::string::npos || dot > slash)) p.resize(dot);
  return p + ".navmesh";
}

std::string NavMesh::Serialize(uint32_t scene_crc) const {
  core::ByteWriter w;
  w.U32(settings_hash_);
  w.U32(scene_crc);
  w.Bytes(std::string_view(reinterpret_cast<const char*>(impl_->tile_data.data()), impl_->tile_data.size()));
  return core::EncodeFrame(kCacheMagic, kCacheVersion, w.data());
}

Result<std::unique_ptr<NavMesh>> NavMesh::Deserialize(const std::string& bytes, uint32_t expect_scene_crc,
                                                      const NavMeshSettings& settings, const std::string& origin) {
  LAW_ASSIGN_OR_RETURN(core::FrameView frame, core::DecodeFrame(bytes, kCacheMagic, kCacheVersion, origin));
  if (frame.version != kCacheVersion)
    return Status::Corruption("{}: navmesh cache version {} (this build writes {})", origin, frame.version,
                              kCacheVersion);
  core::ByteReader r(frame.payload, origin);
  LAW_ASSIGN_OR_RETURN(uint32_t settings_hash, r.U32("settings hash"));
  LAW_ASSIGN_OR_RETURN(uint32_t scene_crc, r.U32("scene CRC"));
  LAW_ASSIGN_OR_RETURN(std::string_view data, r.Bytes("tile data"));
  LAW_RETURN_IF_ERROR(r.ExpectEnd());
  if (settings_hash != settings.Hash())
    return Status::Corruption("{}: built with other navmesh settings (hash {:08x}, now {:08x})", origin, settings_hash,
                              settings.Hash());
  if (scene_crc != expect_scene_crc)
    return Status::Corruption("{}: built from another scene (crc {:08x}, scene now {:08x})", origin, scene_crc,
                              expect_scene_crc);
  LAW_ASSIGN_OR_RETURN(auto impl, ImplFromTileData(std::vector<uint8_t>(data.begin(), data.end()), origin));
  impl->ComputeIslands();
  auto nav = std::unique_ptr<NavMesh>(new NavMesh(std::move(impl)));
  nav->settings_hash_ = settings_hash;
  return nav;
}

Result<std::unique_ptr<NavMesh>> NavMesh::LoadOrBuild(const scene::Mesh& mesh, uint32_t scene_crc,
                                                      const std::string& cache_path, const NavMeshSettings& settings,
                                                      bool* rebuilt) {
  auto log = core::Logger("nav");
  if (auto bytes = core::ReadFile(cache_path); bytes.ok()) {
    auto loaded = Deserialize(*bytes, scene_crc, settings, cache_path);
    if (loaded.ok()) {
      if (rebuilt) *rebuilt = false;
      return std::move(loaded).value();
    }
    log->info("rebuilding navmesh: {}", loaded.status().message());
  }
  LAW_ASSIGN_OR_RETURN(auto nav, Build(mesh, settings));
  if (auto st = core::WriteFileAtomic(cache_path, nav->Serialize(scene_crc)); !st.ok())
    log->warn("navmesh cache not written: {}", st.ToString());
  if (rebuilt) *rebuilt = true;
  return nav;
}

Result<Vec3> NavMesh::Snap(const Vec3& p, float max_distance) const {
  if (!Finite(p)) return Status::InvalidArgument("cannot snap non-finite point ({}, {}, {})", p.x(), p.y(), p.z());
  const float ext[3] = {max_distance, 2.0f, max_distance};
  Vec3 out;
  if (!impl_->Nearest(p, ext, out.data()))
    return Status::NotFound("no navmesh within {} m of ({:.3f}, {:.3f}, {:.3f})", max_distance, p.x(), p.y(), p.z());
  return out;
}

bool NavMesh::IsNavigable(const Vec3& p, float max_y_delta) const {
  if (!Finite(p)) return false;
  const float ext[3] = {0.05f, max_y_delta, 0.05f};
  Vec3 out;
  if (!impl_->Nearest(p, ext, out.data())) return false;
  float dx = out.x() - p.x(), dz = out.z() - p.z();
  return dx * dx + dz * dz < 1e-6f && std::fabs(out.y() - p.y()) <= max_y_delta;
}

Result<std::vector<Vec3>> NavMesh::ShortestPath(const Vec3& a, const Vec3& b) const {
  if (!Finite(a) || !Finite(b)) return Status::InvalidArgument("shortest path between non-finite points");
  Impl::Borrowed q(impl_.get());
  int n = 0;
  dtStatus st = 0;
  switch (impl_->Path(q, a, b, &n, &st)) {
    case Impl::PathResult::kOk:
      break;
    case Impl::PathResult::kStartOff:
      return Status::NotFound("start ({:.3f}, {:.3f}, {:.3f}) is off the navmesh", a.x(), a.y(), a.z());
    case Impl::PathResult::kGoalOff:
      return Status::NotFound("goal ({:.3f}, {:.3f}, {:.3f}) is off the navmesh", b.x(), b.y(), b.z());
    case Impl::PathResult::kUnreachable:
      return Status::Unavailable("goal ({:.2f}, {:.2f}, {:.2f}) is unreachable from ({:.2f}, {:.2f}, {:.2f})", b.x(),
                                 b.y(), b.z(), a.x(), a.y(), a.z());
    case Impl::PathResult::kIncomplete:
      return Status::Unavailable("no complete path from ({:.2f}, {:.2f}, {:.2f}) to ({:.2f}, {:.2f}, {:.2f})", a.x(),
                                 a.y(), a.z(), b.x(), b.y(), b.z());
    case Impl::PathResult::kStraightFailed:
      return Status::Internal("findStraightPath failed (status 0x{:x})", st);
  }
  const float* c = q.corners();
  std::vector<Vec3> out(n);
  for (int i = 0; i < n; ++i) out[i] = Vec3(c[i * 3], c[i * 3 + 1], c[i * 3 + 2]);
  return out;
}

float NavMesh::GeodesicDistance(const Vec3& a, const Vec3& b) const {
  if (!Finite(a) || !Finite(b)) return INFINITY;
  Impl::Borrowed q(impl_.get());
  int n = 0;
  dtStatus st = 0;
  if (impl_->Path(q, a, b, &n, &st) != Impl::PathResult::kOk) return INFINITY;
  // The same corners and the same float sum as adding up ShortestPath's segments.
  const float* c = q.corners();
  float d = 0;
  for (int i = 1; i < n; ++i) {
    const Vec3 p(c[i * 3], c[i * 3 + 1], c[i * 3 + 2]), prev(c[i * 3 - 3], c[i * 3 - 2], c[i * 3 - 1]);
    d += (p - prev).norm();
  }
  return d;
}

Result<StepResult> NavMesh::TryStep(const Vec3& from, const Vec3& to) const {
  if (!Finite(from) || !Finite(to)) return Status::InvalidArgument("step between non-finite points");
  const float ext[3] = {0.1f, 1.0f, 0.1f};
  Vec3 start;
  Impl::Borrowed q(impl_.get());
  dtPolyRef ref = impl_->Nearest(q, from, ext, start.data());
  if (!ref)
    return Status::NotFound("step from ({:.3f}, {:.3f}, {:.3f}): off the navmesh", from.x(), from.y(), from.z());
  constexpr int kMaxVisited = 64;
  dtPolyRef visited[kMaxVisited];
  int nvisited = 0;
  Vec3 end;
  dtStatus st =
      q->moveAlongSurface(ref, start.data(), to.data(), &impl_->filter, end.data(), visited, &nvisited, kMaxVisited);
  if (dtStatusFailed(st) || nvisited == 0) return Status::Internal("moveAlongSurface failed (status 0x{:x})", st);
  auto horiz = [](const Vec3& v) { return std::sqrt(v.x() * v.x() + v.z() * v.z()); };
  const float wanted = horiz(to - start);
  // When the target is off the mesh, Detour returns the boundary point nearest
  // to it, which near a corner can lie farther than the step: move again towards
  // that point capped to the step length until the step is not exceeded.
  for (int iter = 0; iter < 8; ++iter) {
    float moved = horiz(end - start);
    if (moved <= wanted + 1e-4f) break;
    Vec3 cap = start + (end - start) * (wanted / moved);
    dtStatus st2 =
        q->moveAlongSurface(ref, start.data(), cap.data(), &impl_->filter, end.data(), visited, &nvisited, kMaxVisited);
    if (dtStatusFailed(st2) || nvisited == 0) return Status::Internal("moveAlongSurface failed (status 0x{:x})", st2);
  }
  float h = end.y();
  if (dtStatusSucceed(q->getPolyHeight(visited[nvisited - 1], end.data(), &h))) end.y() = h;
  // Collided: the agent did not arrive where it meant to (it slid or stopped).
  return StepResult{end, horiz(end - to) > 1e-3f};
}

Vec3 NavMesh::RandomNavigablePoint(core::Rng& rng) const {
  const dtMeshTile* tile = impl_->Tile();
  const auto& cum = impl_->largest_cum_area;
  float r = static_cast<float>(rng.Uniform()) * cum.back();
  size_t i = std::min<size_t>(std::upper_bound(cum.begin(), cum.end(), r) - cum.begin(), cum.size() - 1);
  const int pi = impl_->largest_polys[i];
  const dtPoly& poly = tile->polys[pi];
  // Triangle of the polygon's fan by area, then a uniform point in it.
  std::vector<float> tri_area(poly.vertCount - 2);
  const float* v0 = &tile->verts[poly.verts[0] * 3];
  float total = 0;
  for (int k = 2; k < poly.vertCount; ++k)
    total += tri_area[k - 2] =
        std::fabs(dtTriArea2D(v0, &tile->verts[poly.verts[k - 1] * 3], &tile->verts[poly.verts[k] * 3]));
  float pick = static_cast<float>(rng.Uniform()) * total;
  int k = 0;
  while (k + 1 < static_cast<int>(tri_area.size()) && pick > tri_area[k]) pick -= tri_area[k++];
  const float* v1 = &tile->verts[poly.verts[k + 1] * 3];
  const float* v2 = &tile->verts[poly.verts[k + 2] * 3];
  float s = static_cast<float>(rng.Uniform()), t = static_cast<float>(rng.Uniform());
  if (s + t > 1) {
    s = 1 - s;
    t = 1 - t;
  }
  Vec3 p;
  for (int c = 0; c < 3; ++c) p[c] = v0[c] + s * (v1[c] - v0[c]) + t * (v2[c] - v0[c]);
  Impl::Borrowed q(impl_.get());
  float h = p.y();
  if (dtStatusSucceed(q->getPolyHeight(impl_->base_ref | static_cast<dtPolyRef>(pi), p.data(), &h))) p.y() = h;
  return p;
}

int NavMesh::IslandId(const Vec3& p) const {
  if (!Finite(p)) return -1;
  const float ext[3] = {0.1f, 1.0f, 0.1f};
  Vec3 out;
  dtPolyRef ref = impl_->Nearest(p, ext, out.data());
  if (!ref) return -1;
  return impl_->poly_island[impl_->PolyIndex(ref)];
}

int NavMesh::num_islands() const { return static_cast<int>(impl_->island_area.size()); }
float NavMesh::IslandArea(int island) const {
  return island >= 0 && island < num_islands() ? impl_->island_area[island] : 0.0f;
}
int NavMesh::num_polygons() const { return impl_->Tile()->header->polyCount; }

std::vector<Vec3> NavMesh::Triangles() const {
  std::vector<Vec3> out;
  const dtMeshTile* tile = impl_->Tile();
  for (int i = 0; i < tile->header->polyCount; ++i) {
    const dtPoly& poly = tile->polys[i];
    if (poly.getType() != DT_POLYTYPE_GROUND) continue;
    const dtPolyDetail& pd = tile->detailMeshes[i];
    for (int j = 0; j < pd.triCount; ++j) {
      const unsigned char* t = &tile->detailTris[(pd.triBase + j) * 4];
      for (int k = 0; k < 3; ++k) {
        const float* v = t[k] < poly.vertCount ? &tile->verts[poly.verts[t[k]] * 3]
                                               : &tile->detailVerts[(pd.vertBase + t[k] - poly.vertCount) * 3];
        out.emplace_back(v[0], v[1], v[2]);
      }
    }
  }
  return out;
}

geometry::Aabb NavMesh::Bounds() const {
  const auto* h = impl_->Tile()->header;
  geometry::Aabb b;
  b.Extend(Vec3(h->bmin[0], h->bmin[1], h->bmin[2]));
  b.Extend(Vec3(h->bmax[0], h->bmax[1], h->bmax[2]));
  return b;
}

}  // namespace law::nav
