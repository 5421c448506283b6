#pragma once
// Saving and loading a FeatureStore (the visual part of a saved map), so that a later run can
// relocalise against it. Binary, little-endian, versioned:
//   "SAEFEAT1" | u32 version (1) | u32 max_features | u64 keyframes |
//   per keyframe: u32 id | u32 features | per feature: f32 u, v, response, angle | i16 octave |
//   32 descriptor bytes | f32 x, y, z, disparity | u8 valid.
// Loading is a start-up operation (it reads the file); errors name the file and the byte offset.
#include <string>

#include "algos/perception/feature_store.hpp"
#include "hal/core/status.hpp"

namespace sae::algos {

Status save_feature_store(const FeatureStore& store, const std::string& path);
// Appends the file's keyframes to `store` (reserved by the caller); on error the store keeps
// the keyframes added before the bad one and the message says which.
Status load_feature_store(const std::string& path, FeatureStore& store);

}  // namespace sae::algos
