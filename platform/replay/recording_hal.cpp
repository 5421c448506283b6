#include "platform/replay/recording_hal.hpp"

#include <cerrno>
#include <cstring>

namespace sae::replay {

namespace {

std::uint8_t code(hal::ReadResult r) { return static_cast<std::uint8_t>(r); }

class RecordingClock final : public hal::Clock {
 public:
  RecordingClock(hal::Clock& inner, RecordRing& ring) : inner_(inner), ring_(ring) {}
  hal::TimeNs now_ns() const override {
    ClockNowRecord r{inner_.now_ns()};
    ring_.write(r);
    return r.now_ns;
  }
  void sleep_until_ns(hal::TimeNs deadline_ns) override {
    ClockSleepRecord r{deadline_ns};
    ring_.write(r);
    inner_.sleep_until_ns(deadline_ns);
  }

 private:
  hal::Clock& inner_;
  RecordRing& ring_;
};

// The depth sensor and the stereo camera: a read is recorded with its frame.
template <class Device, class Info, class Frame, class Record>
class RecordingFrameDevice final : public Device {
 public:
  RecordingFrameDevice(Device& inner, RecordRing& ring) : inner_(inner), ring_(ring) {}
  Info info() const override { return inner_.info(); }
  hal::ReadResult read(Frame& frame) override {
    const hal::ReadResult result = inner_.read(frame);
    Record r{code(result), &frame};
    ring_.write(r);
    return result;
  }

 private:
  Device& inner_;
  RecordRing& ring_;
};
using RecordingDepth =
    RecordingFrameDevice<hal::DepthSensor, hal::DepthSensorInfo, hal::DepthFrame, DepthReadRecord>;
using RecordingStereo = RecordingFrameDevice<hal::StereoCamera, hal::StereoCameraInfo,
                                             hal::StereoFrame, StereoReadRecord>;

class RecordingImu final : public hal::Imu {
 public:
  RecordingImu(hal::Imu& inner, RecordRing& ring) : inner_(inner), ring_(ring) {}
  hal::ImuInfo info() const override { return inner_.info(); }
  std::size_t read(hal::ImuSample* out, std::size_t capacity) override {
    const std::size_t n = inner_.read(out, capacity);
    ImuReadRecord r;
    r.capacity = capacity;
    r.count = static_cast<std::uint32_t>(n);
    r.samples = out;
    r.samples_capacity = capacity;
    ring_.write(r);
    return n;
  }

 private:
  hal::Imu& inner_;
  RecordRing& ring_;
};

class RecordingDrive final : public hal::BaseDrive {
 public:
  RecordingDrive(hal::BaseDrive& inner, RecordRing& ring) : inner_(inner), ring_(ring) {}
  hal::BaseLimits limits() const override { return inner_.limits(); }
  void command(const hal::VelocityCommand& command) override {
    CommandRecord r{command};
    ring_.write(r);
    inner_.command(command);
  }
  hal::ReadResult read_odometry(hal::WheelOdometry& odometry) override {
    const hal::ReadResult result = inner_.read_odometry(odometry);
    OdometryReadRecord r{code(result), odometry};
    ring_.write(r);
    return result;
  }
  hal::BumperState bumper() const override {
    const hal::BumperState state = inner_.bumper();
    BumperRecord r{static_cast<std::uint8_t>(state.pressed ? 1 : 0)};
    ring_.write(r);
    return state;
  }

 private:
  hal::BaseDrive& inner_;
  RecordRing& ring_;
};

}  // namespace

struct RecordingHal::Devices {
  Devices(hal::Hal inner, RecordRing& ring)
      : clock(inner.clock, ring),
        depth(inner.depth, ring),
        imu(inner.imu, ring),
        drive(inner.drive, ring),
        stereo(inner.stereo, ring) {}
  RecordingClock clock;
  RecordingDepth depth;
  RecordingImu imu;
  RecordingDrive drive;
  RecordingStereo stereo;
};

Status RecordingOptions::validate(const hal::StereoCameraInfo& stereo,
                                  const hal::DepthSensorInfo& depth) const {
  const std::size_t stereo_bytes =
      2 * static_cast<std::size_t>(std::max(0, stereo.intrinsics.width_px)) *
          static_cast<std::size_t>(std::max(0, stereo.intrinsics.height_px)) +
      256;
  const std::size_t depth_bytes =
      4 * static_cast<std::size_t>(std::max(0, depth.intrinsics.width_px)) *
          static_cast<std::size_t>(std::max(0, depth.intrinsics.height_px)) +
      256;
  // One tick: a depth frame, a stereo pair and the small records, with room to spare.
  const std::size_t tick_bytes = stereo_bytes + depth_bytes + 16384;
  if (ring_bytes < tick_bytes || ring_bytes > (std::size_t{1} << 30))
    return Status::error("recording.ring_bytes = " + std::to_string(ring_bytes) +
                         " cannot hold one tick of these devices (" + std::to_string(tick_bytes) +
                         " bytes) or is above 1 GiB");
  return Status::ok();
}

RecordingHal::RecordingHal(hal::Hal inner) : inner_(inner) {
  devices_ = std::make_unique<Devices>(inner_, ring_);
}

RecordingHal::~RecordingHal() {
  if (file_ != nullptr) std::fclose(file_);
}

Status RecordingHal::reserve(const RecordingOptions& options) {
  const Status s = options.validate(inner_.stereo.info(), inner_.depth.info());
  if (!s) return s;
  return ring_.reserve(options.ring_bytes);
}

hal::Hal RecordingHal::hal() {
  return hal::Hal{devices_->clock, devices_->depth, devices_->imu, devices_->drive,
                  devices_->stereo};
}

Status RecordingHal::open(const std::string& path, LogMetadata metadata) {
  if (ring_.capacity_bytes() == 0) return Status::error("recording: reserve() the ring first");
  path_ = path;
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr)
    return Status::error(path + ": cannot create the log: " + std::strerror(errno));
  // The file's buffer is reserved here, so writes between ticks do not allocate.
  file_buffer_.assign(1u << 16, 0);
  std::setvbuf(file_, file_buffer_.data(), _IOFBF, file_buffer_.size());
  std::uint8_t header[kLogHeaderBytes];
  write_log_header(header);
  if (std::fwrite(header, 1, sizeof header, file_) != sizeof header)
    return Status::error(path + ": cannot write the log header");
  bytes_written_ = sizeof header;
  metadata.devices.depth = inner_.depth.info();
  metadata.devices.stereo = inner_.stereo.info();
  metadata.devices.imu = inner_.imu.info();
  metadata.devices.limits = inner_.drive.limits();
  bool fits = true;
  for_each_record(metadata, [this, &fits](auto& record) { fits = fits && ring_.write(record); });
  if (!fits) return Status::error(path + ": the metadata does not fit the recording ring");
  return end_tick_drain();
}

Status RecordingHal::end_tick(const engine::TickEnd& end) {
  if (file_ == nullptr) return status_;
  TickEndRecord r{end};
  ring_.write(r);
  return end_tick_drain();
}

Status RecordingHal::end_tick_drain() {
  if (!status_) return status_;
  const std::size_t used = ring_.used_bytes();
  status_ = ring_.drain_to(file_);
  if (!status_) return status_ = status_.with_context(path_);
  bytes_written_ += used;
  return status_;
}

Status RecordingHal::close() {
  if (file_ == nullptr) return status_;
  end_tick_drain();
  if (std::fclose(file_) != 0 && status_) status_ = Status::error(path_ + ": cannot close the log");
  file_ = nullptr;
  return status_;
}

}  // namespace sae::replay
