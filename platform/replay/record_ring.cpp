#include "platform/replay/record_ring.hpp"

#include <cstring>

namespace sae::replay {

Status RecordRing::reserve(std::size_t capacity_bytes) {
  if (capacity_bytes < 4096 || capacity_bytes > (std::size_t{1} << 30))
    return Status::error("recording ring: " + std::to_string(capacity_bytes) +
                         " bytes is outside [4096, 1 GiB]");
  buffer_.assign(capacity_bytes, 0);
  head_ = 0;
  used_ = 0;
  return Status::ok();
}

void RecordRing::put(const void* data, std::size_t size) {
  // write() checked the room for the whole record.
  crc_ = crc32c_update(crc_, data, size);
  const auto* p = static_cast<const std::uint8_t*>(data);
  while (size > 0) {
    const std::size_t n = std::min(size, buffer_.size() - head_);
    std::memcpy(buffer_.data() + head_, p, n);
    head_ = (head_ + n) % buffer_.size();
    used_ += n;
    p += n;
    size -= n;
  }
}

Status RecordRing::drain_to(std::FILE* file) {
  std::size_t tail = (head_ + buffer_.size() - used_) % buffer_.size();
  while (used_ > 0) {
    const std::size_t n = std::min(used_, buffer_.size() - tail);
    if (std::fwrite(buffer_.data() + tail, 1, n, file) != n)
      return Status::error("recording: cannot write the log (disk full?)");
    tail = (tail + n) % buffer_.size();
    used_ -= n;
  }
  return Status::ok();
}

void RecordRing::drain_to(std::vector<std::uint8_t>& out) {
  std::size_t tail = (head_ + buffer_.size() - used_) % buffer_.size();
  while (used_ > 0) {
    const std::size_t n = std::min(used_, buffer_.size() - tail);
    out.insert(out.end(), buffer_.data() + tail, buffer_.data() + tail + n);
    tail = (tail + n) % buffer_.size();
    used_ -= n;
  }
}

}  // namespace sae::replay
