#include "common/scene/semantics.h"

#include <climits>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace law::scene {
namespace {

using json = nlohmann::json;

constexpr const char* kRoomNames[kNumRoomTypes] = {"bedroom",     "bathroom",    "kitchen", "living room",
                                                   "dining room", "hallway",     "office",  "laundry room",
                                                   "closet",      "family room", "stairs"};

constexpr const char* kCategoryNames[kNumCategories] = {
    "wall", "floor",   "ceiling", "stairs",  "bed",   "sofa",    "table", "chair",     "toilet",
    "sink", "bathtub", "fridge",  "counter", "plant", "tv",      "shelf", "rug",       "piano",
    "desk", "dresser", "stove",   "washer",  "dryer", "cabinet", "lamp",  "fireplace", "bench"};

constexpr Rgb kCategoryColors[kNumCategories] = {
    {200, 200, 200}, {150, 150, 150}, {235, 235, 230}, {140, 100, 70},   // structure
    {70, 90, 200},   {200, 60, 60},   {150, 95, 45},   {220, 150, 40},   // bed sofa table chair
    {245, 245, 250}, {120, 200, 220}, {180, 230, 240}, {210, 210, 215},  // toilet sink tub fridge
    {110, 110, 120}, {40, 170, 60},   {20, 20, 25},    {160, 120, 200},  // counter plant tv shelf
    {200, 80, 150},  {15, 15, 15},    {120, 70, 30},   {230, 120, 90},   // rug piano desk dresser
    {60, 60, 60},    {240, 240, 240}, {190, 190, 200}, {170, 130, 90},   // stove washer dryer cab
    {250, 220, 90},  {150, 40, 30},   {100, 140, 110}};                  // lamp fireplace bench

constexpr Rgb kWallColors[kNumRoomTypes] = {{205, 190, 225}, {190, 225, 230}, {240, 225, 180}, {230, 210, 190},
                                            {225, 200, 170}, {215, 215, 205}, {195, 215, 195}, {200, 210, 235},
                                            {210, 200, 190}, {235, 205, 205}, {200, 195, 185}};

}  // namespace

const char* RoomTypeName(RoomType t) { return kRoomNames[static_cast<int>(t)]; }
const char* CategoryName(Category c) { return kCategoryNames[static_cast<int>(c)]; }

std::optional<RoomType> RoomTypeFromName(const std::string& name) {
  for (int i = 0; i < kNumRoomTypes; ++i)
    if (name == kRoomNames[i]) return static_cast<RoomType>(i);
  return std::nullopt;
}

std::optional<Category> CategoryFromName(const std::string& name) {
  for (int i = 0; i < kNumCategories; ++i)
    if (name == kCategoryNames[i]) return static_cast<Category>(i);
  return std::nullopt;
}

Rgb CategoryColor(Category c) { return kCategoryColors[static_cast<int>(c)]; }
Rgb RoomWallColor(RoomType t) { return kWallColors[static_cast<int>(t)]; }
Rgb RoomFloorColor(RoomType t) {
  Rgb w = kWallColors[static_cast<int>(t)];
  return {static_cast<uint8_t>(w[0] * 0.55), static_cast<uint8_t>(w[1] * 0.5), static_cast<uint8_t>(w[2] * 0.45)};
}

namespace {
bool InPolygon(const std::vector<geometry::Vec2>& poly, float x, float z) {
  bool inside = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const auto& a = poly[i];
    const auto& b = poly[j];
    if ((a.y() > z) != (b.y() > z) && x < (b.x() - a.x()) * (z - a.y()) / (b.y() - a.y()) + a.x()) inside = !inside;
  }
  return inside;
}
}  // namespace

int SceneSemantics::RoomAt(const geometry::Vec3& p) const {
  int best = -1;
  float best_dy = INFINITY;
  for (const auto& r : rooms) {
    float dy = std::fabs(p.y() - r.floor_y);
    if (dy < best_dy && InPolygon(r.polygon, p.x(), p.z())) {
      best = r.id;
      best_dy = dy;
    }
  }
  return best;
}

namespace {

json Vec3Json(const geometry::Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }

core::Result<geometry::Vec3> Vec3From(const json& j, const std::string& field) {
  if (!j.is_array() || j.size() != 3)
    return core::Status::Corruption("{}: expected [x, y, z], got {}", field, j.dump());
  geometry::Vec3 v;
  for (int i = 0; i < 3; ++i) {
    if (!j[i].is_number()) return core::Status::Corruption("{}[{}]: expected a number, got {}", field, i, j[i].dump());
    v[i] = j[i].get<float>();
    if (!std::isfinite(v[i])) return core::Status::Corruption("{}[{}]: value {} is not finite", field, i, v[i]);
  }
  return v;
}

// Typed reads of the sidecar's numbers. nlohmann's get<int>() converts a float (undefined
// behaviour out of int's range: -9.2e18) and wraps a wide integer, and get<float>() turns
// 1e300 into infinity; these throw FieldError instead, which the reader reports.
struct FieldError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

int Int(const json& j, const char* field) {
  if (j.is_number_unsigned() ? j.get<uint64_t>() <= static_cast<uint64_t>(INT_MAX)
                             : j.is_number_integer() && j.get<int64_t>() >= INT_MIN && j.get<int64_t>() <= INT_MAX)
    return j.get<int>();
  throw FieldError(fmt::format("{}: expected an integer, got {}", field, j.dump().substr(0, 40)));
}

float Float(const json& j, const char* field) {
  const double v = j.is_number() ? j.get<double>() : NAN;
  if (!std::isfinite(v) || std::fabs(v) > std::numeric_limits<float>::max())
    throw FieldError(fmt::format("{}: expected a finite number, got {}", field, j.dump().substr(0, 40)));
  return static_cast<float>(v);
}

// A list of `n` integers (n = 0: of any length).
std::vector<int> Ints(const json& j, const char* field, size_t n = 0) {
  if (!j.is_array() || (n && j.size() != n))
    throw FieldError(fmt::format("{}: expected a list of {}integers, got {}", field, n ? std::to_string(n) + " " : "",
                                 j.dump().substr(0, 40)));
  std::vector<int> out;
  for (const auto& v : j) out.push_back(Int(v, field));
  return out;
}

}  // namespace

std::string SemanticsToJson(const SceneSemantics& s) {
  json j;
  j["format"] = "law-scene-semantics";
  j["version"] = SceneSemantics::kFormatVersion;
  j["seed"] = s.seed;
  j["floors"] = s.floors;
  json cats = json::array();
  for (int i = 0; i < kNumCategories; ++i) cats.push_back(kCategoryNames[i]);
  j["categories"] = cats;
  json rooms = json::array();
  for (const auto& r : s.rooms) {
    json poly = json::array();
    for (const auto& p : r.polygon) poly.push_back({p.x(), p.y()});
    rooms.push_back({{"id", r.id},
                     {"type", RoomTypeName(r.type)},
                     {"name", r.name},
                     {"floor", r.floor},
                     {"floor_y", r.floor_y},
                     {"polygon", poly},
                     {"doors", r.doors}});
  }
  j["rooms"] = rooms;
  json doors = json::array();
  for (const auto& d : s.doors)
    doors.push_back(
        {{"id", d.id}, {"rooms", d.rooms}, {"position", Vec3Json(d.position)}, {"width", d.width}, {"axis", d.axis}});
  j["doors"] = doors;
  json objects = json::array();
  for (const auto& o : s.objects)
    objects.push_back({{"id", o.id},
                       {"category", CategoryName(o.category)},
                       {"room", o.room},
                       {"position", Vec3Json(o.position)},
                       {"bbox_min", Vec3Json(o.bbox.min)},
                       {"bbox_max", Vec3Json(o.bbox.max)},
                       {"heading", o.heading}});
  j["objects"] = objects;
  return j.dump(1);
}

core::Result<SceneSemantics> SemanticsFromJson(const std::string& text, const std::string& origin) {
  using core::Status;
  json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return Status::Corruption("{}: not valid JSON", origin);
  if (!j.is_object()) return Status::Corruption("{}: top level is not an object", origin);
  // Not j.value(): it throws (outside the try below) when the field has another type.
  const auto format = j.find("format"), version = j.find("version");
  if (format == j.end() || !format->is_string() || *format != "law-scene-semantics")
    return Status::Corruption("{}: field 'format' is {}, expected 'law-scene-semantics'", origin,
                              format == j.end() ? "missing" : format->dump().substr(0, 60));
  if (version == j.end() || !version->is_number_integer() || *version != SceneSemantics::kFormatVersion)
    return Status::Corruption("{}: unsupported version {} (this build reads {})", origin,
                              version == j.end() ? "none" : version->dump().substr(0, 60),
                              SceneSemantics::kFormatVersion);
  SceneSemantics s;
  try {
    if (!j.at("seed").is_number_unsigned()) throw FieldError("seed: expected an unsigned integer");
    s.seed = j.at("seed").get<uint64_t>();
    s.floors = Int(j.at("floors"), "floors");
    for (const auto& r : j.at("rooms")) {
      Room room;
      room.id = Int(r.at("id"), "room id");
      auto type = RoomTypeFromName(r.at("type").get<std::string>());
      if (!type)
        return Status::Corruption("{}: room {}: unknown type '{}'", origin, room.id, r.at("type").get<std::string>());
      room.type = *type;
      room.name = r.at("name").get<std::string>();
      room.floor = Int(r.at("floor"), "floor");
      room.floor_y = Float(r.at("floor_y"), "floor_y");
      for (const auto& p : r.at("polygon"))
        room.polygon.emplace_back(Float(p.at(0), "polygon"), Float(p.at(1), "polygon"));
      if (room.polygon.size() < 3)
        return Status::Corruption("{}: room {}: polygon has {} points, need 3", origin, room.id, room.polygon.size());
      room.doors = Ints(r.at("doors"), "room doors");
      s.rooms.push_back(std::move(room));
    }
    for (const auto& d : j.at("doors")) {
      Door door;
      door.id = Int(d.at("id"), "door id");
      const std::vector<int> rooms = Ints(d.at("rooms"), "door rooms", 2);
      door.rooms = {rooms[0], rooms[1]};
      LAW_ASSIGN_OR_RETURN(door.position,
                           Vec3From(d.at("position"), fmt::format("{}: door {} position", origin, door.id)));
      door.width = Float(d.at("width"), "door width");
      door.axis = Int(d.at("axis"), "door axis");
      s.doors.push_back(door);
    }
    for (const auto& o : j.at("objects")) {
      Object obj;
      obj.id = Int(o.at("id"), "object id");
      auto cat = CategoryFromName(o.at("category").get<std::string>());
      if (!cat)
        return Status::Corruption("{}: object {}: unknown category '{}'", origin, obj.id,
                                  o.at("category").get<std::string>());
      obj.category = *cat;
      obj.room = Int(o.at("room"), "object room");
      std::string where = fmt::format("{}: object {}", origin, obj.id);
      LAW_ASSIGN_OR_RETURN(obj.position, Vec3From(o.at("position"), where + " position"));
      LAW_ASSIGN_OR_RETURN(obj.bbox.min, Vec3From(o.at("bbox_min"), where + " bbox_min"));
      LAW_ASSIGN_OR_RETURN(obj.bbox.max, Vec3From(o.at("bbox_max"), where + " bbox_max"));
      obj.heading = o.contains("heading") ? Float(o["heading"], "heading") : 0.0f;
      s.objects.push_back(obj);
    }
  } catch (const json::exception& e) {
    return Status::Corruption("{}: {}", origin, e.what());
  } catch (const FieldError& e) {
    return Status::Corruption("{}: {}", origin, e.what());
  }
  // Cross-references.
  for (size_t i = 0; i < s.rooms.size(); ++i)
    if (s.rooms[i].id != static_cast<int>(i))
      return Status::Corruption("{}: rooms[{}] has id {}, expected {}", origin, i, s.rooms[i].id, i);
  for (const auto& d : s.doors)
    for (int r : d.rooms)
      if (r < 0 || r >= static_cast<int>(s.rooms.size()))
        return Status::Corruption("{}: door {} names room {}, house has {} rooms", origin, d.id, r, s.rooms.size());
  return s;
}

}  // namespace law::scene
