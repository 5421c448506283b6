#pragma once
// Dead reckoning as the by-hand cases set it up: a 0.2 m wheel base (round numbers in the
// expected poses), no gyro calibration to wait for, and encoder steps up to 2 m (the cases move
// in large steps).
#include "algos/estimation/dead_reckoning.hpp"

namespace sae::test {

inline algos::DeadReckoningOptions by_hand_dead_reckoning() {
  algos::DeadReckoningOptions o;
  o.wheel_base_m = 0.2;
  o.gyro_calibration_s = 0.0;
  o.max_wheel_step_m = 2.0;
  return o;
}

}  // namespace sae::test
