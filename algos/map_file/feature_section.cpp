// The "FEAT" section: the keyframe features, as the records of algos/perception/feature_store_io.
#include <algorithm>
#include <string>

#include "algos/map_file/sections.hpp"
#include "algos/perception/feature_store_io.hpp"

namespace sae::algos::map_file::detail {

Status write_features(const algos::FeatureStore* store, ByteWriter& w,
                      std::vector<std::uint8_t>& data) {
  const std::size_t keyframes = store ? store->size() : 0;
  w.u64(keyframes);
  std::size_t max_features = 0;
  for (std::size_t i = 0; i < keyframes; ++i)
    max_features = std::max(max_features, store->features(i).size());
  // Each record is read back as load_map() will read it, so that a map that saves also loads.
  algos::KeyframeFeatures check;
  check.reserve(max_features, algos::Keypoints::dropped);
  for (std::size_t i = 0; i < keyframes; ++i) {
    const std::size_t start = w.size();
    algos::write_keyframe_record(store->keyframe_id(i), store->features(i), w);
    ByteReader r(data.data(), data.size(), start);
    std::uint32_t id = 0;
    const Status read = algos::read_keyframe_record(r, "feature store slot " + std::to_string(i),
                                                    "the largest keyframe", id, check);
    if (!read) return Status::error(read.message().substr(read.message().find(": ") + 2));
  }
  return Status::ok();
}

// Keyframe record by keyframe record: the features are most of a saved map's bytes, and a window
// of one record is all that is held of them. A record's window reaches as far as its feature
// count says (no further than the payload); a count above the capacity is refused after the
// record's header, so its window holds only that.
Status read_features(MapBytes& bytes, SectionReader& s, const LoadedMapCapacities& caps,
                     algos::FeatureStore& store, algos::KeyframeFeatures& scratch) {
  if (const Status st = s.window(bytes, s.in.offset(), std::min<std::size_t>(8, s.remaining()));
      !st)
    return st;
  std::uint64_t keyframes = 0;
  if (!s.in.u64(keyframes)) return s.error("keyframe count truncated");
  if (keyframes > caps.features.capacity_keyframes)
    return capacity_error(s, s.in.offset() - 8, keyframes, "keyframes with features",
                          "features.capacity_keyframes", caps.features.capacity_keyframes);
  for (std::uint64_t i = 0; i < keyframes; ++i) {
    const std::size_t at = s.in.offset();
    const std::size_t left = s.remaining();
    if (const Status st = s.window(bytes, at, std::min(algos::kKeyframeRecordHeaderBytes, left));
        !st)
      return st;
    std::uint32_t id = 0, count = 0;
    std::size_t record_bytes = algos::kKeyframeRecordHeaderBytes;
    if (s.in.u32(id) && s.in.u32(count) && count <= scratch.capacity())
      record_bytes += std::size_t{count} * algos::kFeatureRecordBytes;
    if (const Status st = s.window(bytes, at, std::min(record_bytes, left)); !st) return st;
    const Status read =
        algos::read_keyframe_record(s.in, s.section() + ": keyframe " + std::to_string(i),
                                    "the capacity features.max_features", id, scratch);
    if (!read) return read;
    if (store.add(id, scratch) != algos::StoreResult::stored)  // capacities match: cannot happen
      return s.error("keyframe " + std::to_string(i) + ": the feature store refused it");
  }
  if (s.remaining() != 0)
    return s.error(std::to_string(s.remaining()) + " bytes after the last keyframe record");
  return Status::ok();
}

}  // namespace sae::algos::map_file::detail
