#pragma once
// A synchronised grayscale stereo pair (rectified), with intrinsics and baseline.
#include <cstdint>
#include <vector>

#include "hal/camera.hpp"
#include "hal/camera_intrinsics.hpp"
#include "hal/clock.hpp"
#include "hal/image_frame.hpp"
#include "hal/support/pose2.hpp"

namespace sae::hal {

struct StereoCameraInfo {
  CameraIntrinsics intrinsics;  // of each rectified image
  double baseline_m = 0.0;
  Pose2 mount;  // of the left camera in the base frame
  double frame_rate_hz = 0.0;
};

// Both images: width_px * height_px pixels each, row-major.
struct StereoFrame : ImageFrameHead {
  double exposure = 1.0;  // relative exposure the frame was taken with
  std::vector<std::uint8_t> left;
  std::vector<std::uint8_t> right;  // same size as left

  void allocate(const CameraIntrinsics& intrinsics) {
    const std::size_t pixels = take_size(intrinsics);
    left.assign(pixels, 0);
    right.assign(pixels, 0);
  }
};

class StereoCamera : public Camera<StereoCameraInfo, StereoFrame> {};

}  // namespace sae::hal
