#pragma once
// The set of devices one backend provides (ArduPilot's AP_HAL pattern): the engine receives a Hal
// and never learns which backend stands behind it.
#include "hal/base_drive.hpp"
#include "hal/clock.hpp"
#include "hal/depth_sensor.hpp"
#include "hal/imu.hpp"
#include "hal/stereo_camera.hpp"

namespace sae::hal {

struct Hal {
  Clock& clock;
  DepthSensor& depth;
  Imu& imu;
  BaseDrive& drive;
  StereoCamera& stereo;
};

}  // namespace sae::hal
