#include "algos/perception/feature_store_io.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>

namespace sae::algos {

namespace {

constexpr char kMagic[8] = {'S', 'A', 'E', 'F', 'E', 'A', 'T', '1'};
constexpr std::uint32_t kVersion = 2;
constexpr std::size_t kHeaderBytes = 8 + 4 + 4 + 8;
static_assert(kFeatureRecordBytes == 17 + kDescriptorBytes,
              "feature record layout changed: bump kVersion");

Status error_at(std::size_t offset, const std::string& what) {
  return Status::error("byte " + std::to_string(offset) + ": " + what);
}

// The whole file (a start-up read); false when it cannot be opened or read.
bool read_file(const std::string& path, std::vector<std::uint8_t>& data) {
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (!file) return false;
  std::uint8_t chunk[65536];
  std::size_t n = 0;
  while ((n = std::fread(chunk, 1, sizeof chunk, file)) > 0)
    data.insert(data.end(), chunk, chunk + n);
  const bool failed = std::ferror(file) != 0;
  std::fclose(file);
  return !failed;
}

}  // namespace

void write_keyframe_record(std::uint32_t keyframe_id, const KeyframeFeatures& features,
                           ByteWriter& out) {
  out.u32(keyframe_id);
  out.u32(static_cast<std::uint32_t>(features.size()));
  for (std::size_t j = 0; j < features.size(); ++j) {
    out.bytes(features.descriptor(j).bytes, kDescriptorBytes);
    const CameraPoint& p = features.point(j);
    out.f32(p.x_m);
    out.f32(p.y_m);
    out.f32(p.z_m);
    out.f32(p.disparity_px);
    out.u8(p.valid ? 1 : 0);
  }
}

Status read_keyframe_record(ByteReader& in, const std::string& which,
                            const std::string& capacity_name, std::uint32_t& keyframe_id,
                            KeyframeFeatures& features) {
  features.clear();
  if (features.has_keypoints())
    return error_at(in.offset(),
                    which + ": read into storage that keeps keypoints (records hold none)");
  std::uint32_t count = 0;
  if (!in.u32(keyframe_id) || !in.u32(count)) return error_at(in.offset(), which + ": truncated");
  if (count > features.capacity())
    return error_at(in.offset() - 4, which + ": " + std::to_string(count) + " features exceed " +
                                         capacity_name + " (" +
                                         std::to_string(features.capacity()) + ")");
  for (std::uint32_t j = 0; j < count; ++j) {
    const std::size_t start = in.offset();
    const auto feature_error = [&](const char* what) {
      return error_at(start, which + ", feature " + std::to_string(j) + ": " + what);
    };
    if (in.remaining() < kFeatureRecordBytes) return feature_error("truncated");
    Descriptor d;
    CameraPoint p;
    std::uint8_t valid = 0;
    // Cannot fail: the record length was checked above.
    in.bytes(d.bytes, kDescriptorBytes);
    in.f32(p.x_m);
    in.f32(p.y_m);
    in.f32(p.z_m);
    in.f32(p.disparity_px);
    in.u8(valid);
    if (valid > 1) return feature_error("valid flag not 0/1");
    p.valid = valid == 1;
    if (p.valid && (!std::isfinite(p.x_m) || !std::isfinite(p.y_m) || !std::isfinite(p.z_m) ||
                    !(p.x_m > 0.0f) || !(p.disparity_px > 0.0f)))
      return feature_error("non-finite or invalid values");
    features.add(Keypoint{}, d);  // within capacity: count was checked; the keypoint is dropped
    features.point(features.size() - 1) = p;
  }
  return Status::ok();
}

Status save_feature_store(const FeatureStore& store, const std::string& path) {
  std::vector<std::uint8_t> data;
  ByteWriter w(data);
  w.bytes(kMagic, sizeof kMagic);
  w.u32(kVersion);
  std::uint32_t max_features = 0;
  for (std::size_t i = 0; i < store.size(); ++i)
    max_features = std::max(max_features, static_cast<std::uint32_t>(store.features(i).size()));
  w.u32(max_features);
  w.u64(store.size());
  for (std::size_t i = 0; i < store.size(); ++i)
    write_keyframe_record(store.keyframe_id(i), store.features(i), w);
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (!file) return Status::error(path + ": cannot open for writing");
  const bool written = std::fwrite(data.data(), 1, data.size(), file) == data.size();
  const bool closed = std::fclose(file) == 0;
  if (!written || !closed) return Status::error(path + ": write failed");
  return Status::ok();
}

Status load_feature_store(const std::string& path, FeatureStore& store) {
  std::vector<std::uint8_t> data;
  if (!read_file(path, data)) return Status::error(path + ": cannot open for reading");
  const auto fail = [&](Status s) { return s.with_context(path); };
  ByteReader r(data.data(), data.size());
  char magic[8] = {};
  if (!r.bytes(magic, sizeof magic) || std::memcmp(magic, kMagic, sizeof kMagic) != 0)
    return fail(error_at(0, "not a feature store (magic \"SAEFEAT1\" expected)"));
  std::uint32_t version = 0, max_features = 0;
  std::uint64_t keyframes = 0;
  if (!r.u32(version)) return fail(error_at(r.offset(), "truncated header"));
  if (version != kVersion)
    return fail(error_at(8, "unsupported version " + std::to_string(version) + " (expected 2)"));
  if (!r.u32(max_features) || !r.u64(keyframes))
    return fail(error_at(r.offset(), "truncated header"));
  if (keyframes > store.capacity() - store.size())
    return fail(error_at(kHeaderBytes,
                         std::to_string(keyframes) + " keyframes do not fit the store (" +
                             std::to_string(store.capacity() - store.size()) + " slots free)"));
  KeyframeFeatures features;
  features.reserve(max_features, Keypoints::dropped);
  for (std::uint64_t i = 0; i < keyframes; ++i) {
    const std::size_t start = r.offset();
    const std::string which = "keyframe " + std::to_string(i);
    std::uint32_t id = 0;
    const Status read = read_keyframe_record(r, which, "the header's max_features", id, features);
    if (!read) return fail(read);
    const StoreResult stored = store.add(id, features);
    if (stored == StoreResult::too_many_features)
      return fail(error_at(start, which + ": " + std::to_string(features.size()) +
                                      " features exceed the store's slot size"));
    if (stored == StoreResult::full) return fail(error_at(start, which + ": the store is full"));
  }
  if (r.remaining() > 0)
    return fail(error_at(r.offset(), "trailing bytes after the last keyframe"));
  return Status::ok();
}

}  // namespace sae::algos
