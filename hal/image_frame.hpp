#pragma once
// What every camera frame of the HAL starts with, the depth image and the stereo pair alike: when
// it was taken, its number in the camera's sequence and its size.
#include <cstddef>
#include <cstdint>

#include "hal/camera_intrinsics.hpp"
#include "hal/clock.hpp"

namespace sae::hal {

struct ImageFrameHead {
  TimeNs stamp_ns = 0;
  std::uint32_t sequence = 0;
  int width_px = 0;
  int height_px = 0;

  std::size_t pixel_count() const {
    return static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px);
  }

 protected:
  // The size of an image of `intrinsics`; returns its pixel count, what each image buffer holds.
  std::size_t take_size(const CameraIntrinsics& intrinsics) {
    width_px = intrinsics.width_px;
    height_px = intrinsics.height_px;
    return intrinsics.pixel_count();
  }
};

}  // namespace sae::hal
