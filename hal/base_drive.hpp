#pragma once
// A differential-drive base: velocity commands in, wheel-encoder odometry and bumper out.
#include "hal/clock.hpp"
#include "hal/device.hpp"

namespace sae::hal {

struct VelocityCommand {
  double linear_m_s = 0.0;
  double angular_rad_s = 0.0;
};

struct BaseLimits {
  double max_linear_m_s = 0.0;
  double max_angular_rad_s = 0.0;
  double max_linear_accel_m_s2 = 0.0;
  double max_angular_accel_rad_s2 = 0.0;
  double wheel_base_m = 0.0;
  double footprint_radius_m = 0.0;
};

struct WheelOdometry {
  TimeNs stamp_ns = 0;
  // Cumulative distance rolled by each wheel since start-up, metres (forward positive).
  double left_wheel_m = 0.0;
  double right_wheel_m = 0.0;
};

struct BumperState {
  bool pressed = false;
};

class BaseDrive {
 public:
  virtual ~BaseDrive() = default;
  virtual BaseLimits limits() const = 0;
  // The base clamps the command to its limits; the engine writes exactly one command per tick.
  virtual void command(const VelocityCommand& command) = 0;
  virtual ReadResult read_odometry(WheelOdometry& odometry) = 0;
  virtual BumperState bumper() const = 0;
};

}  // namespace sae::hal
