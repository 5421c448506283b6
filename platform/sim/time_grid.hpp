#pragma once
// A fixed grid of simulated times, `period_ns` apart: the physics steps, the IMU samples, the depth
// and stereo frames, the clock-jump fault's jumps.
#include <cmath>

#include "hal/clock.hpp"

namespace sae::sim {

struct TimeGrid {
  hal::TimeNs period_ns = 0;
  hal::TimeNs next_ns = 0;  // the next grid time

  // At `rate_hz`, its first time one period in.
  static TimeGrid at_rate(double rate_hz) {
    const auto period = static_cast<hal::TimeNs>(std::llround(1e9 / rate_hz));
    return TimeGrid{period, period};
  }
  // True while a grid time is at or before `t_ns`, the grid then moving on a period.
  bool pass(hal::TimeNs t_ns) {
    if (next_ns > t_ns) return false;
    next_ns += period_ns;
    return true;
  }
  // Every grid time at or before `t_ns` passed.
  void pass_all(hal::TimeNs t_ns) {
    while (next_ns <= t_ns) next_ns += period_ns;
  }
  // The grid moved to its first time after `t_ns`, the grid counted from time 0.
  void move_past(hal::TimeNs t_ns) { next_ns = (t_ns / period_ns + 1) * period_ns; }
};

}  // namespace sae::sim
