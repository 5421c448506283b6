#pragma once
// The visual content of one keyframe: ORB keypoints and descriptors of the left image, and for
// each feature the 3D point triangulated from the stereo pair when one was found. Fixed capacity
// (reserve() at start-up); filling and copying never allocate.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "hal/support/fixed_vector.hpp"
#include "hal/support/status.hpp"

namespace sae::algos {

constexpr std::size_t kDescriptorBytes = 32;  // ORB: 256 bits

struct Descriptor {
  std::uint8_t bytes[kDescriptorBytes] = {};
};

struct Keypoint {
  float u_px = 0.0f;  // left image column
  float v_px = 0.0f;  // left image row
  float response = 0.0f;
  std::int16_t octave = 0;
  float angle_deg = 0.0f;
};

// Camera frame of the left optical centre: x forward (along the optical axis), y left, z up.
struct CameraPoint {
  float x_m = 0.0f;
  float y_m = 0.0f;
  float z_m = 0.0f;
  float disparity_px = 0.0f;
  bool valid = false;  // false: no stereo match for this feature
};

// Why a frame produced no features (defined outcomes of bad input, never a crash).
enum class FrameCheck : std::uint8_t {
  ok = 0,
  not_configured,
  empty_image,    // zero size or missing pixels
  size_mismatch,  // left/right sizes differ, or differ from the configured camera
  no_contrast,    // black, saturated or flat: max - min below the configured contrast
};
const char* to_string(FrameCheck check);

// Whether a KeyframeFeatures keeps its keypoints. Matching, verification and relocalisation read
// only descriptors and 3D points, so the feature store keeps keypoints out (20 of a feature's
// 72 bytes); the extractor's and the stereo matcher's buffers need them.
enum class Keypoints : std::uint8_t { kept = 0, dropped };

class KeyframeFeatures {
 public:
  static std::size_t bytes_required(std::size_t max_features,
                                    Keypoints keypoints = Keypoints::kept);
  void reserve(std::size_t max_features, Keypoints keypoints = Keypoints::kept);

  void clear();
  // Adds one feature (point invalid; the keypoint is not kept when keypoints are dropped); false
  // at capacity.
  bool add(const Keypoint& keypoint, const Descriptor& descriptor);
  // Copies `other` into this one's reserved storage (its keypoints only when this keeps them);
  // false (and clears) when it does not fit or this keeps keypoints that `other` dropped.
  bool copy_from(const KeyframeFeatures& other);

  std::size_t size() const { return descriptors_.size(); }
  std::size_t capacity() const { return descriptors_.capacity(); }
  bool has_keypoints() const { return keypoints_mode_ == Keypoints::kept; }
  // The paper's view score: the number of features detected in the keyframe.
  std::size_t view_score() const { return descriptors_.size(); }
  std::size_t valid_points() const;

  // Only when has_keypoints().
  const Keypoint& keypoint(std::size_t i) const { return keypoints_[i]; }
  const Descriptor& descriptor(std::size_t i) const { return descriptors_[i]; }
  const CameraPoint& point(std::size_t i) const { return points_[i]; }
  CameraPoint& point(std::size_t i) { return points_[i]; }

  FrameCheck check = FrameCheck::ok;  // outcome of the extraction that filled this

 private:
  Keypoints keypoints_mode_ = Keypoints::kept;
  FixedVector<Keypoint> keypoints_;  // empty with no capacity when dropped
  FixedVector<Descriptor> descriptors_;
  FixedVector<CameraPoint> points_;
};

// Hamming distance of two ORB descriptors.
// Inline: descriptor matching calls it ~10^5 times per keyframe. With the hardware popcount
// (x86-64 builds add -mpopcnt; AArch64 has CNT) each call is a few instructions.
inline int hamming_distance(const Descriptor& a, const Descriptor& b) {
  int distance = 0;
  for (std::size_t w = 0; w < kDescriptorBytes; w += 8) {
    std::uint64_t x = 0, y = 0;
    std::memcpy(&x, a.bytes + w, 8);
    std::memcpy(&y, b.bytes + w, 8);
    distance += __builtin_popcountll(x ^ y);
  }
  return distance;
}

}  // namespace sae::algos
