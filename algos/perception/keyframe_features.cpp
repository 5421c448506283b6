#include "algos/perception/keyframe_features.hpp"

#include <cstring>

#include "hal/support/enum_name.hpp"

namespace sae::algos {

const char* to_string(FrameCheck check) {
  return enum_name(check, {"ok", "not_configured", "empty_image", "size_mismatch", "no_contrast"},
                   "unknown");
}

std::size_t KeyframeFeatures::bytes_required(std::size_t max_features, Keypoints keypoints) {
  return (keypoints == Keypoints::kept ? FixedVector<Keypoint>::bytes_for(max_features) : 0) +
         FixedVector<Descriptor>::bytes_for(max_features) +
         FixedVector<CameraPoint>::bytes_for(max_features);
}

void KeyframeFeatures::reserve(std::size_t max_features, Keypoints keypoints) {
  keypoints_mode_ = keypoints;
  keypoints_.reserve_capacity(keypoints == Keypoints::kept ? max_features : 0);
  descriptors_.reserve_capacity(max_features);
  points_.reserve_capacity(max_features);
  check = FrameCheck::ok;
}

void KeyframeFeatures::clear() {
  keypoints_.clear();
  descriptors_.clear();
  points_.clear();
  check = FrameCheck::ok;
}

bool KeyframeFeatures::add(const Keypoint& keypoint, const Descriptor& descriptor) {
  if (descriptors_.full()) return false;
  if (has_keypoints()) keypoints_.push_back(keypoint);
  descriptors_.push_back(descriptor);
  points_.push_back(CameraPoint{});
  return true;
}

bool KeyframeFeatures::copy_from(const KeyframeFeatures& other) {
  clear();
  if (other.size() > capacity() || (has_keypoints() && !other.has_keypoints())) return false;
  for (std::size_t i = 0; i < other.size(); ++i) {
    if (has_keypoints()) keypoints_.push_back(other.keypoints_[i]);
    descriptors_.push_back(other.descriptors_[i]);
    points_.push_back(other.points_[i]);
  }
  check = other.check;
  return true;
}

std::size_t KeyframeFeatures::valid_points() const {
  std::size_t n = 0;
  for (const CameraPoint& p : points_) n += p.valid ? 1 : 0;
  return n;
}

}  // namespace sae::algos
