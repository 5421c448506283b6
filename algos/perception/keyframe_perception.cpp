#include "algos/perception/keyframe_perception.hpp"

namespace sae::algos {

Status KeyframePerceptionOptions::validate() const {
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
  configured_ = true;
  return Status::ok();
}

std::size_t KeyframePerception::process(const hal::StereoFrame& frame, KeyframeFeatures& out) {
  out.clear();
  if (!configured_) {
    out.check = FrameCheck::not_configured;
    return 0;
  }
  const std::size_t pixels = static_cast<std::size_t>(frame.width_px > 0 ? frame.width_px : 0) *
                             static_cast<std::size_t>(frame.height_px > 0 ? frame.height_px : 0);
  if (pixels == 0 || frame.left.empty() || frame.right.empty()) {
    out.check = FrameCheck::empty_image;
    return 0;
  }
  if (frame.left.size() != pixels || frame.right.size() != pixels ||
      frame.width_px != camera_.intrinsics.width_px ||
      frame.height_px != camera_.intrinsics.height_px) {
    out.check = FrameCheck::size_mismatch;
    return 0;
  }
  extractor_.extract(frame.left.data(), frame.width_px, frame.height_px, out);
  if (out.check != FrameCheck::ok) return 0;
  stereo_.triangulate(frame, out);
  return out.view_score();
}

}  // namespace sae::algos
