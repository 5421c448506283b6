#include "platform/qcs605/v4l2_capture.hpp"

#include <fcntl.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>

namespace sae::qcs605 {

std::string fourcc_text(std::uint32_t fourcc) {
  std::string text(4, ' ');
  for (int i = 0; i < 4; ++i) {
    const char c = static_cast<char>((fourcc >> (8 * i)) & 0xff);
    text[static_cast<std::size_t>(i)] = (c >= 32 && c < 127) ? c : '?';
  }
  return text;
}

int bytes_per_pixel(std::uint32_t fourcc) {
  if (fourcc == V4L2_PIX_FMT_GREY) return 1;
  if (fourcc == V4L2_PIX_FMT_Z16) return 2;
  return 0;
}

Status V4l2CaptureOptions::validate() const {
  ValidationReport r("v4l2 capture " + device);
  r.require(!device.empty(), "device path is empty");
  r.require_range("width_px", width_px, 1, 8192, "px");
  r.require_range("height_px", height_px, 1, 8192, "px");
  r.require(bytes_per_pixel(pixel_format) > 0,
            "pixel format '" + fourcc_text(pixel_format) + "' is not read (GREY or Z16)");
  r.require_range("buffers", buffers, 2, V4l2Capture::kMaxBuffers, "buffers");
  r.require_range("min_buffers", min_buffers, 2, buffers, "buffers");
  return r.status();
}

V4l2Capture::~V4l2Capture() { close(); }

Status V4l2Capture::fail(const std::string& what) {
  close();
  return Status::error(options_.device + ": " + what);
}

Status V4l2Capture::open(const V4l2CaptureOptions& options) {
  close();
  options_ = options;
  Status s = options.validate();
  if (!s) return s;
  fd_ = kernel_.open(options.device.c_str(), O_RDWR | O_NONBLOCK);
  if (fd_ < 0) {
    const int error = fd_;
    fd_ = -1;
    return Status::error(options.device + ": cannot open: " + errno_text(error));
  }

  v4l2_capability capability{};
  int r = kernel_.ioctl(fd_, VIDIOC_QUERYCAP, &capability);
  if (r < 0) return fail("not a V4L2 device (VIDIOC_QUERYCAP: " + errno_text(r) + ")");
  const std::uint32_t caps = (capability.capabilities & V4L2_CAP_DEVICE_CAPS)
                                 ? capability.device_caps
                                 : capability.capabilities;
  // Qualcomm's camss and many MIPI receivers expose only the multi-planar API; the formats read
  // here have one plane, so both APIs give the same frames.
  multiplanar_ = !(caps & V4L2_CAP_VIDEO_CAPTURE) && (caps & V4L2_CAP_VIDEO_CAPTURE_MPLANE);
  if (!(caps & V4L2_CAP_VIDEO_CAPTURE) && !multiplanar_) return fail("not a video capture node");
  if (!(caps & V4L2_CAP_STREAMING)) return fail("does not support streaming I/O");
  buffer_type_ = multiplanar_ ? V4L2_BUF_TYPE_VIDEO_CAPTURE_MPLANE : V4L2_BUF_TYPE_VIDEO_CAPTURE;

  v4l2_format format{};
  format.type = buffer_type_;
  std::uint32_t width = 0, height = 0, pixel_format = 0, bytes_per_line = 0;
  if (multiplanar_) {
    format.fmt.pix_mp.width = static_cast<std::uint32_t>(options.width_px);
    format.fmt.pix_mp.height = static_cast<std::uint32_t>(options.height_px);
    format.fmt.pix_mp.pixelformat = options.pixel_format;
    format.fmt.pix_mp.field = V4L2_FIELD_NONE;
    format.fmt.pix_mp.num_planes = 1;
  } else {
    format.fmt.pix.width = static_cast<std::uint32_t>(options.width_px);
    format.fmt.pix.height = static_cast<std::uint32_t>(options.height_px);
    format.fmt.pix.pixelformat = options.pixel_format;
    format.fmt.pix.field = V4L2_FIELD_NONE;
  }
  r = kernel_.ioctl(fd_, VIDIOC_S_FMT, &format);
  if (r < 0) return fail("VIDIOC_S_FMT refused: " + errno_text(r));
  if (multiplanar_) {
    if (format.fmt.pix_mp.num_planes != 1)
      return fail("the driver gave " + std::to_string(format.fmt.pix_mp.num_planes) +
                  " planes, one is read");
    width = format.fmt.pix_mp.width;
    height = format.fmt.pix_mp.height;
    pixel_format = format.fmt.pix_mp.pixelformat;
    bytes_per_line = format.fmt.pix_mp.plane_fmt[0].bytesperline;
  } else {
    width = format.fmt.pix.width;
    height = format.fmt.pix.height;
    pixel_format = format.fmt.pix.pixelformat;
    bytes_per_line = format.fmt.pix.bytesperline;
  }
  // The driver may adjust what it was asked for; the board file describes what the engine's
  // calibration was made for, so anything else is refused rather than silently rescaled.
  if (pixel_format != options.pixel_format ||
      width != static_cast<std::uint32_t>(options.width_px) ||
      height != static_cast<std::uint32_t>(options.height_px))
    return fail("asked for " + std::to_string(options.width_px) + "x" +
                std::to_string(options.height_px) + " " + fourcc_text(options.pixel_format) +
                ", the driver gave " + std::to_string(width) + "x" + std::to_string(height) + " " +
                fourcc_text(pixel_format));
  const std::size_t row_bytes =
      static_cast<std::size_t>(options.width_px) * bytes_per_pixel(options.pixel_format);
  stride_bytes_ = bytes_per_line != 0 ? bytes_per_line : row_bytes;
  if (stride_bytes_ < row_bytes)
    return fail("bytesperline " + std::to_string(stride_bytes_) + " is less than a row (" +
                std::to_string(row_bytes) + " bytes)");
  frame_bytes_ = stride_bytes_ * static_cast<std::size_t>(options.height_px - 1) + row_bytes;

  v4l2_requestbuffers request{};
  request.count = options.buffers;
  request.type = buffer_type_;
  request.memory = V4L2_MEMORY_MMAP;
  r = kernel_.ioctl(fd_, VIDIOC_REQBUFS, &request);
  if (r < 0) return fail("VIDIOC_REQBUFS (mmap) refused: " + errno_text(r));
  if (request.count < options.min_buffers || request.count > kMaxBuffers)
    return fail("asked for " + std::to_string(options.buffers) + " buffers, the driver granted " +
                std::to_string(request.count) + " (need " + std::to_string(options.min_buffers) +
                " to " + std::to_string(kMaxBuffers) + ")");
  buffer_count_ = request.count;

  for (std::uint32_t i = 0; i < buffer_count_; ++i) {
    v4l2_buffer buffer{};
    v4l2_plane plane{};
    prepare(buffer, plane, i);
    r = kernel_.ioctl(fd_, VIDIOC_QUERYBUF, &buffer);
    if (r < 0) return fail("VIDIOC_QUERYBUF " + std::to_string(i) + ": " + errno_text(r));
    const std::size_t length = multiplanar_ ? plane.length : buffer.length;
    const std::uint32_t offset = multiplanar_ ? plane.m.mem_offset : buffer.m.offset;
    if (length < frame_bytes_)
      return fail("buffer " + std::to_string(i) + " holds " + std::to_string(length) +
                  " bytes, a frame needs " + std::to_string(frame_bytes_));
    int error = 0;
    void* address = kernel_.mmap(length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_,
                                 static_cast<off_t>(offset), error);
    if (!address) return fail("mmap of buffer " + std::to_string(i) + ": " + errno_text(error));
    mappings_[i] = {address, length};
    if (!queue(i)) return fail("VIDIOC_QBUF " + std::to_string(i) + " refused");
  }
  int type = static_cast<int>(buffer_type_);
  r = kernel_.ioctl(fd_, VIDIOC_STREAMON, &type);
  if (r < 0) return fail("VIDIOC_STREAMON: " + errno_text(r));
  streaming_ = true;
  return Status::ok();
}

void V4l2Capture::close() {
  if (fd_ < 0) return;
  if (streaming_) {
    int type = static_cast<int>(buffer_type_);
    kernel_.ioctl(fd_, VIDIOC_STREAMOFF, &type);
    streaming_ = false;
  }
  for (Mapping& m : mappings_) {
    if (m.address) kernel_.munmap(m.address, m.length);
    m = Mapping{};
  }
  if (buffer_count_ > 0) {
    v4l2_requestbuffers release{};
    release.type = buffer_type_;
    release.memory = V4L2_MEMORY_MMAP;
    kernel_.ioctl(fd_, VIDIOC_REQBUFS, &release);
  }
  kernel_.close(fd_);
  fd_ = -1;
  buffer_count_ = 0;
  held_ = -1;
  pending_ = Pending{};
  fault_pending_ = false;
  have_sequence_ = have_stamp_ = false;
}

void V4l2Capture::prepare(v4l2_buffer& buffer, v4l2_plane& plane, std::uint32_t index) const {
  buffer = v4l2_buffer{};
  buffer.type = buffer_type_;
  buffer.memory = V4L2_MEMORY_MMAP;
  buffer.index = index;
  if (multiplanar_) {
    plane = v4l2_plane{};
    buffer.m.planes = &plane;
    buffer.length = 1;
  }
}

bool V4l2Capture::queue(std::uint32_t index) {
  v4l2_buffer buffer{};
  v4l2_plane plane{};
  prepare(buffer, plane, index);
  if (kernel_.ioctl(fd_, VIDIOC_QBUF, &buffer) < 0) {
    ++counters_.io_errors;
    return false;
  }
  return true;
}

void V4l2Capture::drain() {
  if (fd_ < 0) return;
  if (held_ >= 0) {
    queue(static_cast<std::uint32_t>(held_));
    held_ = -1;
  }
  bool failed = false;
  for (;;) {
    v4l2_buffer buffer{};
    v4l2_plane plane{};
    prepare(buffer, plane, 0);
    const int r = kernel_.ioctl(fd_, VIDIOC_DQBUF, &buffer);
    if (r == -EAGAIN) break;
    if (r < 0 || buffer.index >= buffer_count_) {
      ++counters_.io_errors;
      failed = true;
      break;
    }
    ++counters_.frames;
    // Sequence numbers count every frame the sensor produced, so a gap is frames the driver
    // dropped (unsigned subtraction survives the 32-bit wrap).
    if (have_sequence_ && buffer.sequence != last_sequence_ + 1u)
      counters_.dropped += buffer.sequence - last_sequence_ - 1u;
    last_sequence_ = buffer.sequence;
    have_sequence_ = true;

    bool usable = true;
    hal::TimeNs stamp_ns = 0;
    if (buffer.flags & V4L2_BUF_FLAG_ERROR) {
      ++counters_.error_frames;
      usable = false;
    } else if ((buffer.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) != V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC) {
      ++counters_.clock_faults;
      failed = true;
      usable = false;
    } else if ((multiplanar_ ? plane.bytesused : buffer.bytesused) < frame_bytes_) {
      ++counters_.short_frames;
      usable = false;
    }
    if (usable) {
      stamp_ns = static_cast<hal::TimeNs>(buffer.timestamp.tv_sec) * hal::kNsPerSecond +
                 static_cast<hal::TimeNs>(buffer.timestamp.tv_usec) * 1000;
      if (have_stamp_ && stamp_ns <= last_stamp_ns_) {
        ++counters_.clock_faults;
        failed = true;
        usable = false;
      } else {
        last_stamp_ns_ = stamp_ns;
        have_stamp_ = true;
      }
    }
    if (!usable) {
      queue(buffer.index);
      continue;
    }
    if (pending_.valid) {
      queue(pending_.index);
      ++counters_.skipped_for_newer;
    }
    pending_ = {true, buffer.index, buffer.sequence,
                multiplanar_ ? plane.bytesused : buffer.bytesused, stamp_ns};
  }
  if (failed) {
    // A stream stamped by another clock or out of order cannot be placed on the engine's time
    // line, and a failing queue cannot be trusted: no frame taken before the failure is handed
    // out, and the next latest() reports the fault.
    if (pending_.valid) queue(pending_.index);
    pending_ = Pending{};
    fault_pending_ = true;
  }
}

hal::ReadResult V4l2Capture::latest(FrameView& frame) {
  if (fd_ < 0) return hal::ReadResult::fault;
  drain();
  if (fault_pending_) {
    fault_pending_ = false;
    return hal::ReadResult::fault;
  }
  if (!pending_.valid) return hal::ReadResult::no_new_data;
  held_ = static_cast<int>(pending_.index);
  frame.data = static_cast<const std::uint8_t*>(mappings_[pending_.index].address);
  frame.bytes = pending_.bytes;
  frame.width_px = options_.width_px;
  frame.height_px = options_.height_px;
  frame.stride_bytes = stride_bytes_;
  frame.stamp_ns = pending_.stamp_ns;
  frame.sequence = pending_.sequence;
  pending_ = Pending{};
  ++counters_.delivered;
  return hal::ReadResult::new_data;
}

}  // namespace sae::qcs605
