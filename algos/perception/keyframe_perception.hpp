#pragma once
// What the engine calls on each keyframe: ORB features of the left image (view score) and their
// stereo 3D points, checked against bad input. One call = one extraction + one triangulation.
#include <cstddef>

#include "algos/perception/feature_extractor.hpp"
#include "algos/perception/keyframe_features.hpp"
#include "algos/perception/stereo_matcher.hpp"
#include "hal/stereo_camera.hpp"
#include "hal/support/settings_registry.hpp"
#include "hal/support/status.hpp"

namespace sae::algos {

struct KeyframePerceptionOptions {
  FeatureExtractorOptions features;
  StereoMatcherOptions stereo;
  // Features block-matched per step() of a staged run (500 features at 67 disparities of 9 x 9
  // px are about 2.7 M pixel operations: four steps of 128 keep each a few milliseconds on the
  // target's little cores).
  std::size_t stereo_features_per_step = 128;

  Status validate() const;
  // Its keys, under the scope its owner gives (hal/support/settings_registry.hpp).
  void declare_settings(SettingsScope scope);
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
  // The same work in steps, so that a tick does a bounded slice: begin() checks the frame and
  // builds the image pyramid (false: rejected, reason in out.check); then step() runs one
  // pyramid level per call and the stereo matching as the last, returning true when `out` holds
  // what process() gives. `frame` and `out` must stay unchanged in between.
  bool begin(const hal::StereoFrame& frame, KeyframeFeatures& out);
  bool step(KeyframeFeatures& out);
  // Work units of begin() and of the next step(): pixels processed for a pyramid level (the
  // pyramid itself for begin()), block-matching windows for the stereo step.
  std::uint64_t begin_work_units() const;
  std::uint64_t next_step_work_units(const KeyframeFeatures& out) const;
  // The most any one of those can be (to check a per-tick budget at start-up).
  std::uint64_t max_step_work_units() const;
  const KeyframePerceptionOptions& options() const { return options_; }

 private:
  KeyframePerceptionOptions options_;
  hal::StereoCameraInfo camera_;
  FeatureExtractor extractor_;
  StereoMatcher stereo_;
  const hal::StereoFrame* frame_ = nullptr;  // of a staged run
  std::size_t stereo_next_ = 0;              // next feature to block-match
  bool stereo_done_ = true;
  bool configured_ = false;
};

}  // namespace sae::algos
