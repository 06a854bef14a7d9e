#include "common/scene/furniture.h"

#include <algorithm>
#include <cmath>
#include <deque>

namespace law::scene {
namespace {

using geometry::Vec3;

// A box in an object's local frame: x across, y up, z depth; the object's back
// is +z (against a wall) and its front -z.
struct LocalBox {
  float x0, y0, z0, x1, y1, z1;
};

struct Shape {
  float width = 1, depth = 1;  // footprint along local x and z
  std::vector<LocalBox> boxes;
};

void Legs(Shape* s, float w, float d, float h, float leg = 0.06f, float inset = 0.04f) {
  float xa = -w / 2 + inset, xb = w / 2 - inset - leg, za = -d / 2 + inset, zb = d / 2 - inset - leg;
  for (float x : {xa, xb})
    for (float z : {za, zb}) s->boxes.push_back({x, 0, z, x + leg, h, z + leg});
}

Shape MakeShape(Category c, core::Rng& rng) {
  Shape s;
  auto full = [&](float w, float d, float h) {
    s.width = w;
    s.depth = d;
    s.boxes.push_back({-w / 2, 0, -d / 2, w / 2, h, d / 2});
  };
  switch (c) {
    case Category::kBed: {
      float w = rng.Bernoulli(0.5) ? 1.6f : 1.0f;
      s.width = w;
      s.depth = 2.1f;
      s.boxes.push_back({-w / 2, 0, -1.05f, w / 2, 0.5f, 0.95f});
      s.boxes.push_back({-w / 2, 0, 0.95f, w / 2, 1.1f, 1.05f});
      break;
    }
    case Category::kSofa:
      s.width = 2.0f;
      s.depth = 0.9f;
      s.boxes.push_back({-0.8f, 0, -0.45f, 0.8f, 0.45f, 0.25f});
      s.boxes.push_back({-1.0f, 0, 0.25f, 1.0f, 0.9f, 0.45f});
      s.boxes.push_back({-1.0f, 0, -0.45f, -0.8f, 0.65f, 0.25f});
      s.boxes.push_back({0.8f, 0, -0.45f, 1.0f, 0.65f, 0.25f});
      break;
    case Category::kTable: {
      float w = static_cast<float>(rng.Uniform(1.2, 1.8)), d = 0.9f;
      s.width = w;
      s.depth = d;
      s.boxes.push_back({-w / 2, 0.72f, -d / 2, w / 2, 0.77f, d / 2});
      Legs(&s, w, d, 0.72f);
      break;
    }
    case Category::kChair:
      s.width = 0.45f;
      s.depth = 0.45f;
      s.boxes.push_back({-0.225f, 0.42f, -0.225f, 0.225f, 0.47f, 0.225f});
      s.boxes.push_back({-0.225f, 0.47f, 0.18f, 0.225f, 0.95f, 0.225f});
      Legs(&s, 0.45f, 0.45f, 0.42f, 0.04f, 0.0f);
      break;
    case Category::kToilet:
      s.width = 0.4f;
      s.depth = 0.65f;
      s.boxes.push_back({-0.2f, 0, -0.325f, 0.2f, 0.42f, 0.1f});
      s.boxes.push_back({-0.2f, 0, 0.1f, 0.2f, 0.8f, 0.325f});
      break;
    case Category::kSink:
      full(0.6f, 0.5f, 0.85f);
      s.boxes.push_back({-0.03f, 0.85f, 0.1f, 0.03f, 1.05f, 0.2f});  // faucet
      break;
    case Category::kBathtub: {
      s.width = 1.6f;
      s.depth = 0.75f;
      const float t = 0.08f, h = 0.55f;
      s.boxes.push_back({-0.8f, 0, -0.375f, 0.8f, 0.1f, 0.375f});
      s.boxes.push_back({-0.8f, 0, -0.375f, 0.8f, h, -0.375f + t});
      s.boxes.push_back({-0.8f, 0, 0.375f - t, 0.8f, h, 0.375f});
      s.boxes.push_back({-0.8f, 0, -0.375f, -0.8f + t, h, 0.375f});
      s.boxes.push_back({0.8f - t, 0, -0.375f, 0.8f, h, 0.375f});
      break;
    }
    case Category::kFridge:
      full(0.8f, 0.7f, 1.8f);
      break;
    case Category::kCounter:
      full(static_cast<float>(rng.Uniform(1.6, 2.6)), 0.6f, 0.9f);
      break;
    case Category::kPlant:
      s.width = 0.6f;
      s.depth = 0.6f;
      s.boxes.push_back({-0.18f, 0, -0.18f, 0.18f, 0.4f, 0.18f});
      s.boxes.push_back({-0.3f, 0.4f, -0.3f, 0.3f, 1.2f, 0.3f});
      break;
    case Category::kTv:
      s.width = 1.4f;
      s.depth = 0.45f;
      s.boxes.push_back({-0.7f, 0, -0.225f, 0.7f, 0.5f, 0.225f});
      s.boxes.push_back({-0.6f, 0.55f, 0.05f, 0.6f, 1.25f, 0.11f});
      s.boxes.push_back({-0.05f, 0.5f, 0.05f, 0.05f, 0.55f, 0.11f});
      break;
    case Category::kShelf:
      s.width = 1.0f;
      s.depth = 0.35f;
      s.boxes.push_back({-0.5f, 0, -0.175f, -0.46f, 1.8f, 0.175f});
      s.boxes.push_back({0.46f, 0, -0.175f, 0.5f, 1.8f, 0.175f});
      s.boxes.push_back({-0.46f, 0, 0.135f, 0.46f, 1.8f, 0.175f});
      for (float y : {0.0f, 0.45f, 0.9f, 1.35f, 1.76f})
        s.boxes.push_back({-0.46f, y, -0.175f, 0.46f, y + 0.04f, 0.135f});
      break;
    case Category::kRug:
      full(static_cast<float>(rng.Uniform(1.8, 2.6)), static_cast<float>(rng.Uniform(1.2, 1.8)), 0.02f);
      break;
    case Category::kPiano:
      s.width = 1.5f;
      s.depth = 0.6f;
      s.boxes.push_back({-0.75f, 0, -0.1f, 0.75f, 1.2f, 0.3f});
      s.boxes.push_back({-0.75f, 0.65f, -0.3f, 0.75f, 0.75f, -0.1f});
      break;
    case Category::kDesk:
      s.width = 1.3f;
      s.depth = 0.65f;
      s.boxes.push_back({-0.65f, 0.72f, -0.325f, 0.65f, 0.76f, 0.325f});
      s.boxes.push_back({-0.65f, 0, -0.325f, -0.6f, 0.72f, 0.325f});
      s.boxes.push_back({0.6f, 0, -0.325f, 0.65f, 0.72f, 0.325f});
      break;
    case Category::kDresser:
      full(1.2f, 0.5f, 0.9f);
      break;
    case Category::kStove:
      full(0.75f, 0.65f, 0.9f);
      break;
    case Category::kWasher:
      full(0.65f, 0.65f, 0.9f);
      break;
    case Category::kDryer:
      full(0.65f, 0.65f, 0.9f);
      break;
    case Category::kCabinet:
      full(0.9f, 0.45f, 1.1f);
      break;
    case Category::kLamp:
      s.width = 0.4f;
      s.depth = 0.4f;
      s.boxes.push_back({-0.15f, 0, -0.15f, 0.15f, 0.05f, 0.15f});
      s.boxes.push_back({-0.025f, 0.05f, -0.025f, 0.025f, 1.35f, 0.025f});
      s.boxes.push_back({-0.2f, 1.3f, -0.2f, 0.2f, 1.65f, 0.2f});
      break;
    case Category::kFireplace:
      s.width = 1.6f;
      s.depth = 0.45f;
      s.boxes.push_back({-0.8f, 0, -0.225f, -0.5f, 1.1f, 0.225f});
      s.boxes.push_back({0.5f, 0, -0.225f, 0.8f, 1.1f, 0.225f});
      s.boxes.push_back({-0.8f, 0.8f, -0.225f, 0.8f, 1.2f, 0.225f});
      s.boxes.push_back({-0.5f, 0, 0.1f, 0.5f, 0.8f, 0.225f});
      break;
    case Category::kBench:
      full(1.2f, 0.4f, 0.45f);
      break;
    default:
      full(0.5f, 0.5f, 0.5f);
      break;
  }
  return s;
}

// Where an object goes in the room.
enum class Spot { kWall, kCenter, kCorner };

struct Item {
  Category category;
  double probability;
  Spot spot;
};

std::vector<Item> ItemsFor(RoomType t) {
  using C = Category;
  using S = Spot;
  switch (t) {
    case RoomType::kBedroom:
      return {{C::kRug, 0.5, S::kCenter},  {C::kBed, 1.0, S::kWall},   {C::kDresser, 0.8, S::kWall},
              {C::kLamp, 0.6, S::kCorner}, {C::kShelf, 0.4, S::kWall}, {C::kPlant, 0.4, S::kCorner},
              {C::kTv, 0.3, S::kWall},     {C::kDesk, 0.2, S::kWall}};
    case RoomType::kBathroom:
      return {{C::kToilet, 1.0, S::kWall},
              {C::kSink, 1.0, S::kWall},
              {C::kBathtub, 0.8, S::kWall},
              {C::kCabinet, 0.3, S::kWall},
              {C::kPlant, 0.2, S::kCorner}};
    case RoomType::kKitchen:
      return {{C::kCounter, 1.0, S::kWall}, {C::kFridge, 1.0, S::kWall},  {C::kStove, 1.0, S::kWall},
              {C::kSink, 0.7, S::kWall},    {C::kTable, 0.5, S::kCenter}, {C::kCabinet, 0.4, S::kWall},
              {C::kPlant, 0.3, S::kCorner}};
    case RoomType::kLivingRoom:
      return {{C::kRug, 0.8, S::kCenter},     {C::kSofa, 1.0, S::kWall},   {C::kTv, 0.9, S::kWall},
              {C::kPlant, 0.7, S::kCorner},   {C::kPiano, 0.3, S::kWall},  {C::kShelf, 0.5, S::kWall},
              {C::kFireplace, 0.4, S::kWall}, {C::kLamp, 0.6, S::kCorner}, {C::kChair, 0.4, S::kWall}};
    case RoomType::kDiningRoom:
      return {{C::kRug, 0.5, S::kCenter},
              {C::kTable, 1.0, S::kCenter},
              {C::kCabinet, 0.6, S::kWall},
              {C::kPlant, 0.5, S::kCorner},
              {C::kLamp, 0.3, S::kCorner}};
    case RoomType::kHallway:
      return {{C::kPlant, 0.6, S::kCorner}, {C::kBench, 0.5, S::kWall}, {C::kShelf, 0.3, S::kWall}};
    case RoomType::kOffice:
      return {{C::kDesk, 1.0, S::kWall},    {C::kShelf, 0.8, S::kWall},   {C::kLamp, 0.5, S::kCorner},
              {C::kPlant, 0.5, S::kCorner}, {C::kCabinet, 0.4, S::kWall}, {C::kSofa, 0.2, S::kWall}};
    case RoomType::kLaundryRoom:
      return {{C::kWasher, 1.0, S::kWall},
              {C::kDryer, 1.0, S::kWall},
              {C::kSink, 0.5, S::kWall},
              {C::kShelf, 0.6, S::kWall},
              {C::kCabinet, 0.4, S::kWall}};
    case RoomType::kCloset:
      return {{C::kShelf, 1.0, S::kWall}, {C::kDresser, 0.5, S::kWall}, {C::kCabinet, 0.5, S::kWall}};
    case RoomType::kFamilyRoom:
      return {{C::kRug, 0.6, S::kCenter},   {C::kSofa, 1.0, S::kWall},    {C::kTv, 0.8, S::kWall},
              {C::kTable, 0.5, S::kCenter}, {C::kPlant, 0.5, S::kCorner}, {C::kShelf, 0.4, S::kWall},
              {C::kPiano, 0.2, S::kWall},   {C::kLamp, 0.4, S::kCorner}};
    default:
      return {};
  }
}

struct Footprint {
  float x0, z0, x1, z1;
  bool Overlaps(const Footprint& o, float gap) const {
    return x0 < o.x1 + gap && o.x0 < x1 + gap && z0 < o.z1 + gap && o.z0 < z1 + gap;
  }
};

// Occupancy of a room on a 0.1 m grid, for the doorway reachability check.
class RoomGrid {
 public:
  static constexpr float kCell = 0.1f;
  static constexpr float kInflate = 0.15f;  // agent radius 0.1 plus margin

  explicit RoomGrid(const RoomInterior& r)
      : r_(r),
        nx_(std::max(1, static_cast<int>((r.x1 - r.x0) / kCell))),
        nz_(std::max(1, static_cast<int>((r.z1 - r.z0) / kCell))),
        blocked_(static_cast<size_t>(nx_) * nz_, 0) {
    // Cells within the agent radius of a wall are not walkable.
    for (int i = 0; i < nx_; ++i)
      for (int k = 0; k < nz_; ++k) {
        float x = r.x0 + (i + 0.5f) * kCell, z = r.z0 + (k + 0.5f) * kCell;
        if (x - r.x0 < kInflate || r.x1 - x < kInflate || z - r.z0 < kInflate || r.z1 - z < kInflate)
          blocked_[Idx(i, k)] = 1;
      }
  }

  void Block(const Footprint& f, std::vector<uint8_t>* cells) const {
    for (int i = 0; i < nx_; ++i)
      for (int k = 0; k < nz_; ++k) {
        float x = r_.x0 + (i + 0.5f) * kCell, z = r_.z0 + (k + 0.5f) * kCell;
        if (x > f.x0 - kInflate && x < f.x1 + kInflate && z > f.z0 - kInflate && z < f.z1 + kInflate)
          (*cells)[Idx(i, k)] = 1;
      }
  }

  // True if, with `extra` blocked too, all doorways are in one free component that
  // holds at least 35% of the room's free cells.
  bool Connected(const Footprint* extra) const {
    std::vector<uint8_t> cells = blocked_;
    if (extra) Block(*extra, &cells);
    std::vector<int> seeds;
    for (const auto& d : r_.doors) {
      // The doorway's entry cell lies just inside the wall the door is on.
      float x = std::clamp(d.x(), r_.x0 + 0.35f, r_.x1 - 0.35f);
      float z = std::clamp(d.z(), r_.z0 + 0.35f, r_.z1 - 0.35f);
      int i = std::clamp(static_cast<int>((x - r_.x0) / kCell), 0, nx_ - 1);
      int k = std::clamp(static_cast<int>((z - r_.z0) / kCell), 0, nz_ - 1);
      if (cells[Idx(i, k)]) return false;
      seeds.push_back(Idx(i, k));
    }
    size_t free_cells = std::count(cells.begin(), cells.end(), 0);
    if (seeds.empty()) return true;
    std::vector<uint8_t> seen(cells.size(), 0);
    std::deque<int> queue{seeds[0]};
    seen[seeds[0]] = 1;
    size_t reached = 0;
    while (!queue.empty()) {
      int c = queue.front();
      queue.pop_front();
      ++reached;
      int i = c / nz_, k = c % nz_;
      const int di[4] = {1, -1, 0, 0}, dk[4] = {0, 0, 1, -1};
      for (int n = 0; n < 4; ++n) {
        int a = i + di[n], b = k + dk[n];
        if (a < 0 || b < 0 || a >= nx_ || b >= nz_) continue;
        int id = Idx(a, b);
        if (cells[id] || seen[id]) continue;
        seen[id] = 1;
        queue.push_back(id);
      }
    }
    for (int s : seeds)
      if (!seen[s]) return false;
    return reached >= 0.35 * free_cells;
  }

  void Commit(const Footprint& f) { Block(f, &blocked_); }

 private:
  int Idx(int i, int k) const { return i * nz_ + k; }
  const RoomInterior& r_;
  int nx_, nz_;
  std::vector<uint8_t> blocked_;
};

class Furnisher {
 public:
  Furnisher(const RoomInterior& room, core::Rng& rng, Mesh* mesh, std::vector<Object>* objects)
      : room_(room), rng_(rng), mesh_(mesh), objects_(objects), grid_(room) {
    // Keep a clear zone in front of each doorway (both sides are handled by each room).
    for (const auto& d : room.doors) {
      const float half = 0.75f, depth = 1.1f;
      Footprint f{d.x() - half, d.z() - half, d.x() + half, d.z() + half};
      if (std::fabs(d.z() - room.z0) < 0.2f)
        f = {d.x() - half, room.z0, d.x() + half, room.z0 + depth};
      else if (std::fabs(d.z() - room.z1) < 0.2f)
        f = {d.x() - half, room.z1 - depth, d.x() + half, room.z1};
      else if (std::fabs(d.x() - room.x0) < 0.2f)
        f = {room.x0, d.z() - half, room.x0 + depth, d.z() + half};
      else if (std::fabs(d.x() - room.x1) < 0.2f)
        f = {room.x1 - depth, d.z() - half, room.x1, d.z() + half};
      keep_clear_.push_back(f);
    }
  }

  void Run() {
    for (const Item& item : ItemsFor(room_.type)) {
      if (!rng_.Bernoulli(item.probability)) continue;
      Shape shape = MakeShape(item.category, rng_);
      bool placed = false;
      for (int attempt = 0; attempt < 40 && !placed; ++attempt) placed = TryPlace(item, shape);
      if (placed && item.category == Category::kTable && item.spot == Spot::kCenter) PlaceChairs();
    }
  }

 private:
  // Footprint of `shape` at centre (cx, cz) with heading a multiple of 90 degrees.
  static Footprint FootprintAt(const Shape& s, float cx, float cz, int quarter) {
    bool swap = quarter % 2 != 0;
    float hw = (swap ? s.depth : s.width) / 2, hd = (swap ? s.width : s.depth) / 2;
    return {cx - hw, cz - hd, cx + hw, cz + hd};
  }

  bool Fits(const Footprint& f, bool walkable) const {
    if (f.x0 < room_.x0 || f.z0 < room_.z0 || f.x1 > room_.x1 || f.z1 > room_.z1) return false;
    if (walkable) {
      for (const auto& o : rugs_)
        if (f.Overlaps(o, 0.0f)) return false;
      return true;
    }
    for (const auto& k : keep_clear_)
      if (f.Overlaps(k, 0.0f)) return false;
    for (const auto& o : solid_)
      if (f.Overlaps(o, 0.05f)) return false;
    return grid_.Connected(&f);
  }

  bool TryPlace(const Item& item, const Shape& shape) {
    const float w = room_.x1 - room_.x0, d = room_.z1 - room_.z0;
    float cx = 0, cz = 0;
    int quarter = 0;  // heading = quarter * 90 degrees
    if (item.spot == Spot::kCenter) {
      quarter = (w >= d) ? 0 : 1;
      cx = room_.x0 + w / 2 + static_cast<float>(rng_.Uniform(-0.15, 0.15)) * w;
      cz = room_.z0 + d / 2 + static_cast<float>(rng_.Uniform(-0.15, 0.15)) * d;
    } else {
      // Back against one of the four walls; quarter chosen so the front faces the room.
      int side = static_cast<int>(rng_.UniformInt(0, 3));
      const int quarters[4] = {2, 0, 3, 1};  // north (z0), south (z1), west (x0), east (x1)
      quarter = quarters[side];
      // The object's width runs along the wall whichever wall it is (quarter turns swap axes).
      const bool along_x = side < 2;
      const float along_len = shape.width;
      float span_lo = along_x ? room_.x0 : room_.z0, span_hi = along_x ? room_.x1 : room_.z1;
      float t;
      if (item.spot == Spot::kCorner)
        t = rng_.Bernoulli(0.5) ? span_lo + along_len / 2 + 0.02f : span_hi - along_len / 2 - 0.02f;
      else
        t = static_cast<float>(rng_.Uniform(span_lo + along_len / 2, span_hi - along_len / 2));
      float off = shape.depth / 2 + 0.01f;
      if (side == 0) {
        cx = t;
        cz = room_.z0 + off;
      }
      if (side == 1) {
        cx = t;
        cz = room_.z1 - off;
      }
      if (side == 2) {
        cz = t;
        cx = room_.x0 + off;
      }
      if (side == 3) {
        cz = t;
        cx = room_.x1 - off;
      }
    }
    Footprint f = FootprintAt(shape, cx, cz, quarter);
    bool walkable = item.category == Category::kRug;
    if (!Fits(f, walkable)) return false;
    Emit(item.category, shape, cx, cz, quarter);
    if (walkable) {
      rugs_.push_back(f);
    } else {
      solid_.push_back(f);
      grid_.Commit(f);
    }
    last_table_ = f;
    return true;
  }

  void PlaceChairs() {
    Shape chair = MakeShape(Category::kChair, rng_);
    const Footprint t = last_table_;
    const float cx = (t.x0 + t.x1) / 2, cz = (t.z0 + t.z1) / 2;
    // Chairs face the table: front (-z local) towards it.
    struct Seat {
      float x, z;
      int quarter;
    };
    std::vector<Seat> seats = {{cx, t.z0 - 0.3f, 2}, {cx, t.z1 + 0.3f, 0}, {t.x0 - 0.3f, cz, 3}, {t.x1 + 0.3f, cz, 1}};
    if (t.x1 - t.x0 > 1.3f) {
      float dx = (t.x1 - t.x0) / 4;
      seats = {{cx - dx, t.z0 - 0.3f, 2}, {cx + dx, t.z0 - 0.3f, 2}, {cx - dx, t.z1 + 0.3f, 0},
               {cx + dx, t.z1 + 0.3f, 0}, {t.x0 - 0.3f, cz, 3},      {t.x1 + 0.3f, cz, 1}};
    }
    for (const Seat& s : seats) {
      Footprint f = FootprintAt(chair, s.x, s.z, s.quarter);
      if (!Fits(f, false)) continue;
      Emit(Category::kChair, chair, s.x, s.z, s.quarter);
      solid_.push_back(f);
      grid_.Commit(f);
    }
  }

  void Emit(Category c, const Shape& shape, float cx, float cz, int quarter) {
    const float heading = quarter * geometry::kPi / 2;
    const float cs = std::round(std::cos(heading)), sn = std::round(std::sin(heading));
    Object obj;
    obj.id = static_cast<int>(objects_->size());
    obj.category = c;
    obj.room = room_.room_id;
    obj.position = Vec3(cx, room_.floor_y, cz);
    obj.heading = heading;
    TriangleLabel label{room_.room_id, static_cast<int32_t>(c), CategoryColor(c)};
    for (const LocalBox& b : shape.boxes) {
      // Rotate the corners about +y by `heading` (x' = x cos + z sin, z' = -x sin + z cos).
      geometry::Aabb box;
      for (float x : {b.x0, b.x1})
        for (float z : {b.z0, b.z1}) {
          float wx = cx + x * cs + z * sn, wz = cz - x * sn + z * cs;
          box.Extend(Vec3(wx, room_.floor_y + b.y0, wz));
          box.Extend(Vec3(wx, room_.floor_y + b.y1, wz));
        }
      mesh_->AddBox(box.min, box.max, label);
      obj.bbox.Extend(box.min);
      obj.bbox.Extend(box.max);
    }
    objects_->push_back(obj);
  }

  const RoomInterior& room_;
  core::Rng& rng_;
  Mesh* mesh_;
  std::vector<Object>* objects_;
  RoomGrid grid_;
  std::vector<Footprint> keep_clear_, solid_, rugs_;
  Footprint last_table_{};
};

}  // namespace

void FurnishRoom(const RoomInterior& room, core::Rng& rng, Mesh* mesh, std::vector<Object>* objects) {
  Furnisher(room, rng, mesh, objects).Run();
}

}  // namespace law::scene
