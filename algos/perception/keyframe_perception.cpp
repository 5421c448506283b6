#include "algos/perception/keyframe_perception.hpp"

#include <algorithm>

#include "hal/support/declared_ranges.hpp"

namespace sae::algos {

namespace {
// The keys of the struct itself, beside its extractor's.
void declare_own_settings(KeyframePerceptionOptions& options, SettingsScope scope) {
  scope.count("stereo_features_per_step", options.stereo_features_per_step, "features",
              {1, 100000});
}
}  // namespace

Status KeyframePerceptionOptions::validate() const {
  ValidationReport report("perception");
  check_declared_ranges(*this, declare_own_settings, report, "");
  if (Status s = report.status(); !s) return s;
  if (Status s = features.validate(); !s) return s;
  return stereo.validate();
}

std::size_t KeyframePerception::bytes_required(const KeyframePerceptionOptions& options,
                                               const hal::StereoCameraInfo& camera) {
  return FeatureExtractor::bytes_required(options.features, camera.intrinsics.width_px,
                                          camera.intrinsics.height_px);
}

Status KeyframePerception::configure(const KeyframePerceptionOptions& options,
                                     const hal::StereoCameraInfo& camera) {
  configured_ = false;
  if (Status s = options.validate(); !s) return s;
  if (Status s = extractor_.configure(options.features, camera.intrinsics.width_px,
                                      camera.intrinsics.height_px);
      !s)
    return s;
  if (Status s = stereo_.configure(options.stereo, camera); !s) return s;
  camera_ = camera;
  options_ = options;
  configured_ = true;
  return Status::ok();
}

std::size_t KeyframePerception::process(const hal::StereoFrame& frame, KeyframeFeatures& out) {
  if (!begin(frame, out)) return 0;
  while (!step(out)) {
  }
  return out.view_score();
}

bool KeyframePerception::begin(const hal::StereoFrame& frame, KeyframeFeatures& out) {
  out.clear();
  frame_ = nullptr;
  stereo_done_ = true;
  if (!configured_) {
    out.check = FrameCheck::not_configured;
    return false;
  }
  const std::size_t pixels = static_cast<std::size_t>(frame.width_px > 0 ? frame.width_px : 0) *
                             static_cast<std::size_t>(frame.height_px > 0 ? frame.height_px : 0);
  if (pixels == 0 || frame.left.empty() || frame.right.empty()) {
    out.check = FrameCheck::empty_image;
    return false;
  }
  if (frame.left.size() != pixels || frame.right.size() != pixels ||
      frame.width_px != camera_.intrinsics.width_px ||
      frame.height_px != camera_.intrinsics.height_px) {
    out.check = FrameCheck::size_mismatch;
    return false;
  }
  if (!extractor_.begin(frame.left.data(), frame.width_px, frame.height_px, out)) return false;
  frame_ = &frame;
  stereo_done_ = false;
  return true;
}

bool KeyframePerception::step(KeyframeFeatures& out) {
  if (frame_ == nullptr || stereo_done_) return true;
  if (extractor_.next_level() < extractor_.levels()) {
    extractor_.extract_level(out);
    if (extractor_.next_level() >= extractor_.levels()) {
      // Levels done: the stereo matching follows in steps of its own.
      StereoMatcher::clear_points(out);
      stereo_next_ = 0;
    }
    return false;
  }
  const std::size_t last = std::min(out.size(), stereo_next_ + options_.stereo_features_per_step);
  stereo_.triangulate(*frame_, out, stereo_next_, last);
  stereo_next_ = last;
  if (stereo_next_ < out.size()) return false;
  stereo_done_ = true;
  frame_ = nullptr;
  return true;
}

std::uint64_t KeyframePerception::begin_work_units() const {
  // Contrast check and pyramid: a few operations per pixel.
  return 4 * static_cast<std::uint64_t>(camera_.intrinsics.width_px) *
         static_cast<std::uint64_t>(std::max(0, camera_.intrinsics.height_px));
}

std::uint64_t KeyframePerception::next_step_work_units(const KeyframeFeatures& out) const {
  if (frame_ == nullptr || stereo_done_) return 0;
  const int level = extractor_.next_level();
  // FAST, the box filter and the descriptors: a few operations per level pixel.
  if (level < extractor_.levels()) return 8 * extractor_.level_pixels(level);
  const std::size_t features =
      std::min(out.size() - std::min(out.size(), stereo_next_), options_.stereo_features_per_step);
  return features * stereo_.work_units_per_feature();
}

std::uint64_t KeyframePerception::max_step_work_units() const {
  return std::max({begin_work_units(), 8 * extractor_.level_pixels(0),
                   options_.stereo_features_per_step * stereo_.work_units_per_feature()});
}

void KeyframePerceptionOptions::declare_settings(SettingsScope scope) {
  features.declare_settings(scope);
  declare_own_settings(*this, scope);
}

}  // namespace sae::algos
