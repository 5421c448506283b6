#pragma once
// The saved map's bytes as the loader reads them: a window at a time, at the file's offsets,
// either from bytes already in memory or from the file itself. Reading the file a window at a
// time holds at most one section other than the features (the grid's, a few MB) or one keyframe
// record beside the map it fills, instead of a copy of a file of tens of MB (issue 13: the
// --load-map run's peak memory). One loader over both keeps their messages identical.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "hal/support/byte_stream.hpp"
#include "hal/support/status.hpp"

namespace sae::algos::map_file::detail {

class MapBytes {
 public:
  virtual ~MapBytes() = default;
  std::size_t size() const { return size_; }
  // Points `out` at bytes [offset, offset + count) (within size()), with the file's offsets. The
  // window stays valid until the next call.
  virtual Status window(std::size_t offset, std::size_t count, ByteReader& out) = 0;

 protected:
  std::size_t size_ = 0;
};

class MemoryBytes final : public MapBytes {
 public:
  MemoryBytes(const std::uint8_t* data, std::size_t size) : data_(data) { size_ = size; }
  Status window(std::size_t offset, std::size_t count, ByteReader& out) override {
    out = ByteReader(data_, offset + count, offset);
    return Status::ok();
  }

 private:
  const std::uint8_t* data_;
};

class FileBytes final : public MapBytes {
 public:
  FileBytes() = default;
  FileBytes(const FileBytes&) = delete;
  FileBytes& operator=(const FileBytes&) = delete;
  ~FileBytes() override;

  // A regular file of at most kMaxSavedMapBytes (check_input_file), opened for reading.
  Status open(const std::string& path);
  Status window(std::size_t offset, std::size_t count, ByteReader& out) override;
  // Whether the file now holds more than size() bytes (it grew while it was read).
  bool grew();

 private:
  std::FILE* file_ = nullptr;
  std::vector<std::uint8_t> buffer_;  // the current window
};

}  // namespace sae::algos::map_file::detail
