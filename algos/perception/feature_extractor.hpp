#pragma once
// ORB features of a keyframe's left image (cv::ORB), bounded in number. The view score of the
// paper is the number of features detected (KeyframeFeatures::view_score()).
//
// Bad input has a defined outcome: an empty image, a size other than the configured one, or an
// image without contrast (black, saturated, flat) yields no features and the reason in
// KeyframeFeatures::check; extract() never throws.
//
// Allocation: the keypoint and descriptor buffers are reserved in configure(), but cv::ORB builds
// its image pyramid and per-level keypoint lists on the heap inside every call (bench_perception
// counts them). OpenCV threading is switched off in configure() so results do not depend on the
// thread count.
#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <vector>

#include "algos/perception/keyframe_features.hpp"
#include "hal/core/status.hpp"

namespace sae::algos {

struct FeatureExtractorOptions {
  int max_features = 500;      // best-response features kept per image
  double scale_factor = 1.2;   // pyramid decimation ratio
  int pyramid_levels = 4;      // 320 x 240 leaves little room for more levels
  int edge_threshold_px = 19;  // border without features (>= patch_size_px)
  int patch_size_px = 19;      // oriented BRIEF patch
  int fast_threshold_dn = 12;  // FAST intensity threshold, grey levels
  int min_contrast_dn = 16;    // images with max - min below this are rejected as flat

  Status validate() const;
};

class FeatureExtractor {
 public:
  // Reserves the buffers for images of width x height px.
  Status configure(const FeatureExtractorOptions& options, int width_px, int height_px);
  static std::size_t bytes_required(const FeatureExtractorOptions& options, int width_px,
                                    int height_px);

  // Detects and describes features of `image` (row-major, width*height bytes) into `out`, which
  // must be reserved for at least max_features. Returns the number of features (the view score).
  std::size_t extract(const std::uint8_t* image, int width_px, int height_px,
                      KeyframeFeatures& out);

  const FeatureExtractorOptions& options() const { return options_; }

 private:
  FeatureExtractorOptions options_;
  int width_px_ = 0;
  int height_px_ = 0;
  cv::Ptr<cv::ORB> orb_;
  std::vector<cv::KeyPoint> keypoints_;
  cv::Mat descriptors_;
};

// Checks that an image has at least `min_contrast_dn` between its darkest and brightest pixel.
bool has_contrast(const std::uint8_t* image, std::size_t pixels, int min_contrast_dn);

}  // namespace sae::algos
