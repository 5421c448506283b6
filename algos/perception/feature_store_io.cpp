#include "algos/perception/feature_store_io.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>

namespace sae::algos {

namespace {

constexpr char kMagic[8] = {'S', 'A', 'E', 'F', 'E', 'A', 'T', '1'};
constexpr std::uint32_t kVersion = 1;
// Bytes of one feature record in the file (keypoint, octave, descriptor, point, flags).
constexpr std::size_t kFeatureBytes = 4 * 4 + 2 + kDescriptorBytes + 4 * 4 + 1;
static_assert(kFeatureBytes == 35 + kDescriptorBytes, "feature record layout changed: bump kVersion");

class Writer {
 public:
  explicit Writer(std::FILE* file) : file_(file) {}
  void u8(std::uint8_t v) { ok_ = ok_ && std::fputc(v, file_) != EOF; }
  void u16(std::uint16_t v) {
    u8(static_cast<std::uint8_t>(v));
    u8(static_cast<std::uint8_t>(v >> 8));
  }
  void u32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) u8(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void u64(std::uint64_t v) {
    for (int i = 0; i < 8; ++i) u8(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void f32(float v) {
    std::uint32_t bits = 0;
    std::memcpy(&bits, &v, 4);
    u32(bits);
  }
  void bytes(const void* data, std::size_t n) { ok_ = ok_ && std::fwrite(data, 1, n, file_) == n; }
  bool ok() const { return ok_; }

 private:
  std::FILE* file_;
  bool ok_ = true;
};

class Reader {
 public:
  Reader(std::FILE* file, const std::string& path) : file_(file), path_(path) {}
  bool bytes(void* data, std::size_t n) {
    if (std::fread(data, 1, n, file_) != n) return false;
    offset_ += n;
    return true;
  }
  bool u8(std::uint8_t& v) { return bytes(&v, 1); }
  bool u16(std::uint16_t& v) {
    std::uint8_t b[2];
    if (!bytes(b, 2)) return false;
    v = static_cast<std::uint16_t>(b[0] | (b[1] << 8));
    return true;
  }
  bool u32(std::uint32_t& v) {
    std::uint8_t b[4];
    if (!bytes(b, 4)) return false;
    v = 0;
    for (int i = 3; i >= 0; --i) v = (v << 8) | b[i];
    return true;
  }
  bool u64(std::uint64_t& v) {
    std::uint8_t b[8];
    if (!bytes(b, 8)) return false;
    v = 0;
    for (int i = 7; i >= 0; --i) v = (v << 8) | b[i];
    return true;
  }
  bool f32(float& v) {
    std::uint32_t bits = 0;
    if (!u32(bits)) return false;
    std::memcpy(&v, &bits, 4);
    return true;
  }
  Status error(const std::string& what) const { return error_at(offset_, what); }
  Status error_at(std::size_t offset, const std::string& what) const {
    return Status::error(path_ + ": byte " + std::to_string(offset) + ": " + what);
  }

 private:
  std::FILE* file_;
  const std::string& path_;
  std::size_t offset_ = 0;
};

}  // namespace

Status save_feature_store(const FeatureStore& store, const std::string& path) {
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (!file) return Status::error(path + ": cannot open for writing");
  Writer w(file);
  w.bytes(kMagic, sizeof kMagic);
  w.u32(kVersion);
  std::uint32_t max_features = 0;
  for (std::size_t i = 0; i < store.size(); ++i)
    max_features = std::max(max_features, static_cast<std::uint32_t>(store.features(i).size()));
  w.u32(max_features);
  w.u64(store.size());
  for (std::size_t i = 0; i < store.size(); ++i) {
    const KeyframeFeatures& f = store.features(i);
    w.u32(store.keyframe_id(i));
    w.u32(static_cast<std::uint32_t>(f.size()));
    for (std::size_t j = 0; j < f.size(); ++j) {
      const Keypoint& k = f.keypoint(j);
      w.f32(k.u_px);
      w.f32(k.v_px);
      w.f32(k.response);
      w.f32(k.angle_deg);
      w.u16(static_cast<std::uint16_t>(k.octave));
      w.bytes(f.descriptor(j).bytes, kDescriptorBytes);
      const CameraPoint& p = f.point(j);
      w.f32(p.x_m);
      w.f32(p.y_m);
      w.f32(p.z_m);
      w.f32(p.disparity_px);
      w.u8(p.valid ? 1 : 0);
    }
  }
  const bool written = w.ok();
  const bool closed = std::fclose(file) == 0;
  if (!written || !closed) return Status::error(path + ": write failed");
  return Status::ok();
}

Status load_feature_store(const std::string& path, FeatureStore& store) {
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (!file) return Status::error(path + ": cannot open for reading");
  Reader r(file, path);
  const auto fail_at = [&](std::size_t offset, const std::string& what) {
    Status s = r.error_at(offset, what);
    std::fclose(file);
    return s;
  };
  const auto fail = [&](const std::string& what) {
    Status s = r.error(what);
    std::fclose(file);
    return s;
  };
  char magic[8] = {};
  if (!r.bytes(magic, sizeof magic) || std::memcmp(magic, kMagic, sizeof kMagic) != 0)
    return fail_at(0, "not a feature store (magic \"SAEFEAT1\" expected)");
  std::uint32_t version = 0, max_features = 0;
  std::uint64_t keyframes = 0;
  if (!r.u32(version)) return fail("truncated header");
  if (version != kVersion)
    return fail_at(8, "unsupported version " + std::to_string(version) + " (expected 1)");
  if (!r.u32(max_features) || !r.u64(keyframes)) return fail("truncated header");
  if (keyframes > store.capacity() - store.size())
    return fail(std::to_string(keyframes) + " keyframes do not fit the store (" +
                std::to_string(store.capacity() - store.size()) + " slots free)");
  KeyframeFeatures features;
  features.reserve(max_features);
  for (std::uint64_t i = 0; i < keyframes; ++i) {
    std::uint32_t id = 0, count = 0;
    const std::string which = "keyframe " + std::to_string(i);
    if (!r.u32(id) || !r.u32(count)) return fail(which + ": truncated");
    if (count > max_features)
      return fail(which + ": " + std::to_string(count) + " features exceed the header's " +
                  std::to_string(max_features));
    features.clear();
    for (std::uint32_t j = 0; j < count; ++j) {
      Keypoint k;
      Descriptor d;
      CameraPoint p;
      std::uint16_t octave = 0;
      std::uint8_t valid = 0;
      if (!r.f32(k.u_px) || !r.f32(k.v_px) || !r.f32(k.response) || !r.f32(k.angle_deg) ||
          !r.u16(octave) || !r.bytes(d.bytes, kDescriptorBytes) || !r.f32(p.x_m) || !r.f32(p.y_m) ||
          !r.f32(p.z_m) || !r.f32(p.disparity_px) || !r.u8(valid))
        return fail(which + ", feature " + std::to_string(j) + ": truncated");
      k.octave = static_cast<std::int16_t>(octave);
      if (valid > 1) return fail(which + ", feature " + std::to_string(j) + ": valid flag not 0/1");
      p.valid = valid == 1;
      if (!std::isfinite(k.u_px) || !std::isfinite(k.v_px) ||
          (p.valid && (!std::isfinite(p.x_m) || !std::isfinite(p.y_m) || !std::isfinite(p.z_m) ||
                       !(p.x_m > 0.0f) || !(p.disparity_px > 0.0f))))
        return fail(which + ", feature " + std::to_string(j) + ": non-finite or invalid values");
      features.add(k, d);
      features.point(features.size() - 1) = p;
    }
    const StoreResult stored = store.add(id, features);
    if (stored == StoreResult::too_many_features)
      return fail(which + ": " + std::to_string(count) + " features exceed the store's slot size");
    if (stored == StoreResult::full) return fail(which + ": the store is full");
  }
  std::uint8_t extra = 0;
  if (r.u8(extra)) return fail("trailing bytes after the last keyframe");
  std::fclose(file);
  return Status::ok();
}

}  // namespace sae::algos
