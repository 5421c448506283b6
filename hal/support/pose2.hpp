#pragma once
// SE(2) pose: position in metres, heading in radians, counter-clockwise from +x.
#include <cmath>

#include "hal/support/deterministic_math.hpp"

namespace sae {

constexpr double kPi = 3.14159265358979323846;

// Wraps an angle to [-pi, pi).
inline double wrap_angle(double angle_rad) {
  double a = std::fmod(angle_rad + kPi, 2.0 * kPi);
  if (a < 0.0) a += 2.0 * kPi;
  return a - kPi;
}

struct Point2 {
  double x = 0.0;
  double y = 0.0;
};

struct Pose2 {
  double x = 0.0;
  double y = 0.0;
  double yaw = 0.0;

  // this * other: `other` expressed in this frame, mapped to the parent frame.
  Pose2 compose(const Pose2& other) const {
    const auto [c, s] = sae::cos_sin(yaw);
    return {x + c * other.x - s * other.y, y + s * other.x + c * other.y,
            wrap_angle(yaw + other.yaw)};
  }
  Pose2 inverse() const {
    const auto [c, s] = sae::cos_sin(yaw);
    return {-(c * x + s * y), -(-s * x + c * y), wrap_angle(-yaw)};
  }
  // this^-1 * other: `other` expressed in this frame.
  Pose2 between(const Pose2& other) const { return inverse().compose(other); }
  Point2 transform(const Point2& p) const {
    const auto [c, s] = sae::cos_sin(yaw);
    return {x + c * p.x - s * p.y, y + s * p.x + c * p.y};
  }
  Point2 position() const { return {x, y}; }
};

// sqrt(x^2 + y^2) from IEEE 754 operations only (sqrt is correctly rounded everywhere): glibc's
// hypot gives other last bits on aarch64 than on x86, which broke replays across the two
// (engine/libm.md). The engine's lengths are metres, far from overflow and underflow.
inline double length(double x, double y) { return std::sqrt(x * x + y * y); }

inline double distance(const Point2& a, const Point2& b) { return length(a.x - b.x, a.y - b.y); }

}  // namespace sae
