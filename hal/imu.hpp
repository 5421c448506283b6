#pragma once
// A 6-axis IMU. Samples are batched: each tick drains what arrived since the last read.
#include <cstddef>

#include "hal/clock.hpp"

namespace sae::hal {

struct ImuSample {
  TimeNs stamp_ns = 0;
  // Body frame: x forward, y left, z up.
  double gyro_rad_s[3] = {0.0, 0.0, 0.0};
  double accel_m_s2[3] = {0.0, 0.0, 0.0};
};

struct ImuInfo {
  double sample_rate_hz = 0.0;
  // The gyro's full scale: a reading at +-this is at the rail (saturated), not a measurement.
  // 0: not known (nothing is taken as saturated).
  double gyro_full_scale_rad_s = 0.0;
};

class Imu {
 public:
  virtual ~Imu() = default;
  virtual ImuInfo info() const = 0;
  // Copies up to `capacity` samples, oldest first, into `out` and returns how many. Samples that
  // did not fit stay queued for the next read (a backend drops its oldest samples on overflow and
  // counts them).
  virtual std::size_t read(ImuSample* out, std::size_t capacity) = 0;
};

}  // namespace sae::hal
