#include "tools/common/preflight.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>

namespace sae::tools {

namespace {

// Creates and removes `probe`; an error names `what`, `shown` and the reason.
Status write_probe(const std::string& probe, const std::string& what, const std::string& shown) {
  std::FILE* file = std::fopen(probe.c_str(), "wb");
  if (file == nullptr)
    return Status::error(what + " " + shown + ": cannot be written (" + std::strerror(errno) + ")");
  const bool written = std::fputc('x', file) != EOF;
  const bool closed = std::fclose(file) == 0;
  std::remove(probe.c_str());
  if (!written || !closed)
    return Status::error(what + " " + shown + ": cannot be written (a write failed)");
  return Status::ok();
}

}  // namespace

Status prepare_output_folder(const std::string& dir, const std::string& what) {
  namespace fs = std::filesystem;
  if (dir.empty()) return Status::error(what + ": an empty path where a folder is expected");
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    return Status::error(what + " " + dir + ": not a folder");
  fs::create_directories(dir, ec);
  if (ec)
    return Status::error(what + " " + dir + ": cannot create the folder (" + ec.message() + ")");
  return write_probe((fs::path(dir) / ".sae-write-probe").string(), what, dir);
}

Status check_output_file(const std::string& path, const std::string& what) {
  namespace fs = std::filesystem;
  if (path.empty()) return Status::error(what + ": an empty path where a file is expected");
  std::error_code ec;
  if (fs::is_directory(path, ec))
    return Status::error(what + " " + path + ": a folder, not a file");
  const fs::path parent = fs::path(path).has_parent_path() ? fs::path(path).parent_path() : ".";
  if (!fs::is_directory(parent, ec))
    return Status::error(what + " " + path + ": its folder " + parent.string() + " does not exist");
  return write_probe(
      (parent / ("." + fs::path(path).filename().string() + ".sae-write-probe")).string(), what,
      path);
}

}  // namespace sae::tools
