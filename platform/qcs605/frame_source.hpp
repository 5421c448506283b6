#pragma once
// A source of camera frames, whatever delivers them: a V4L2 capture node (v4l2_capture.hpp) or,
// on boards whose MIPI cameras sit behind Qualcomm's own camera stack, a source written against
// that stack. The depth and stereo drivers see only this interface.
#include <cstddef>
#include <cstdint>

#include "hal/clock.hpp"
#include "hal/device.hpp"

namespace sae::qcs605 {

// A view of one frame inside the source's own buffer, valid until the next latest() or drain().
struct FrameView {
  const std::uint8_t* data = nullptr;
  std::size_t bytes = 0;  // bytes of image data delivered
  int width_px = 0;
  int height_px = 0;
  std::size_t stride_bytes = 0;  // bytes from one row to the next
  hal::TimeNs stamp_ns = 0;      // CLOCK_MONOTONIC, start of exposure or of the frame
  std::uint32_t sequence = 0;
};

struct FrameSourceCounters {
  std::uint64_t frames = 0;             // frames dequeued, newest or not
  std::uint64_t delivered = 0;          // frames handed out by latest()
  std::uint64_t skipped_for_newer = 0;  // dequeued but replaced by a newer one in the same call
  std::uint64_t dropped = 0;            // missing sequence numbers (frames the driver dropped)
  std::uint64_t error_frames = 0;       // frames the driver flagged as corrupted
  std::uint64_t short_frames = 0;       // fewer bytes than the format's frame size
  std::uint64_t clock_faults = 0;       // non-monotonic clock, or a stamp not after the last
  std::uint64_t io_errors = 0;          // failed dequeue / queue calls
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // Takes every frame that has arrived and keeps the newest: new_data with `frame` set,
  // no_new_data when none arrived, fault when the source failed or its newest frame is unusable.
  virtual hal::ReadResult latest(FrameView& frame) = 0;
  // Takes every frame that has arrived and keeps only the newest for the next latest(), without
  // handing anything out. A V4L2 driver with no buffer queued drops the frames that arrive, so a
  // source read only now and then (the stereo pair, on keyframes) would otherwise fill its
  // buffers with the frames just after the last read and deliver those, seconds old, on the
  // next: the backend drains every source between ticks (Qcs605Backend::before_sleep).
  virtual void drain() = 0;
  virtual const FrameSourceCounters& counters() const = 0;
};

}  // namespace sae::qcs605
