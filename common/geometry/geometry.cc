#include "common/geometry/geometry.h"

namespace law::geometry {

float WrapAngle(float rad) {
  float a = std::fmod(rad + kPi, 2.0f * kPi);
  if (a <= 0.0f) a += 2.0f * kPi;
  return a - kPi;
}

Quat QuatFromHeading(float heading) { return Quat(Eigen::AngleAxisf(heading, Vec3::UnitY())); }

Vec3 ForwardVector(const Quat& q) { return q.normalized() * Vec3(0.0f, 0.0f, -1.0f); }

float HeadingOfDirection(const Vec3& dir) {
  // Forward at heading h is (-sin h, 0, -cos h).
  return std::atan2(-dir.x(), -dir.z());
}

float HeadingFromQuat(const Quat& q) { return HeadingOfDirection(ForwardVector(q)); }

std::array<float, 4> QuatToXyzw(const Quat& q) { return {q.x(), q.y(), q.z(), q.w()}; }

Quat QuatFromXyzw(const std::array<float, 4>& v) { return Quat(v[3], v[0], v[1], v[2]); }

bool IsFinite(const Vec3& v) { return v.allFinite(); }
bool IsFinite(const Quat& q) { return q.coeffs().allFinite(); }

}  // namespace law::geometry
