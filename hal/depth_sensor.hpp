#pragma once
// A narrow field-of-view depth camera. Depth is the distance along the optical axis (z), in metres,
// per pixel; 0 marks a pixel without a valid return.
#include <cstdint>
#include <vector>

#include "hal/camera.hpp"
#include "hal/camera_intrinsics.hpp"
#include "hal/clock.hpp"
#include "hal/image_frame.hpp"
#include "hal/support/pose2.hpp"

namespace sae::hal {

// The depth image's intrinsics: the same pinhole type as the stereo camera's.
using DepthIntrinsics = CameraIntrinsics;

struct DepthSensorInfo {
  DepthIntrinsics intrinsics;
  double min_range_m = 0.0;
  double max_range_m = 0.0;
  // Mounting pose of the optical centre in the base frame (x forward, y left); the optical axis
  // points along the mount yaw.
  Pose2 mount;
  double frame_rate_hz = 0.0;
};

// The image: width_px * height_px depths, row-major.
struct DepthFrame : ImageFrameHead {
  // Storage reserved once by allocate().
  std::vector<float> depth_m;

  void allocate(const DepthIntrinsics& intrinsics) { depth_m.assign(take_size(intrinsics), 0.0f); }
  float at(int row, int column) const {
    return depth_m[static_cast<std::size_t>(row) * static_cast<std::size_t>(width_px) +
                   static_cast<std::size_t>(column)];
  }
};

class DepthSensor : public Camera<DepthSensorInfo, DepthFrame> {};

}  // namespace sae::hal
