#pragma once
// V4L2 streaming capture from one capture node (single-planar, or multi-planar with one plane as
// Qualcomm's camss exposes): memory-mapped buffers, the newest frame kept on each read or drain
// (DQBUF until EAGAIN, every older one handed straight back), drops counted from sequence gaps,
// frames the driver flags as corrupted skipped, and CLOCK_MONOTONIC timestamps required (the
// engine's clock; a stream stamped otherwise is refused).
#include <linux/videodev2.h>

#include <array>
#include <cstdint>
#include <string>

#include "hal/support/status.hpp"
#include "platform/qcs605/frame_source.hpp"
#include "platform/qcs605/kernel_node.hpp"

namespace sae::qcs605 {

struct V4l2CaptureOptions {
  std::string device;  // e.g. /dev/video2
  int width_px = 0;
  int height_px = 0;
  std::uint32_t pixel_format = V4L2_PIX_FMT_GREY;  // fourcc: GREY (8-bit) or Z16 (16-bit depth)
  std::uint32_t buffers = 4;                       // asked of the driver
  std::uint32_t min_buffers = 2;  // fewer granted refuses the start (one is always held)

  Status validate() const;
};

// "GREY", "Z16 " for a fourcc.
std::string fourcc_text(std::uint32_t fourcc);
int bytes_per_pixel(std::uint32_t fourcc);  // 0 for a format this backend does not read

class V4l2Capture final : public FrameSource, KernelNode {
 public:
  static constexpr std::uint32_t kMaxBuffers = 16;

  using KernelNode::KernelNode;
  ~V4l2Capture() override;

  // Opens the node, checks it streams video capture, sets and checks the format, maps the
  // buffers, queues them and starts streaming. Errors name the device and what it answered.
  Status open(const V4l2CaptureOptions& options);
  void close();
  bool is_open() const { return fd_ >= 0; }

  hal::ReadResult latest(FrameView& frame) override;
  void drain() override;
  const FrameSourceCounters& counters() const override { return counters_; }

  std::uint32_t buffers_granted() const { return buffer_count_; }
  std::size_t stride_bytes() const { return stride_bytes_; }
  std::size_t frame_bytes() const { return frame_bytes_; }

 private:
  struct Mapping {
    void* address = nullptr;
    std::size_t length = 0;
  };
  Status fail(const std::string& what);
  // A buffer description for `index` of this node's type (with its one plane when multi-planar).
  void prepare(v4l2_buffer& buffer, v4l2_plane& plane, std::uint32_t index) const;
  bool queue(std::uint32_t index);

  V4l2CaptureOptions options_;
  bool multiplanar_ = false;
  std::uint32_t buffer_type_ = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  bool streaming_ = false;
  std::array<Mapping, kMaxBuffers> mappings_{};
  std::uint32_t buffer_count_ = 0;
  std::size_t stride_bytes_ = 0;
  std::size_t frame_bytes_ = 0;
  int held_ = -1;  // the buffer handed out by the last latest(), given back on the next call
  // The newest frame dequeued and not yet handed out (its buffer is held, not queued).
  struct Pending {
    bool valid = false;
    std::uint32_t index = 0, sequence = 0, bytes = 0;
    hal::TimeNs stamp_ns = 0;
  } pending_;
  bool fault_pending_ = false;  // a drain() failed; the next latest() answers fault
  bool have_sequence_ = false;
  std::uint32_t last_sequence_ = 0;
  hal::TimeNs last_stamp_ns_ = 0;
  bool have_stamp_ = false;
  FrameSourceCounters counters_;
};

}  // namespace sae::qcs605
