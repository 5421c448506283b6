#include "hal/support/input_file.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>

namespace sae {

namespace {

const char* kind_of(std::filesystem::file_type type) {
  switch (type) {
    case std::filesystem::file_type::directory:
      return "a folder";
    case std::filesystem::file_type::fifo:
      return "a FIFO (named pipe)";
    case std::filesystem::file_type::character:
      return "a character device";
    case std::filesystem::file_type::block:
      return "a block device";
    case std::filesystem::file_type::socket:
      return "a socket";
    default:
      return "not a regular file";
  }
}

template <class Bytes>
Status read_into(const std::string& path, std::uint64_t max_bytes, Bytes& out) {
  std::uint64_t size = 0;
  Status s = check_input_file(path, max_bytes, &size);
  if (!s) return s;
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr)
    return Status::error(path + ": cannot open for reading (" + std::strerror(errno) + ")");
  out.clear();
  out.resize(static_cast<std::size_t>(size));
  const std::size_t read = size > 0 ? std::fread(&out[0], 1, out.size(), file) : 0;
  // The file may have grown since it was measured: one byte more is enough to tell.
  char extra = 0;
  const bool grew = std::fread(&extra, 1, 1, file) == 1;
  const bool failed = std::ferror(file) != 0;
  std::fclose(file);
  if (failed) return Status::error(path + ": read error");
  if (read != out.size())
    return Status::error(path + ": byte " + std::to_string(read) +
                         ": the file shrank while read (" + std::to_string(size) +
                         " bytes expected)");
  if (grew)
    return Status::error(path + ": the file grew while read (more than " + std::to_string(size) +
                         " bytes)");
  return Status::ok();
}

}  // namespace

Status check_input_file(const std::string& path, std::uint64_t max_bytes, std::uint64_t* size) {
  namespace fs = std::filesystem;
  if (path.empty()) return Status::error("an empty path where a file is expected");
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (ec || status.type() == fs::file_type::not_found) {
    if (status.type() == fs::file_type::not_found)
      return Status::error(path + ": cannot open: no such file");
    return Status::error(path + ": cannot be read (" + ec.message() + ")");
  }
  if (status.type() != fs::file_type::regular)
    return Status::error(path + ": " + kind_of(status.type()) + ", not a file");
  const std::uintmax_t bytes = fs::file_size(path, ec);
  if (ec) return Status::error(path + ": cannot read its size (" + ec.message() + ")");
  if (bytes > max_bytes)
    return Status::error(path + ": " + std::to_string(bytes) + " bytes, more than the " +
                         std::to_string(max_bytes) + " bytes such a file may have");
  if (size != nullptr) *size = bytes;
  return Status::ok();
}

Status read_input_file(const std::string& path, std::uint64_t max_bytes, std::string& out) {
  return read_into(path, max_bytes, out);
}

Status read_input_file(const std::string& path, std::uint64_t max_bytes,
                       std::vector<std::uint8_t>& out) {
  return read_into(path, max_bytes, out);
}

}  // namespace sae
