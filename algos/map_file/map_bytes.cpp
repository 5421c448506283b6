#include "algos/map_file/map_bytes.hpp"

#include <cerrno>
#include <cstring>

#include "algos/map_file/map_format.hpp"
#include "hal/support/input_file.hpp"

namespace sae::algos::map_file::detail {

FileBytes::~FileBytes() {
  if (file_ != nullptr) std::fclose(file_);
}

Status FileBytes::open(const std::string& path) {
  std::uint64_t size = 0;
  if (const Status s = check_input_file(path, kMaxSavedMapBytes, &size); !s) return s;
  file_ = std::fopen(path.c_str(), "rb");
  if (file_ == nullptr)
    return Status::error(path + ": cannot open for reading (" + std::strerror(errno) + ")");
  size_ = static_cast<std::size_t>(size);
  return Status::ok();
}

Status FileBytes::window(std::size_t offset, std::size_t count, ByteReader& out) {
  if (buffer_.size() < count) buffer_.resize(count);
  // kMaxSavedMapBytes (1 GiB) fits a long on every target, 32-bit ones included.
  if (std::fseek(file_, static_cast<long>(offset), SEEK_SET) != 0)
    return Status::error("byte " + std::to_string(offset) + ": cannot seek (" +
                         std::strerror(errno) + ")");
  const std::size_t read = count > 0 ? std::fread(buffer_.data(), 1, count, file_) : 0;
  if (read != count) {
    if (std::ferror(file_) != 0)
      return Status::error("byte " + std::to_string(offset + read) + ": read error");
    return Status::error("byte " + std::to_string(offset + read) +
                         ": the file shrank while read (" + std::to_string(size_) +
                         " bytes expected)");
  }
  out = ByteReader::window(buffer_.data(), count, offset);
  return Status::ok();
}

bool FileBytes::grew() {
  char extra = 0;
  return std::fseek(file_, static_cast<long>(size_), SEEK_SET) == 0 &&
         std::fread(&extra, 1, 1, file_) == 1;
}

}  // namespace sae::algos::map_file::detail
