#include "common/datagen/instructions.h"

#include <algorithm>
#include <cmath>

namespace law::datagen {

using namespace episodes;  // NOLINT: this module writes episodes
namespace {

using geometry::Vec3;

template <size_t N>
const char* Pick(core::Rng& rng, const char* const (&options)[N]) {
  return options[rng.UniformInt(0, N - 1)];
}

// One stay in a room along the route: waypoints [first, last] lie in `room`.
struct Visit {
  int room;
  int first, last;
};

// Rooms along the route in order: each waypoint's room, and between two
// waypoints the room that the segment's midpoint lies in (a route can cross a
// room between two doorway nodes without a waypoint inside it).
std::vector<Visit> Visits(const scene::SceneSemantics& sem, const std::vector<Vec3>& w, const std::vector<int>& rooms) {
  std::vector<Visit> v;
  auto stairs = [&](int room) { return sem.rooms[room].type == scene::RoomType::kStairs; };
  auto push = [&](int room, int first, int last) {
    if (room < 0) return;
    // The same room again, or the stairs continuing on the other floor's strip.
    if (!v.empty() && (v.back().room == room || (stairs(v.back().room) && stairs(room)))) {
      v.back().last = std::max(v.back().last, last);
    } else {
      v.push_back({room, first, last});
    }
  };
  for (int i = 0; i < static_cast<int>(w.size()); ++i) {
    push(rooms[i], i, i);
    if (i + 1 < static_cast<int>(w.size())) push(sem.RoomAt(0.5f * (w[i] + w[i + 1])), i, i + 1);
  }
  return v;
}

float Heading(const Vec3& from, const Vec3& to) { return geometry::HeadingOfDirection(to - from); }

// "left" / "right" / "" for the turn at waypoint i.
std::string TurnAt(const std::vector<Vec3>& w, int i) {
  if (i <= 0 || i + 1 >= static_cast<int>(w.size())) return "";
  float d = geometry::WrapAngle(Heading(w[i], w[i + 1]) - Heading(w[i - 1], w[i]));
  if (d > 0.7f) return "left";
  if (d < -0.7f) return "right";
  return "";
}

std::string RoomName(const scene::SceneSemantics& sem, int room) { return sem.rooms[room].name; }

bool IsStairs(const scene::SceneSemantics& sem, int room) { return sem.rooms[room].type == scene::RoomType::kStairs; }

// "up the stairs" / "down the stairs" / "along the stairs" for a height change.
std::string StairsWay(float rise) {
  return rise > 1.0f ? "up the stairs" : rise < -1.0f ? "down the stairs" : "along the stairs";
}

// An object of `room` within 1.6 m of one of the waypoints [a, b], preferring
// ones not named yet; "" if none.
std::string Landmark(const scene::SceneSemantics& sem, const std::vector<Vec3>& w, int a, int b, int room,
                     std::vector<int>* used, core::Rng& rng) {
  std::vector<int> near;
  for (const auto& o : sem.objects) {
    if (o.room != room || std::find(used->begin(), used->end(), o.id) != used->end()) continue;
    if (o.category == scene::Category::kChair || o.category == scene::Category::kRug) continue;
    Vec3 c = o.bbox.Center();
    for (int i = a; i <= b; ++i) {
      float dx = c.x() - w[i].x(), dz = c.z() - w[i].z();
      if (dx * dx + dz * dz < 1.6f * 1.6f) {
        near.push_back(o.id);
        break;
      }
    }
  }
  if (near.empty()) return "";
  int id = near[rng.UniformInt(0, static_cast<int64_t>(near.size()) - 1)];
  used->push_back(id);
  return scene::CategoryName(sem.objects[id].category);
}

// The object nearest to the goal in its room (within 2.5 m), or "".
std::string GoalObject(const scene::SceneSemantics& sem, const Vec3& goal, int room) {
  float best = 2.5f;
  std::string name;
  for (const auto& o : sem.objects) {
    if (o.room != room || o.category == scene::Category::kRug) continue;
    Vec3 c = o.bbox.Center();
    float d = std::hypot(c.x() - goal.x(), c.z() - goal.z());
    if (d < best) {
      best = d;
      name = scene::CategoryName(o.category);
    }
  }
  return name;
}

std::string Capitalise(std::string s) {
  if (!s.empty()) s[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(s[0])));
  return s;
}

}  // namespace

RouteDescription DescribeRoute(const scene::SceneSemantics& sem, const std::vector<Vec3>& w,
                               const std::vector<int>& rooms, float start_heading, core::Rng& rng) {
  static const char* const kWalk[] = {"walk", "go", "head", "move"};
  static const char* const kExit[] = {"exit the", "walk out of the", "leave the", "go out of the"};
  static const char* const kThrough[] = {"walk through the", "go through the", "continue through the",
                                         "pass through the"};
  static const char* const kInto[] = {"enter the", "walk into the", "go into the", "head into the"};
  static const char* const kPast[] = {"past the", "by the", "along the"};
  static const char* const kStop[] = {"stop next to the", "wait near the", "stop in front of the", "stop by the",
                                      "wait next to the"};
  static const char* const kStopThere[] = {"stop there", "wait there", "stop"};

  RouteDescription out;
  std::vector<Visit> visits = Visits(sem, w, rooms);
  std::vector<int> used;
  const int last = static_cast<int>(w.size()) - 1;
  std::vector<std::string> phrases;
  int from = 0;
  auto add = [&](std::string text, int a, int b) {
    phrases.push_back(text);
    out.subs.push_back({std::move(text), std::max(0, a), std::min(last, std::max(a, b))});
  };
  if (visits.empty() || w.size() < 2) {
    add(std::string(Pick(rng, kWalk)) + " forward and stop", 0, last);
  } else {
    // Opening: face the first leg, then leave (or cross) the start room.
    std::string open;
    float d0 = geometry::WrapAngle(Heading(w[0], w[1]) - start_heading);
    if (std::fabs(d0) > 2.4f)
      open = "turn around and ";
    else if (d0 > 0.8f)
      open = "turn left and ";
    else if (d0 < -0.8f)
      open = "turn right and ";
    // Phrase j covers waypoints from where phrase j-1 ended to the node before
    // visit j+1 starts (its exit doorway), so the ranges are contiguous.
    // The last visit's phrase covers its entry (or, on the stairs, the climb).
    auto end_of = [&](size_t j) {
      if (j + 1 < visits.size()) return std::max(visits[j].last, visits[j + 1].first - 1);
      return IsStairs(sem, visits[j].room) ? std::max(visits[j].first, last - 1) : visits[j].first;
    };
    const Visit& v0 = visits.front();
    std::string mark = Landmark(sem, w, v0.first, v0.last, v0.room, &used, rng);
    if (visits.size() == 1) {
      std::string s = open + Pick(rng, kWalk) + " across the " + RoomName(sem, v0.room);
      if (!mark.empty()) s += std::string(" ") + Pick(rng, kPast) + " " + mark;
      add(s, 0, std::max(1, last - 1));
      from = std::max(1, last - 1);
    } else if (IsStairs(sem, v0.room)) {
      from = end_of(0);
      const float rise = w[from].y() - w[0].y();
      add(open + (std::fabs(rise) > 1.0f ? std::string(Pick(rng, kWalk)) + " " + StairsWay(rise)
                                         : "walk away from the stairs"),
          0, from);
    } else {
      std::string s = open + Pick(rng, kExit) + " " + RoomName(sem, v0.room);
      if (!mark.empty())
        s = open + Pick(rng, kWalk) + " " + Pick(rng, kPast) + " " + mark + " and " + Pick(rng, kExit) + " " +
            RoomName(sem, v0.room);
      from = end_of(0);
      add(s, 0, from);
    }
    for (size_t j = 1; j < visits.size(); ++j) {
      const Visit& v = visits[j];
      const bool final_visit = j + 1 == visits.size();
      std::string s;
      if (IsStairs(sem, v.room)) {
        const int end = final_visit ? last : std::min(last, visits[j + 1].first);
        s = std::string(Pick(rng, kWalk)) + " " + StairsWay(w[end].y() - w[from].y());
      } else if (final_visit) {
        s = std::string(Pick(rng, kInto)) + " " + RoomName(sem, v.room);
      } else {
        s = std::string(Pick(rng, kThrough)) + " " + RoomName(sem, v.room);
        std::string m = Landmark(sem, w, v.first, v.last, v.room, &used, rng);
        if (!m.empty()) s += std::string(" ") + Pick(rng, kPast) + " " + m;
      }
      if (!final_visit) {
        std::string turn = TurnAt(w, v.last);
        if (!turn.empty()) s += " and turn " + turn;
      }
      int to = std::max(from, end_of(j));
      add(s, from, to);
      from = to;
    }
  }
  // Where to stop.
  const int goal_room = rooms.back() >= 0 ? rooms.back() : (visits.empty() ? -1 : visits.back().room);
  std::string obj = goal_room >= 0 ? GoalObject(sem, w.back(), goal_room) : "";
  std::string stop = !obj.empty() ? std::string(Pick(rng, kStop)) + " " + obj : std::string(Pick(rng, kStopThere));
  if (goal_room >= 0 && IsStairs(sem, goal_room))
    stop = w.back().y() > w.front().y() + 1.0f   ? "stop at the top of the stairs"
           : w.back().y() < w.front().y() - 1.0f ? "stop at the bottom of the stairs"
                                                 : "stop next to the stairs";
  add(stop, std::min(from, last), last);
  for (size_t i = 0; i < phrases.size(); ++i) {
    out.text += Capitalise(phrases[i]) + ".";
    if (i + 1 < phrases.size()) out.text += " ";
  }
  return out;
}

}  // namespace law::datagen
