#pragma once
// The pinhole intrinsics of one image (the depth image, each rectified stereo image): one type for
// every camera the HAL describes.
#include <cstddef>

namespace sae::hal {

struct CameraIntrinsics {
  int width_px = 0;
  int height_px = 0;
  double fx_px = 0.0;
  double fy_px = 0.0;
  double cx_px = 0.0;
  double cy_px = 0.0;

  std::size_t pixel_count() const {
    return static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px);
  }
};

}  // namespace sae::hal
