#include "common/scene/house_generator.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "common/core/rng.h"
#include "common/scene/furniture.h"

namespace law::scene {
namespace {

using geometry::Vec2;
using geometry::Vec3;

float Snap(float v) { return std::round(v / 0.05f) * 0.05f; }

struct Rect {
  float x0, z0, x1, z1;
  float w() const { return x1 - x0; }
  float d() const { return z1 - z0; }
  float area() const { return w() * d(); }
};

struct PlanRoom {
  Rect rect;
  int floor = 0;
  bool corridor = false;
  bool stairs = false;
  // For stairs rooms: doors only along [door_lo, door_hi] in x.
  float door_lo = -INFINITY, door_hi = INFINITY;
  RoomType type = RoomType::kBedroom;
};

// A wall line shared by two rooms where a door may go.
struct Adjacency {
  int a, b;
  int axis;      // 0: wall along x (constant z), 1: wall along z (constant x)
  float coord;   // z (axis 0) or x (axis 1) of the wall line
  float lo, hi;  // usable interval along the wall
};

struct Opening {
  int floor;
  int axis;
  float coord;
  float center;
};

bool Near(float a, float b) { return std::fabs(a - b) < 1e-3f; }

// Splits `region` into about `n` rooms; may carve a corridor through the middle first.
std::vector<PlanRoom> Partition(const Rect& region, int n, int floor, core::Rng& rng) {
  std::vector<PlanRoom> rooms;
  rooms.push_back({region, floor});
  if (n >= 6 && rng.Bernoulli(0.7)) {
    const float cw = 1.8f;
    bool along_x = region.w() >= region.d();  // corridor runs along the longer side
    float len = along_x ? region.d() : region.w();
    if (len >= 2 * kMinRoomSide + cw) {
      float lo = along_x ? region.z0 : region.x0;
      float c = Snap(lo + static_cast<float>(rng.Uniform(kMinRoomSide, len - kMinRoomSide - cw)));
      Rect a = region, corr = region, b = region;
      if (along_x) {
        a.z1 = c;
        corr.z0 = c;
        corr.z1 = c + cw;
        b.z0 = c + cw;
      } else {
        a.x1 = c;
        corr.x0 = c;
        corr.x1 = c + cw;
        b.x0 = c + cw;
      }
      rooms = {{a, floor}, {corr, floor, true}, {b, floor}};
    }
  }
  while (static_cast<int>(rooms.size()) < n) {
    // Split the largest room that can hold two rooms of the minimum side.
    int best = -1;
    for (int i = 0; i < static_cast<int>(rooms.size()); ++i) {
      const Rect& r = rooms[i].rect;
      if (rooms[i].corridor || std::max(r.w(), r.d()) < 2 * kMinRoomSide) continue;
      if (best < 0 || r.area() > rooms[best].rect.area()) best = i;
    }
    if (best < 0) break;
    Rect r = rooms[best].rect;
    bool split_x = r.w() >= r.d();
    float len = split_x ? r.w() : r.d();
    float t = static_cast<float>(rng.Uniform(0.38, 0.62)) * len;
    t = std::clamp(t, kMinRoomSide, len - kMinRoomSide);
    Rect a = r, b = r;
    if (split_x) {
      a.x1 = b.x0 = Snap(r.x0 + t);
    } else {
      a.z1 = b.z0 = Snap(r.z0 + t);
    }
    rooms[best].rect = a;
    rooms.push_back({b, floor});
  }
  return rooms;
}

std::vector<Adjacency> FindAdjacencies(const std::vector<PlanRoom>& rooms) {
  std::vector<Adjacency> out;
  const float min_len = kDoorWidth + 0.4f;
  for (int i = 0; i < static_cast<int>(rooms.size()); ++i)
    for (int j = i + 1; j < static_cast<int>(rooms.size()); ++j) {
      if (rooms[i].floor != rooms[j].floor) continue;
      const Rect& a = rooms[i].rect;
      const Rect& b = rooms[j].rect;
      Adjacency adj{i, j, 0, 0, 0, 0};
      if (Near(a.z1, b.z0) || Near(b.z1, a.z0)) {
        adj.axis = 0;
        adj.coord = Near(a.z1, b.z0) ? a.z1 : a.z0;
        adj.lo = std::max(a.x0, b.x0);
        adj.hi = std::min(a.x1, b.x1);
      } else if (Near(a.x1, b.x0) || Near(b.x1, a.x0)) {
        adj.axis = 1;
        adj.coord = Near(a.x1, b.x0) ? a.x1 : a.x0;
        adj.lo = std::max(a.z0, b.z0);
        adj.hi = std::min(a.z1, b.z1);
      } else {
        continue;
      }
      // Stairs rooms take doors only on their landing.
      for (int k : {i, j})
        if (rooms[k].stairs && adj.axis == 0) {
          adj.lo = std::max(adj.lo, rooms[k].door_lo);
          adj.hi = std::min(adj.hi, rooms[k].door_hi);
        } else if (rooms[k].stairs) {
          adj.hi = adj.lo;  // no doors on the stairs' short ends
        }
      if (adj.hi - adj.lo >= min_len) out.push_back(adj);
    }
  return out;
}

int FindRoot(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

// Spanning tree over adjacencies (random order, corridors first), plus extra
// doors that close loops. Returns the chosen adjacencies.
std::vector<Adjacency> ChooseDoors(const std::vector<PlanRoom>& rooms, std::vector<Adjacency> adj, core::Rng& rng) {
  std::vector<double> key(adj.size());
  for (size_t i = 0; i < adj.size(); ++i) {
    bool hub = rooms[adj[i].a].corridor || rooms[adj[i].b].corridor;
    key[i] = rng.Uniform() + (hub ? -1.0 : 0.0);
  }
  std::vector<size_t> order(adj.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return key[a] < key[b]; });
  std::vector<int> parent(rooms.size());
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<Adjacency> chosen, rest;
  for (size_t i : order) {
    int ra = FindRoot(parent, adj[i].a), rb = FindRoot(parent, adj[i].b);
    if (ra != rb) {
      parent[ra] = rb;
      chosen.push_back(adj[i]);
    } else if (!rooms[adj[i].a].stairs && !rooms[adj[i].b].stairs) {
      rest.push_back(adj[i]);
    }
  }
  int extra =
      std::min<int>(static_cast<int>(rest.size()), 1 + static_cast<int>(rng.UniformInt(0, rooms.size() >= 7 ? 2 : 1)));
  for (int i = 0; i < extra; ++i) chosen.push_back(rest[i]);
  return chosen;
}

void AssignTypes(std::vector<PlanRoom>* rooms, const std::vector<int>& ids, bool ground, bool single, core::Rng& rng) {
  std::vector<int> plain;
  for (int i : ids) {
    PlanRoom& r = (*rooms)[i];
    if (r.stairs)
      r.type = RoomType::kStairs;
    else if (r.corridor)
      r.type = RoomType::kHallway;
    else
      plain.push_back(i);
  }
  std::sort(plain.begin(), plain.end(),
            [&](int a, int b) { return (*rooms)[a].rect.area() > (*rooms)[b].rect.area(); });
  using T = RoomType;
  std::vector<T> large, small;
  if (single) {
    large = {T::kLivingRoom, T::kKitchen,    T::kBedroom, T::kDiningRoom, T::kBedroom,
             T::kOffice,     T::kFamilyRoom, T::kBedroom, T::kBedroom};
    small = {T::kBathroom, T::kLaundryRoom, T::kCloset, T::kBathroom};
  } else if (ground) {
    large = {T::kLivingRoom, T::kKitchen, T::kDiningRoom, T::kOffice, T::kFamilyRoom, T::kBedroom};
    small = {T::kBathroom, T::kLaundryRoom, T::kCloset};
  } else {
    large = {T::kBedroom, T::kBedroom, T::kFamilyRoom, T::kOffice, T::kBedroom, T::kBedroom};
    small = {T::kBathroom, T::kCloset, T::kBathroom};
  }
  if (rng.Bernoulli(0.5) && large.size() > 2) std::swap(large[1], large[2]);
  int n = static_cast<int>(plain.size());
  int n_small = std::min<int>(static_cast<int>(small.size()), std::max(1, n / 4));
  if (n <= 2) n_small = n - 1;
  for (int k = 0; k < n; ++k) {
    int from_end = n - 1 - k;
    T t = from_end < n_small ? small[from_end] : large[std::min<size_t>(k, large.size() - 1)];
    (*rooms)[plain[k]].type = t;
  }
}

class HouseBuilder {
 public:
  explicit HouseBuilder(const HouseOptions& o) : opt_(o), rng_(o.seed * 0x9e3779b97f4a7c15ULL + 17) {}

  core::Result<Scene> Build() {
    if (opt_.floors < 1 || opt_.floors > 2)
      return core::Status::InvalidArgument("floors must be 1 or 2, got {}", opt_.floors);
    if (opt_.min_rooms < 2 || opt_.max_rooms < opt_.min_rooms || opt_.max_rooms > 16)
      return core::Status::InvalidArgument("rooms range [{}, {}] must be within [2, 16]", opt_.min_rooms,
                                           opt_.max_rooms);
    int n_total = static_cast<int>(rng_.UniformInt(opt_.min_rooms, opt_.max_rooms));
    if (opt_.floors == 2) n_total = std::max(n_total, 4);
    PlanHouse(n_total);
    std::vector<Adjacency> adj = FindAdjacencies(rooms_);
    std::vector<Adjacency> doors = ChooseDoors(rooms_, adj, rng_);
    for (int f = 0; f < opt_.floors; ++f) {
      std::vector<int> ids;
      for (int i = 0; i < static_cast<int>(rooms_.size()); ++i)
        if (rooms_[i].floor == f) ids.push_back(i);
      AssignTypes(&rooms_, ids, f == 0, opt_.floors == 1, rng_);
    }
    FillSemantics(doors);
    for (int f = 0; f < opt_.floors; ++f) BuildWalls(f);
    BuildFloorsAndCeilings();
    if (opt_.floors == 2) BuildStairs();
    if (opt_.furnish) Furnish();
    Scene scene;
    scene.mesh = std::move(mesh_);
    scene.semantics = std::move(sem_);
    return scene;
  }

 private:
  float FloorY(int f) const { return f * kStoreyHeight; }

  void PlanHouse(int n_total) {
    int per_floor[2] = {n_total, 0};
    if (opt_.floors == 2) {
      per_floor[0] = (n_total + 1) / 2;
      per_floor[1] = n_total - per_floor[0];
    }
    int biggest = std::max(per_floor[0], per_floor[1]);
    float area = biggest * static_cast<float>(rng_.Uniform(12.0, 17.0));
    float aspect = static_cast<float>(rng_.Uniform(0.75, 1.35));
    float w = Snap(std::max(std::sqrt(area * aspect), 6.0f));
    float d = Snap(std::max(area / w, 5.5f));
    Rect footprint{0, 0, w, d};
    if (opt_.floors == 2) {
      // A stair strip along the north wall spans the footprint on both floors:
      // bottom landing, 18 steps rising along +x, top landing on the upper floor.
      footprint.x1 = w = std::max(w, 9.5f);
      footprint.z1 = d + kStairWidth;
      stair_x0_ = 2.0f;
      stair_x1_ = stair_x0_ + kStairSteps * kStairTread;
      Rect strip{0, 0, w, kStairWidth};
      Rect rest{0, kStairWidth, w, footprint.z1};
      for (int f = 0; f < 2; ++f) {
        PlanRoom s{strip, f};
        s.stairs = true;
        s.door_lo = f == 0 ? 0.0f : stair_x1_;
        s.door_hi = f == 0 ? stair_x0_ : w;
        rooms_.push_back(s);
        for (auto& r : Partition(rest, per_floor[f], f, rng_)) rooms_.push_back(r);
      }
    } else {
      rooms_ = Partition(footprint, per_floor[0], 0, rng_);
    }
    // Centre the house on the origin so coordinates look like a real scan's.
    offset_ = Vec3(-Snap(footprint.x1 / 2), 0, -Snap(footprint.z1 / 2));
  }

  void FillSemantics(const std::vector<Adjacency>& doors) {
    sem_.seed = opt_.seed;
    sem_.floors = opt_.floors;
    for (int i = 0; i < static_cast<int>(rooms_.size()); ++i) {
      const PlanRoom& p = rooms_[i];
      Room r;
      r.id = i;
      r.type = p.type;
      r.name = RoomTypeName(p.type);
      r.floor = p.floor;
      r.floor_y = FloorY(p.floor);
      const Rect& q = p.rect;
      // Counter-clockwise seen from above (+y up, x right, z towards the viewer).
      r.polygon = {Vec2(q.x0 + offset_.x(), q.z0 + offset_.z()), Vec2(q.x0 + offset_.x(), q.z1 + offset_.z()),
                   Vec2(q.x1 + offset_.x(), q.z1 + offset_.z()), Vec2(q.x1 + offset_.x(), q.z0 + offset_.z())};
      sem_.rooms.push_back(r);
    }
    for (const Adjacency& a : doors) {
      const float margin = kDoorWidth / 2 + 0.2f;
      float c = Snap(static_cast<float>(rng_.Uniform(a.lo + margin, a.hi - margin)));
      c = std::clamp(c, a.lo + kDoorWidth / 2 + 0.1f, a.hi - kDoorWidth / 2 - 0.1f);
      int floor = rooms_[a.a].floor;
      openings_.push_back({floor, a.axis, a.coord, c});
      Door d;
      d.id = static_cast<int>(sem_.doors.size());
      d.rooms = {a.a, a.b};
      d.axis = a.axis;
      d.width = kDoorWidth;
      d.position = a.axis == 0 ? Vec3(c, FloorY(floor), a.coord) : Vec3(a.coord, FloorY(floor), c);
      d.position += offset_;
      sem_.rooms[a.a].doors.push_back(d.id);
      sem_.rooms[a.b].doors.push_back(d.id);
      sem_.doors.push_back(d);
    }
  }

  // Adds a wall box; each face is labelled by the room it faces.
  void AddWallBox(const Vec3& lo, const Vec3& hi, int floor) {
    Mesh box;
    box.AddBox(lo + offset_, hi + offset_, {});
    for (size_t t = 0; t < box.triangles.size(); ++t) {
      const auto& tri = box.triangles[t];
      Vec3 c = (box.positions[tri[0]] + box.positions[tri[1]] + box.positions[tri[2]]) / 3.0f;
      Vec3 probe = c + box.TriangleNormal(t) * 0.2f;
      probe.y() = FloorY(floor);
      int room = sem_.RoomAt(probe);
      TriangleLabel& l = box.labels[t];
      l.category = static_cast<int32_t>(Category::kWall);
      l.room = room;
      l.color = room >= 0 ? RoomWallColor(sem_.rooms[room].type) : CategoryColor(Category::kWall);
    }
    mesh_.Append(box);
  }

  void BuildWalls(int floor) {
    // Union of room edges per wall line, then cut at door openings.
    std::map<std::pair<int, long>, std::vector<std::pair<float, float>>> lines;
    auto key = [](int axis, float coord) { return std::make_pair(axis, std::lround(coord * 1000)); };
    for (const PlanRoom& p : rooms_) {
      if (p.floor != floor) continue;
      const Rect& r = p.rect;
      lines[key(0, r.z0)].push_back({r.x0, r.x1});
      lines[key(0, r.z1)].push_back({r.x0, r.x1});
      lines[key(1, r.x0)].push_back({r.z0, r.z1});
      lines[key(1, r.x1)].push_back({r.z0, r.z1});
    }
    const float t = kWallThickness / 2, y0 = FloorY(floor), y1 = y0 + kStoreyHeight;
    for (auto& [k, spans] : lines) {
      const int axis = k.first;
      const float coord = k.second / 1000.0f;
      std::sort(spans.begin(), spans.end());
      std::vector<std::pair<float, float>> merged;
      for (const auto& s : spans) {
        if (!merged.empty() && s.first <= merged.back().second + 1e-3f)
          merged.back().second = std::max(merged.back().second, s.second);
        else
          merged.push_back(s);
      }
      std::vector<float> doors;
      for (const Opening& o : openings_)
        if (o.floor == floor && o.axis == axis && Near(o.coord, coord)) doors.push_back(o.center);
      std::sort(doors.begin(), doors.end());
      auto box = [&](float a, float b, float ya, float yb) {
        if (b - a < 1e-4f) return;
        if (axis == 0)
          AddWallBox(Vec3(a, ya, coord - t), Vec3(b, yb, coord + t), floor);
        else
          AddWallBox(Vec3(coord - t, ya, a), Vec3(coord + t, yb, b), floor);
      };
      for (const auto& [lo, hi] : merged) {
        float cursor = lo - t;
        for (float c : doors) {
          if (c < lo || c > hi) continue;
          box(cursor, c - kDoorWidth / 2, y0, y1);
          box(c - kDoorWidth / 2, c + kDoorWidth / 2, y0 + kDoorHeight, y1);  // lintel
          cursor = c + kDoorWidth / 2;
        }
        box(cursor, hi + t, y0, y1);
      }
    }
  }

  void BuildFloorsAndCeilings() {
    for (int i = 0; i < static_cast<int>(rooms_.size()); ++i) {
      const PlanRoom& p = rooms_[i];
      const Rect& r = p.rect;
      const float y = FloorY(p.floor), yc = y + kStoreyHeight - kCeilingGap;
      TriangleLabel floor_label{i, static_cast<int32_t>(Category::kFloor), RoomFloorColor(p.type)};
      TriangleLabel ceil_label{i, static_cast<int32_t>(Category::kCeiling), CategoryColor(Category::kCeiling)};
      float fx0 = r.x0, fx1 = r.x1;
      if (p.stairs) {
        // Ground floor: only the bottom landing has a floor at y; the upper
        // floor's landing is the top of the block under it (BuildStairs).
        if (p.floor == 0)
          fx1 = stair_x0_;
        else
          fx0 = fx1;  // none
      }
      if (fx1 > fx0)
        mesh_.AddQuad(Vec3(fx0, y, r.z0) + offset_, Vec3(fx0, y, r.z1) + offset_, Vec3(fx1, y, r.z1) + offset_,
                      Vec3(fx1, y, r.z0) + offset_, floor_label);
      bool has_ceiling = !(p.stairs && p.floor == 0);
      if (has_ceiling)
        mesh_.AddQuad(Vec3(r.x0, yc, r.z0) + offset_, Vec3(r.x1, yc, r.z0) + offset_, Vec3(r.x1, yc, r.z1) + offset_,
                      Vec3(r.x0, yc, r.z1) + offset_, ceil_label);
    }
  }

  void BuildStairs() {
    int lower = -1, upper = -1;
    for (int i = 0; i < static_cast<int>(rooms_.size()); ++i)
      if (rooms_[i].stairs) (rooms_[i].floor == 0 ? lower : upper) = i;
    const Rect& r = rooms_[lower].rect;
    TriangleLabel label{lower, static_cast<int32_t>(Category::kStairs), CategoryColor(Category::kStairs)};
    const float rise = kStoreyHeight / kStairSteps;
    for (int s = 0; s < kStairSteps; ++s) {
      float x0 = stair_x0_ + s * kStairTread;
      mesh_.AddBox(Vec3(x0, 0, r.z0) + offset_, Vec3(x0 + kStairTread, (s + 1) * rise, r.z1) + offset_, label);
    }
    TriangleLabel landing{upper, static_cast<int32_t>(Category::kFloor), RoomFloorColor(RoomType::kStairs)};
    mesh_.AddBox(Vec3(stair_x1_, 0, r.z0) + offset_, Vec3(r.x1, kStoreyHeight, r.z1) + offset_, landing);
  }

  void Furnish() {
    for (int i = 0; i < static_cast<int>(rooms_.size()); ++i) {
      const PlanRoom& p = rooms_[i];
      if (p.stairs) continue;
      RoomInterior in;
      in.room_id = i;
      in.type = p.type;
      const float t = kWallThickness / 2;
      in.x0 = p.rect.x0 + t + offset_.x();
      in.x1 = p.rect.x1 - t + offset_.x();
      in.z0 = p.rect.z0 + t + offset_.z();
      in.z1 = p.rect.z1 - t + offset_.z();
      in.floor_y = FloorY(p.floor);
      for (int d : sem_.rooms[i].doors) in.doors.push_back(sem_.doors[d].position);
      core::Rng room_rng = rng_.Fork();
      FurnishRoom(in, room_rng, &mesh_, &sem_.objects);
    }
  }

  HouseOptions opt_;
  core::Rng rng_;
  std::vector<PlanRoom> rooms_;
  std::vector<Opening> openings_;
  SceneSemantics sem_;
  Mesh mesh_;
  Vec3 offset_ = Vec3::Zero();
  float stair_x0_ = 0, stair_x1_ = 0;
};

}  // namespace

core::Result<Scene> GenerateHouse(const HouseOptions& options) { return HouseBuilder(options).Build(); }

}  // namespace law::scene
