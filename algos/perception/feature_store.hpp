#pragma once
// Keyframe descriptors and 3D points in fixed-capacity storage: capacity_keyframes slots of
// max_features features each, reserved in reserve(). Keypoints are not stored (Keypoints::dropped:
// nothing that reads a stored keyframe uses them). Adding never allocates; a full store is a
// defined outcome.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "algos/perception/keyframe_features.hpp"
#include "hal/support/status.hpp"

namespace sae::algos {

struct FeatureStoreOptions {
  std::size_t capacity_keyframes = 512;
  std::size_t max_features = 500;  // per keyframe (FeatureExtractorOptions::max_features)

  Status validate() const;
};

enum class StoreResult : std::uint8_t { stored = 0, full, too_many_features };

class FeatureStore {
 public:
  static std::size_t bytes_required(const FeatureStoreOptions& options);
  Status reserve(const FeatureStoreOptions& options);

  StoreResult add(std::uint32_t keyframe_id, const KeyframeFeatures& features);
  void clear() { size_ = 0; }

  std::size_t size() const { return size_; }
  std::size_t capacity() const { return slots_.size(); }
  bool full() const { return size_ >= slots_.size(); }
  const KeyframeFeatures& features(std::size_t slot) const { return slots_[slot]; }
  std::uint32_t keyframe_id(std::size_t slot) const { return ids_[slot]; }
  // Slot of a keyframe id, or -1 (linear scan: work = size()).
  long find(std::uint32_t keyframe_id) const;

 private:
  std::vector<KeyframeFeatures> slots_;
  std::vector<std::uint32_t> ids_;
  std::size_t size_ = 0;
};

}  // namespace sae::algos
