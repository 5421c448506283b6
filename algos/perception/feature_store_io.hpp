#pragma once
// Saving and loading a FeatureStore (the visual part of a saved map), so that a later run can
// relocalise against it. Binary, little-endian, versioned:
//   "SAEFEAT1" | u32 version (2) | u32 max_features | u64 keyframes | keyframe records.
// A keyframe record (shared with the saved-map file, algos/map_file/map_format.hpp):
//   u32 id | u32 features | per feature: 32 descriptor bytes | f32 x, y, z, disparity | u8 valid.
// Version 1 also held each feature's keypoint (f32 u, v, response, angle | i16 octave); the store
// no longer keeps keypoints (nothing that reads a stored keyframe uses them), so version 2 has
// none and version 1 files are refused.
// Loading is a start-up operation (it reads the file); errors name the file and the byte offset.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "algos/perception/feature_store.hpp"
#include "hal/support/byte_stream.hpp"
#include "hal/support/status.hpp"

namespace sae::algos {

Status save_feature_store(const FeatureStore& store, const std::string& path);
// Appends the file's keyframes to `store` (reserved by the caller); on error the store keeps
// the keyframes added before the bad one and the message says which.
Status load_feature_store(const std::string& path, FeatureStore& store);

// Bytes of one feature in a keyframe record (descriptor, point, valid flag).
constexpr std::size_t kFeatureRecordBytes = kDescriptorBytes + 4 * 4 + 1;
// Bytes of a keyframe record before its features (id, feature count).
constexpr std::size_t kKeyframeRecordHeaderBytes = 8;

inline std::size_t keyframe_record_bytes(const KeyframeFeatures& features) {
  return kKeyframeRecordHeaderBytes + features.size() * kFeatureRecordBytes;
}
// Appends the keyframe record of `features` (start-up/shutdown: the writer's buffer grows).
void write_keyframe_record(std::uint32_t keyframe_id, const KeyframeFeatures& features,
                           ByteWriter& out);
// Reads one keyframe record at in.offset() into `features` (cleared first; reserved with
// Keypoints::dropped, as the record has none; its reserved capacity is the limit, named
// `capacity_name` in the message when a record exceeds it). `which` names the record
// ("keyframe 3"). Errors read "byte N: <which>[, feature j]: what" (N from the start of the buffer
// given to `in`) and leave in.offset() unspecified. Refuses a valid flag other than 0/1 and a
// valid point that is non-finite, not in front of the camera or has no positive disparity. Does
// not allocate.
Status read_keyframe_record(ByteReader& in, const std::string& which,
                            const std::string& capacity_name, std::uint32_t& keyframe_id,
                            KeyframeFeatures& features);

}  // namespace sae::algos
