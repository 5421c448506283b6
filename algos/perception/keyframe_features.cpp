#include "algos/perception/keyframe_features.hpp"

#include <cstring>

namespace sae::algos {

const char* to_string(FrameCheck check) {
  switch (check) {
    case FrameCheck::ok:
      return "ok";
    case FrameCheck::not_configured:
      return "not_configured";
    case FrameCheck::empty_image:
      return "empty_image";
    case FrameCheck::size_mismatch:
      return "size_mismatch";
    case FrameCheck::no_contrast:
      return "no_contrast";
  }
  return "unknown";
}

std::size_t KeyframeFeatures::bytes_required(std::size_t max_features) {
  return FixedVector<Keypoint>::bytes_for(max_features) +
         FixedVector<Descriptor>::bytes_for(max_features) +
         FixedVector<CameraPoint>::bytes_for(max_features);
}

void KeyframeFeatures::reserve(std::size_t max_features) {
  keypoints_.reserve_capacity(max_features);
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
  if (keypoints_.full()) return false;
  keypoints_.push_back(keypoint);
  descriptors_.push_back(descriptor);
  points_.push_back(CameraPoint{});
  return true;
}

bool KeyframeFeatures::copy_from(const KeyframeFeatures& other) {
  clear();
  if (other.size() > capacity()) return false;
  for (std::size_t i = 0; i < other.size(); ++i) {
    keypoints_.push_back(other.keypoints_[i]);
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

namespace {
// Bit count by parallel sums: without -mpopcnt (the portable x86 build) __builtin_popcountll is a
// call into libgcc's table loop, which took an eighth of a replay's time; this is exact anywhere.
int bit_count(std::uint64_t x) {
  x = x - ((x >> 1) & 0x5555555555555555ull);
  x = (x & 0x3333333333333333ull) + ((x >> 2) & 0x3333333333333333ull);
  x = (x + (x >> 4)) & 0x0F0F0F0F0F0F0F0Full;
  return static_cast<int>((x * 0x0101010101010101ull) >> 56);
}
}  // namespace

int hamming_distance(const Descriptor& a, const Descriptor& b) {
  int distance = 0;
  for (std::size_t w = 0; w < kDescriptorBytes; w += 8) {
    std::uint64_t x = 0, y = 0;
    std::memcpy(&x, a.bytes + w, 8);
    std::memcpy(&y, b.bytes + w, 8);
    distance += bit_count(x ^ y);
  }
  return distance;
}

}  // namespace sae::algos
