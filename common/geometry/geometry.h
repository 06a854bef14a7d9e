// Geometry types and habitat conventions: y is up, the agent looks along -z,
// rotations are unit quaternions stored (x, y, z, w) on disk and on the wire.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>

namespace law::geometry {

using Vec3 = Eigen::Vector3f;
using Vec2 = Eigen::Vector2f;
using Quat = Eigen::Quaternionf;

inline constexpr float kPi = 3.14159265358979323846f;
inline float DegToRad(float deg) { return deg * kPi / 180.0f; }
inline float RadToDeg(float rad) { return rad * 180.0f / kPi; }

// Wraps an angle to (-pi, pi].
float WrapAngle(float rad);

// Rotation about +y by `heading` radians. heading 0 looks along -z; a positive
// heading is a left (counter-clockwise seen from above) turn, as habitat's TURN_LEFT.
Quat QuatFromHeading(float heading);
// Heading (radians, about +y) of the agent's forward direction under `q`.
float HeadingFromQuat(const Quat& q);
// The agent's forward unit vector (the image of -z).
Vec3 ForwardVector(const Quat& q);
// Heading of a horizontal direction vector (x, z components used).
float HeadingOfDirection(const Vec3& dir);

// (x, y, z, w) order, as in VLN-CE's start_rotation.
std::array<float, 4> QuatToXyzw(const Quat& q);
Quat QuatFromXyzw(const std::array<float, 4>& xyzw);

bool IsFinite(const Vec3& v);
bool IsFinite(const Quat& q);

// Axis-aligned box.
struct Aabb {
  Vec3 min = Vec3::Constant(INFINITY);
  Vec3 max = Vec3::Constant(-INFINITY);
  void Extend(const Vec3& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  bool Empty() const { return !(min.x() <= max.x()); }
  Vec3 Center() const { return 0.5f * (min + max); }
  Vec3 Size() const { return max - min; }
};

// A pose of the agent's base (on the floor) in the world frame.
struct Pose {
  Vec3 position = Vec3::Zero();
  Quat rotation = Quat::Identity();
};

}  // namespace law::geometry
