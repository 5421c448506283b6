#pragma once
// What every camera of the HAL answers, the depth sensor and the stereo pair alike: its info
// (intrinsics, mount, frame rate) and its newest frame.
#include "hal/device.hpp"

namespace sae::hal {

template <class Info, class Frame>
class Camera {
 public:
  virtual ~Camera() = default;
  virtual Info info() const = 0;
  // Fills `frame` (already allocated for info().intrinsics) with the newest frame.
  virtual ReadResult read(Frame& frame) = 0;
};

}  // namespace sae::hal
