#pragma once
// Stand-ins for the kernel behind platform/qcs605's Kernel seam, for the QCS605 driver tests:
// FakeKernel passes every call to the real kernel (a pty, a FIFO and a sysfs tree in a temporary
// folder are real files) except the device nodes registered as fake V4L2 devices, which it
// serves itself, and it logs every sysfs write in order. Header-only so that each test_qcs605_*
// executable stays one file plus this.
#include <linux/videodev2.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "platform/qcs605/kernel.hpp"

namespace sae::test {

// A V4L2 single-planar capture node with mmap streaming, as the driver sees it through ioctl.
struct FakeV4l2Device {
  // What the device answers.
  std::uint32_t capabilities = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
  std::uint32_t give_width = 0, give_height = 0;  // 0: what was asked
  std::uint32_t give_pixel_format = 0;            // 0: what was asked
  std::uint32_t extra_stride_bytes = 0;           // row padding
  std::uint32_t max_buffers = 8;                  // REQBUFS grants at most this many

  // State the test may inspect.
  std::uint32_t width = 0, height = 0, pixel_format = 0, stride = 0;
  std::vector<std::vector<std::uint8_t>> buffers;
  // Buffers the driver may fill, and filled ones waiting for DQBUF, oldest first. Vectors with
  // room reserved rather than deques, so that queueing allocates nothing (the allocation tests
  // count the driver's allocations, not the fake's).
  std::vector<std::uint32_t> queued;
  std::vector<v4l2_buffer> done;
  bool streaming = false;
  int unmapped = 0;
  std::uint64_t frames_lost_no_buffer = 0;

  std::size_t frame_bytes() const { return static_cast<std::size_t>(stride) * height; }
  bool multiplanar() const { return !(capabilities & V4L2_CAP_VIDEO_CAPTURE); }
  std::uint32_t buffer_type() const {
    return multiplanar() ? V4L2_BUF_TYPE_VIDEO_CAPTURE_MPLANE : V4L2_BUF_TYPE_VIDEO_CAPTURE;
  }

  // Fills the oldest queued buffer with `pixels` (row-major, width * bytes-per-pixel per row,
  // copied into the padded rows) and marks it done. With no buffer queued the frame is lost, as
  // on a real driver.
  void capture(std::uint32_t sequence, std::int64_t stamp_ns,
               const std::vector<std::uint8_t>& pixels,
               std::uint32_t flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC, std::size_t bytesused = 0) {
    if (queued.empty()) {
      ++frames_lost_no_buffer;
      return;
    }
    const std::uint32_t index = queued.front();
    queued.erase(queued.begin());
    std::vector<std::uint8_t>& b = buffers[index];
    const std::size_t row = pixels.size() / (height ? height : 1);
    for (std::uint32_t r = 0; r < height && (r + 1) * row <= pixels.size(); ++r)
      std::memcpy(b.data() + static_cast<std::size_t>(r) * stride, pixels.data() + r * row, row);
    v4l2_buffer d{};
    d.index = index;
    d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    d.memory = V4L2_MEMORY_MMAP;
    d.sequence = sequence;
    d.flags = flags;
    d.bytesused = static_cast<std::uint32_t>(bytesused ? bytesused : frame_bytes());
    d.timestamp.tv_sec = stamp_ns / 1000000000;
    d.timestamp.tv_usec = (stamp_ns % 1000000000) / 1000;
    done.push_back(d);
  }

  int ioctl(unsigned long request, void* argument) {
    switch (request) {
      case VIDIOC_QUERYCAP: {
        auto* c = static_cast<v4l2_capability*>(argument);
        *c = v4l2_capability{};
        c->capabilities = capabilities | V4L2_CAP_DEVICE_CAPS;
        c->device_caps = capabilities;
        return 0;
      }
      case VIDIOC_S_FMT: {
        auto* f = static_cast<v4l2_format*>(argument);
        if (f->type != buffer_type()) return -EINVAL;
        const bool mp = f->type == V4L2_BUF_TYPE_VIDEO_CAPTURE_MPLANE;
        width = give_width ? give_width : (mp ? f->fmt.pix_mp.width : f->fmt.pix.width);
        height = give_height ? give_height : (mp ? f->fmt.pix_mp.height : f->fmt.pix.height);
        pixel_format = give_pixel_format
                           ? give_pixel_format
                           : (mp ? f->fmt.pix_mp.pixelformat : f->fmt.pix.pixelformat);
        const std::uint32_t bpp = pixel_format == V4L2_PIX_FMT_Z16 ? 2 : 1;
        stride = width * bpp + extra_stride_bytes;
        if (mp) {
          f->fmt.pix_mp.width = width;
          f->fmt.pix_mp.height = height;
          f->fmt.pix_mp.pixelformat = pixel_format;
          f->fmt.pix_mp.num_planes = 1;
          f->fmt.pix_mp.plane_fmt[0].bytesperline = stride;
          f->fmt.pix_mp.plane_fmt[0].sizeimage = stride * height;
          return 0;
        }
        f->fmt.pix.width = width;
        f->fmt.pix.height = height;
        f->fmt.pix.pixelformat = pixel_format;
        f->fmt.pix.bytesperline = stride;
        f->fmt.pix.sizeimage = stride * height;
        return 0;
      }
      case VIDIOC_REQBUFS: {
        auto* r = static_cast<v4l2_requestbuffers*>(argument);
        if (r->memory != V4L2_MEMORY_MMAP || r->type != buffer_type()) return -EINVAL;
        r->count = r->count < max_buffers ? r->count : max_buffers;
        buffers.assign(r->count, std::vector<std::uint8_t>(frame_bytes(), 0));
        queued.clear();
        done.clear();
        queued.reserve(64);
        done.reserve(64);
        return 0;
      }
      case VIDIOC_QUERYBUF: {
        auto* b = static_cast<v4l2_buffer*>(argument);
        if (b->index >= buffers.size() || b->type != buffer_type()) return -EINVAL;
        if (multiplanar()) {
          if (b->length < 1 || !b->m.planes) return -EINVAL;
          b->m.planes[0].length = static_cast<std::uint32_t>(buffers[b->index].size());
          b->m.planes[0].m.mem_offset = b->index * 4096u;
          return 0;
        }
        b->length = static_cast<std::uint32_t>(buffers[b->index].size());
        b->m.offset = b->index * 4096u;
        return 0;
      }
      case VIDIOC_QBUF: {
        auto* b = static_cast<v4l2_buffer*>(argument);
        if (b->index >= buffers.size()) return -EINVAL;
        for (const std::uint32_t q : queued)
          if (q == b->index) return -EINVAL;  // queued twice: a driver bug the fake catches
        queued.push_back(b->index);
        return 0;
      }
      case VIDIOC_DQBUF: {
        auto* b = static_cast<v4l2_buffer*>(argument);
        if (!streaming || b->type != buffer_type()) return -EINVAL;
        if (done.empty()) return -EAGAIN;
        v4l2_plane* planes = b->m.planes;
        *b = done.front();
        done.erase(done.begin());
        if (multiplanar()) {
          if (!planes) return -EINVAL;
          planes[0].bytesused = b->bytesused;
          b->bytesused = 0;
          b->m.planes = planes;
          b->length = 1;
        }
        return 0;
      }
      case VIDIOC_STREAMON:
        streaming = true;
        return 0;
      case VIDIOC_STREAMOFF:
        streaming = false;
        return 0;
      default:
        return -ENOTTY;
    }
  }
};

class FakeKernel final : public qcs605::Kernel {
 public:
  explicit FakeKernel(std::string sysfs_root = "/sys") : real_(std::move(sysfs_root)) {}

  // Serves `path` as a fake V4L2 node.
  FakeV4l2Device& add_v4l2(const std::string& path) {
    devices_[path] = std::make_unique<FakeV4l2Device>();
    return *devices_[path];
  }
  FakeV4l2Device* device(const std::string& path) {
    auto it = devices_.find(path);
    return it == devices_.end() ? nullptr : it->second.get();
  }

  std::vector<std::string> sysfs_writes;  // "path=value", in order
  std::vector<int> nanosleep_results;     // returned in turn by clock_nanosleep, then 0
  std::vector<timespec> nanosleep_deadlines;
  int mlockall_result = 0, setscheduler_result = 0, setaffinity_result = 0;
  int online_cpus = 8;
  int mlockall_calls = 0, setscheduler_calls = 0, setaffinity_calls = 0;
  int sched_policy = -1, sched_priority = -1;
  cpu_set_t affinity{};
  std::int64_t fake_now_ns = -1;  // >= 0: clock_gettime returns it (and sleeps advance it)
  // When set, the clock is someone else's (a simulator's): clock_gettime asks now_source and
  // clock_nanosleep calls sleep_to with the deadline.
  std::function<std::int64_t()> now_source;
  std::function<void(std::int64_t)> sleep_to;

  int open(const char* path, int flags) override {
    auto it = devices_.find(path);
    if (it == devices_.end()) return real_.open(path, flags);
    const int fd = next_fake_fd_++;
    open_fakes_[fd] = it->second.get();
    return fd;
  }
  int close(int fd) override {
    if (open_fakes_.erase(fd)) return 0;
    return real_.close(fd);
  }
  long read(int fd, void* b, std::size_t n) override { return real_.read(fd, b, n); }
  long write(int fd, const void* b, std::size_t n) override { return real_.write(fd, b, n); }
  int ioctl(int fd, unsigned long request, void* argument) override {
    auto it = open_fakes_.find(fd);
    if (it == open_fakes_.end()) return real_.ioctl(fd, request, argument);
    return it->second->ioctl(request, argument);
  }
  int poll(pollfd* fds, nfds_t count, int timeout_ms) override {
    return real_.poll(fds, count, timeout_ms);
  }
  void* mmap(std::size_t length, int protection, int flags, int fd, off_t offset,
             int& error) override {
    auto it = open_fakes_.find(fd);
    if (it == open_fakes_.end()) return real_.mmap(length, protection, flags, fd, offset, error);
    const std::size_t index = static_cast<std::size_t>(offset) / 4096u;
    if (index >= it->second->buffers.size() || length > it->second->buffers[index].size()) {
      error = EINVAL;
      return nullptr;
    }
    error = 0;
    return it->second->buffers[index].data();
  }
  int munmap(void* address, std::size_t length) override {
    for (auto& d : devices_)
      for (auto& b : d.second->buffers)
        if (b.data() == address) {
          ++d.second->unmapped;
          return 0;
        }
    return real_.munmap(address, length);
  }
  int tcgetattr(int fd, termios& t) override { return real_.tcgetattr(fd, t); }
  int tcsetattr(int fd, const termios& t) override { return real_.tcsetattr(fd, t); }
  Status read_sysfs(const std::string& p, std::string& text) override {
    return real_.read_sysfs(p, text);
  }
  Status write_sysfs(const std::string& p, const std::string& text) override {
    sysfs_writes.push_back(p + "=" + text);
    return real_.write_sysfs(p, text);
  }
  Status list_sysfs(const std::string& p, std::vector<std::string>& names) override {
    return real_.list_sysfs(p, names);
  }
  std::string sysfs_root() const override { return real_.sysfs_root(); }
  int clock_gettime(clockid_t clock, timespec& now) override {
    if (now_source) {
      const std::int64_t t = now_source();
      now.tv_sec = t / 1000000000;
      now.tv_nsec = t % 1000000000;
      return 0;
    }
    if (fake_now_ns < 0) return real_.clock_gettime(clock, now);
    now.tv_sec = fake_now_ns / 1000000000;
    now.tv_nsec = fake_now_ns % 1000000000;
    return 0;
  }
  int clock_nanosleep(clockid_t, int, const timespec& deadline) override {
    if (!sleep_to) nanosleep_deadlines.push_back(deadline);
    if (!nanosleep_results.empty()) {
      const int r = nanosleep_results.front();
      nanosleep_results.erase(nanosleep_results.begin());
      if (r != 0) return r;
    }
    if (sleep_to)
      sleep_to(static_cast<std::int64_t>(deadline.tv_sec) * 1000000000 + deadline.tv_nsec);
    if (fake_now_ns >= 0)
      fake_now_ns = static_cast<std::int64_t>(deadline.tv_sec) * 1000000000 + deadline.tv_nsec;
    return 0;
  }
  int mlockall(int) override {
    ++mlockall_calls;
    return mlockall_result;
  }
  int sched_setscheduler(pid_t, int policy, const sched_param& p) override {
    ++setscheduler_calls;
    if (setscheduler_result == 0) {
      sched_policy = policy;
      sched_priority = p.sched_priority;
    }
    return setscheduler_result;
  }
  int sched_setaffinity(pid_t, const cpu_set_t& cpus) override {
    ++setaffinity_calls;
    if (setaffinity_result == 0) affinity = cpus;
    return setaffinity_result;
  }
  int online_cpu_count() override { return online_cpus; }

 private:
  qcs605::LinuxKernel real_;
  std::map<std::string, std::unique_ptr<FakeV4l2Device>> devices_;
  std::map<int, FakeV4l2Device*> open_fakes_;
  int next_fake_fd_ = 100000;
};

// A fresh folder under $TMPDIR (or /tmp), removed by the destructor.
class TemporaryFolder {
 public:
  TemporaryFolder() {
    const char* base = std::getenv("TMPDIR");
    std::string pattern = std::string(base && *base ? base : "/tmp") + "/sae-qcs605-XXXXXX";
    std::vector<char> buffer(pattern.begin(), pattern.end());
    buffer.push_back('\0');
    path_ = ::mkdtemp(buffer.data()) ? buffer.data() : "";
  }
  ~TemporaryFolder() {
    std::error_code ignored;
    if (!path_.empty()) std::filesystem::remove_all(path_, ignored);
  }
  const std::string& path() const { return path_; }
  // Writes `text` to path()/relative, making the folders on the way.
  void write(const std::string& relative, const std::string& text) const {
    const std::string full = path_ + "/" + relative;
    std::error_code ignored;
    std::filesystem::create_directories(std::filesystem::path(full).parent_path(), ignored);
    FILE* f = std::fopen(full.c_str(), "w");
    if (f) {
      std::fputs(text.c_str(), f);
      std::fclose(f);
    }
  }
  std::string read(const std::string& relative) const {
    std::string text;
    FILE* f = std::fopen((path_ + "/" + relative).c_str(), "r");
    if (!f) return "<missing>";
    char chunk[256];
    std::size_t n;
    while ((n = std::fread(chunk, 1, sizeof chunk, f)) > 0) text.append(chunk, n);
    std::fclose(f);
    return text;
  }

 private:
  std::string path_;
};

}  // namespace sae::test
