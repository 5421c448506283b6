#include "algos/perception/feature_store.hpp"

namespace sae::algos {

Status FeatureStoreOptions::validate() const {
  ValidationReport report("FeatureStore");
  constexpr auto whole = ValidationReport::Numbers::whole;  // counts
  report.require_range("capacity_keyframes", capacity_keyframes, 1, 1000000, "", whole);
  report.require_range("max_features", max_features, 1, 10000, "", whole);
  return report.status();
}

std::size_t FeatureStore::bytes_required(const FeatureStoreOptions& options) {
  return options.capacity_keyframes *
         (KeyframeFeatures::bytes_required(options.max_features, Keypoints::dropped) +
          sizeof(KeyframeFeatures) + sizeof(std::uint32_t));
}

Status FeatureStore::reserve(const FeatureStoreOptions& options) {
  if (Status s = options.validate(); !s) return s;
  slots_.clear();
  slots_.resize(options.capacity_keyframes);
  for (KeyframeFeatures& slot : slots_) slot.reserve(options.max_features, Keypoints::dropped);
  ids_.assign(options.capacity_keyframes, 0);
  size_ = 0;
  return Status::ok();
}

StoreResult FeatureStore::add(std::uint32_t keyframe_id, const KeyframeFeatures& features) {
  if (size_ >= slots_.size()) return StoreResult::full;
  if (!slots_[size_].copy_from(features)) return StoreResult::too_many_features;
  ids_[size_] = keyframe_id;
  ++size_;
  return StoreResult::stored;
}

long FeatureStore::find(std::uint32_t keyframe_id) const {
  for (std::size_t i = 0; i < size_; ++i)
    if (ids_[i] == keyframe_id) return static_cast<long>(i);
  return -1;
}

}  // namespace sae::algos
