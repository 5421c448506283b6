// The kernel of sae-run-stand-in (tools/sae-run/main.cpp linked with this instead of
// tools/sae-run/device_kernel.cpp), for the signal-stop test: the board's depth and stereo nodes
// are fake V4L2 devices (FakeKernel) that capture a frame whenever one is due on the real
// CLOCK_MONOTONIC (a flat wall 2 m ahead, a grey pattern); every other call is the real kernel's,
// so the MCU's pty, the IIO FIFO and sysfs tree the test made, the clock and its interrupted
// sleeps are all real.
#include <cstdint>
#include <memory>
#include <vector>

#include "platform/qcs605/board.hpp"
#include "tests/qcs605/fake_kernel.hpp"
#include "tools/sae-run/device_kernel.hpp"

namespace sae::test {
namespace {

class StandInKernel final : public qcs605::Kernel {
 public:
  explicit StandInKernel(const qcs605::BoardConfig& board)
      : fake_(board.sysfs_root), real_(board.sysfs_root) {
    const hal::DepthIntrinsics& d = board.depth.info.intrinsics;
    const hal::CameraIntrinsics& c = board.stereo.info.intrinsics;
    depth_.node = &fake_.add_v4l2(board.depth.device);
    depth_.pixels.assign(static_cast<std::size_t>(d.width_px) * d.height_px * 2, 0);
    for (std::size_t i = 0; i < depth_.pixels.size(); i += 2) {
      depth_.pixels[i] = 2000 & 0xFF;  // 2000 mm, little-endian Z16
      depth_.pixels[i + 1] = 2000 >> 8;
    }
    depth_.period_ns = hal::from_seconds(1.0 / board.depth.info.frame_rate_hz);
    left_.node = &fake_.add_v4l2(board.stereo.left_device);
    right_.node = &fake_.add_v4l2(board.stereo.right_device);
    left_.pixels.resize(static_cast<std::size_t>(c.width_px) * c.height_px);
    for (std::size_t i = 0; i < left_.pixels.size(); ++i)
      left_.pixels[i] = static_cast<std::uint8_t>((i / 7) * 37);
    right_.pixels = left_.pixels;
    left_.period_ns = right_.period_ns = hal::from_seconds(1.0 / board.stereo.info.frame_rate_hz);
  }

  int open(const char* path, int flags) override { return fake_.open(path, flags); }
  int close(int fd) override { return fake_.close(fd); }
  long read(int fd, void* b, std::size_t n) override { return fake_.read(fd, b, n); }
  long write(int fd, const void* b, std::size_t n) override { return fake_.write(fd, b, n); }
  int ioctl(int fd, unsigned long request, void* argument) override {
    publish();
    return fake_.ioctl(fd, request, argument);
  }
  int poll(pollfd* fds, nfds_t count, int timeout_ms) override {
    return fake_.poll(fds, count, timeout_ms);
  }
  void* mmap(std::size_t length, int protection, int flags, int fd, off_t offset,
             int& error) override {
    return fake_.mmap(length, protection, flags, fd, offset, error);
  }
  int munmap(void* address, std::size_t length) override { return fake_.munmap(address, length); }
  int tcgetattr(int fd, termios& t) override { return fake_.tcgetattr(fd, t); }
  int tcsetattr(int fd, const termios& t) override { return fake_.tcsetattr(fd, t); }
  Status read_sysfs(const std::string& p, std::string& text) override {
    return fake_.read_sysfs(p, text);
  }
  Status write_sysfs(const std::string& p, const std::string& text) override {
    return fake_.write_sysfs(p, text);
  }
  Status list_sysfs(const std::string& p, std::vector<std::string>& names) override {
    return fake_.list_sysfs(p, names);
  }
  std::string sysfs_root() const override { return fake_.sysfs_root(); }
  int clock_gettime(clockid_t clock, timespec& now) override {
    return real_.clock_gettime(clock, now);
  }
  int clock_nanosleep(clockid_t clock, int flags, const timespec& deadline) override {
    return real_.clock_nanosleep(clock, flags, deadline);
  }
  int mlockall(int flags) override { return real_.mlockall(flags); }
  int sched_setscheduler(pid_t pid, int policy, const sched_param& parameter) override {
    return real_.sched_setscheduler(pid, policy, parameter);
  }
  int sched_setaffinity(pid_t pid, const cpu_set_t& cpus) override {
    return real_.sched_setaffinity(pid, cpus);
  }
  int online_cpu_count() override { return real_.online_cpu_count(); }

 private:
  struct Node {
    FakeV4l2Device* node = nullptr;
    std::vector<std::uint8_t> pixels;
    hal::TimeNs period_ns = 0;
    hal::TimeNs next_ns = -1;
    std::uint32_t sequence = 0;
  };
  // Captures the frames due by now (at most one per node: a late reader sees the newest); the
  // stereo pair together, with one stamp.
  void publish() {
    timespec t{};
    real_.clock_gettime(CLOCK_MONOTONIC, t);
    const hal::TimeNs now_ns = static_cast<hal::TimeNs>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
    if (due(depth_, depth_.node->streaming, now_ns))
      depth_.node->capture(depth_.sequence++, now_ns, depth_.pixels);
    if (due(left_, left_.node->streaming && right_.node->streaming, now_ns)) {
      left_.node->capture(left_.sequence, now_ns, left_.pixels);
      right_.node->capture(left_.sequence++, now_ns, right_.pixels);
    }
  }
  static bool due(Node& n, bool streaming, hal::TimeNs now_ns) {
    if (!streaming) return false;
    if (n.next_ns < 0) n.next_ns = now_ns;
    if (now_ns < n.next_ns) return false;
    n.next_ns = now_ns + n.period_ns;
    return true;
  }

  FakeKernel fake_;
  qcs605::LinuxKernel real_;
  Node depth_, left_, right_;
};

}  // namespace
}  // namespace sae::test

namespace sae::tools {

std::unique_ptr<qcs605::Kernel> make_device_kernel(const qcs605::BoardConfig& board) {
  return std::make_unique<test::StandInKernel>(board);
}

}  // namespace sae::tools
