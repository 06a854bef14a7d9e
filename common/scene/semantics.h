// Semantic description of a house: rooms (type, name, floor, polygon), doors
// between rooms, and objects (category, position, bounding box). Written as the
// JSON sidecar next to a scene's .glb; every name is a word of the R2R vocabulary.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "common/core/status.h"
#include "common/geometry/geometry.h"
#include "common/scene/mesh.h"

namespace law::scene {

enum class RoomType : int {
  kBedroom = 0,
  kBathroom,
  kKitchen,
  kLivingRoom,
  kDiningRoom,
  kHallway,
  kOffice,
  kLaundryRoom,
  kCloset,
  kFamilyRoom,
  kStairs,
  kCount
};

// Category ids: structure first, then furniture. Ids are stable (written to files).
enum class Category : int {
  kWall = 0,
  kFloor,
  kCeiling,
  kStairs,
  kBed,
  kSofa,
  kTable,
  kChair,
  kToilet,
  kSink,
  kBathtub,
  kFridge,
  kCounter,
  kPlant,
  kTv,
  kShelf,
  kRug,
  kPiano,
  kDesk,
  kDresser,
  kStove,
  kWasher,
  kDryer,
  kCabinet,
  kLamp,
  kFireplace,
  kBench,
  kCount
};

inline constexpr int kNumRoomTypes = static_cast<int>(RoomType::kCount);
inline constexpr int kNumCategories = static_cast<int>(Category::kCount);

// Names as R2R words ("living room" is two words, both in the vocabulary).
const char* RoomTypeName(RoomType t);
const char* CategoryName(Category c);
std::optional<RoomType> RoomTypeFromName(const std::string& name);
std::optional<Category> CategoryFromName(const std::string& name);
// Fixed display colours: every object of a category has the same colour.
Rgb CategoryColor(Category c);
Rgb RoomWallColor(RoomType t);
Rgb RoomFloorColor(RoomType t);

struct Room {
  int id = 0;
  RoomType type = RoomType::kHallway;
  std::string name;                     // e.g. "bedroom"; unique per house only with its id
  int floor = 0;                        // 0 = ground floor
  float floor_y = 0;                    // height of the walkable floor
  std::vector<geometry::Vec2> polygon;  // (x, z), counter-clockwise seen from above
  std::vector<int> doors;               // door ids
};

struct Door {
  int id = 0;
  std::array<int, 2> rooms = {-1, -1};
  geometry::Vec3 position = geometry::Vec3::Zero();  // centre of the opening, on the floor
  float width = 1.0f;
  int axis = 0;  // 0: the wall runs along x, 1: along z
};

struct Object {
  int id = 0;
  Category category = Category::kTable;
  int room = -1;
  geometry::Vec3 position = geometry::Vec3::Zero();  // centre of the footprint, on the floor
  geometry::Aabb bbox;
  float heading = 0;  // radians about +y; 0 faces -z
};

struct SceneSemantics {
  static constexpr int kFormatVersion = 1;
  uint64_t seed = 0;
  int floors = 1;
  std::vector<Room> rooms;
  std::vector<Door> doors;
  std::vector<Object> objects;

  // Room whose polygon contains (x, z) on the floor nearest to `y`; -1 if none.
  int RoomAt(const geometry::Vec3& p) const;
};

std::string SemanticsToJson(const SceneSemantics& s);
// Validates every field; errors name the field and the value.
core::Result<SceneSemantics> SemanticsFromJson(const std::string& text, const std::string& origin);

}  // namespace law::scene
