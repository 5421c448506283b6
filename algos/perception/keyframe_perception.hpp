#pragma once
// What the engine calls on each keyframe: ORB features of the left image (view score) and their
// stereo 3D points, checked against bad input. One call = one extraction + one triangulation.
#include <cstddef>

#include "algos/perception/feature_extractor.hpp"
#include "algos/perception/keyframe_features.hpp"
#include "algos/perception/stereo_matcher.hpp"
#include "hal/core/status.hpp"
#include "hal/stereo_camera.hpp"

namespace sae::algos {

struct KeyframePerceptionOptions {
  FeatureExtractorOptions features;
  StereoMatcherOptions stereo;

  Status validate() const;
};

class KeyframePerception {
 public:
  Status configure(const KeyframePerceptionOptions& options, const hal::StereoCameraInfo& camera);
  static std::size_t bytes_required(const KeyframePerceptionOptions& options,
                                    const hal::StereoCameraInfo& camera);

  // Fills `out` (reserved for options.features.max_features) from the frame; returns the view
  // score. Bad frames (empty, unequal or unexpected sizes, no contrast) give 0 features, no
  // points and the reason in out.check.
  std::size_t process(const hal::StereoFrame& frame, KeyframeFeatures& out);

 private:
  hal::StereoCameraInfo camera_;
  FeatureExtractor extractor_;
  StereoMatcher stereo_;
  bool configured_ = false;
};

}  // namespace sae::algos
