#pragma once
// Shared by the harnesses: abort() on a violated invariant, a reader that turns fuzz bytes into
// bounded values (past the end every read gives its lowest value, so a short input is still a
// complete one), and a per-process scratch folder for loaders that only take paths.
#include <stdlib.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <system_error>

namespace sae::fuzz {

// The caller's line is printed, so that a crash report names the invariant.
inline void require(bool condition, int line = __builtin_LINE()) {
  if (condition) return;
  std::fprintf(stderr, "invariant violated at line %d of the harness\n", line);
  std::abort();
}

class FuzzInput {
 public:
  FuzzInput(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  std::uint8_t u8() { return at_ < size_ ? data_[at_++] : 0; }
  std::uint16_t u16() {
    const unsigned lo = u8();
    return static_cast<std::uint16_t>(lo | static_cast<unsigned>(u8()) << 8);
  }
  std::uint32_t u32() {
    const std::uint32_t lo = u16();
    return lo | std::uint32_t{u16()} << 16;
  }
  bool flag() { return (u8() & 1u) != 0; }
  // An integer in [lo, hi].
  int between(int lo, int hi) {
    return lo + static_cast<int>(u16() % static_cast<unsigned>(hi - lo + 1));
  }
  // A value in [lo, hi] on 65536 steps.
  double real(double lo, double hi) { return lo + (hi - lo) * (u16() / 65535.0); }
  // Any double bit pattern (NaN, infinities, subnormals).
  double raw_double() {
    std::uint64_t bits = u32();
    bits |= std::uint64_t{u32()} << 32;
    double v = 0.0;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }
  // Mostly a value in [lo, hi]; one time in 16 any bit pattern.
  double real_or_raw(double lo, double hi) {
    return (u8() & 15u) == 15u ? raw_double() : real(lo, hi);
  }
  std::size_t remaining() const { return size_ - at_; }
  const std::uint8_t* rest() const { return data_ + at_; }
  void skip(std::size_t n) { at_ += n < remaining() ? n : remaining(); }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t at_ = 0;
};

// A folder of this process for the files that loaders read by path (removed at exit).
inline const std::string& scratch_folder() {
  struct Folder {
    std::string path;
    Folder() {
      char pattern[] = "/tmp/sae-fuzz-XXXXXX";
      const char* made = mkdtemp(pattern);
      require(made != nullptr);
      path = made;
    }
    ~Folder() {
      std::error_code ignored;
      std::filesystem::remove_all(path, ignored);
    }
  };
  static const Folder folder;
  return folder.path;
}

// Writes `size` bytes to `name` in the scratch folder; returns its path.
inline std::string write_scratch_file(const std::string& name, const void* data, std::size_t size) {
  const std::string path = scratch_folder() + "/" + name;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  require(f != nullptr);
  require(size == 0 || std::fwrite(data, 1, size, f) == size);
  require(std::fclose(f) == 0);
  return path;
}

}  // namespace sae::fuzz
