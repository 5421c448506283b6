#pragma once
// 3D points for left-image features from a rectified stereo pair: for each keypoint a block
// (sum of squared differences) is searched along the same row of the right image over
// [min_disparity_px, max_disparity_px], the best disparity must be unique (its cost clearly below
// every cost outside +-1 px of it) and is refined to sub-pixel by a parabola through the costs of
// its neighbours. Then z = fx * baseline / d. Work per call: features x disparities x block
// pixels, bounded by the options. No allocation.
#include <cstddef>
#include <cstdint>

#include "algos/perception/keyframe_features.hpp"
#include "hal/stereo_camera.hpp"
#include "hal/support/status.hpp"

namespace sae::algos {

struct StereoMatcherOptions {
  int min_disparity_px = 2;             // farthest point: fx * baseline / min_disparity_px
  int max_disparity_px = 64;            // nearest point
  int block_radius_px = 4;              // block = (2r + 1)^2 pixels
  double uniqueness_ratio = 0.85;       // best cost < ratio * best cost outside +-1 px
  double max_rms_difference_dn = 16.0;  // of the best block, per pixel
  double min_block_stddev_dn = 3.0;     // textureless blocks are not matched
  double max_depth_m = 8.0;             // farther points are dropped (depth error grows as z^2)

  Status validate() const;
};

class StereoMatcher {
 public:
  Status configure(const StereoMatcherOptions& options, const hal::StereoCameraInfo& camera);

  // Fills point(i) of every feature of `features` (extracted from frame.left) that has a match.
  // Returns the number of valid points; 0 when the frame does not match the configured camera
  // (features.check is then set to size_mismatch or empty_image).
  std::size_t triangulate(const hal::StereoFrame& frame, KeyframeFeatures& features) const;
  // The same for features [first, last) only, leaving the others' points as they are (a staged
  // caller clears them with clear_points() first). Returns the valid points among them.
  std::size_t triangulate(const hal::StereoFrame& frame, KeyframeFeatures& features,
                          std::size_t first, std::size_t last) const;
  static void clear_points(KeyframeFeatures& features);
  // Block-matching work of one feature: disparities searched x block pixels.
  std::uint64_t work_units_per_feature() const;

  const StereoMatcherOptions& options() const { return options_; }

 private:
  StereoMatcherOptions options_;
  hal::StereoCameraInfo camera_;
  bool configured_ = false;
};

}  // namespace sae::algos
