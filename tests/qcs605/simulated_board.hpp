#pragma once
// The simulator behind the QCS605 backend's fake devices, for the end-to-end tests: each time the
// backend's clock sleeps, the simulator advances to the deadline and what its sensors produced is
// published the way the real devices would: depth as Z16 millimetre frames and the stereo pair as
// two GREY frames on fake V4L2 nodes, IMU scans (little-endian 16-bit, scaled) into the IIO FIFO of
// a sysfs tree, wheel odometry, bumper and heartbeat from a fake motor MCU on a pty, which also
// executes the host's velocity commands (newest sequence, time to live) on the simulated base.
#include <fcntl.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "platform/qcs605/board.hpp"
#include "platform/qcs605/mcu_protocol.hpp"
#include "platform/sim/sim_backend.hpp"
#include "tests/qcs605/fake_kernel.hpp"

namespace sae::test {

class SimulatedBoard {
 public:
  static constexpr double kGyroScale = 0.0001;  // rad/s per count
  static constexpr double kAccelScale = 0.001;  // m/s2 per count
  static constexpr double kMetresPerTick = 0.00001;
  static constexpr std::int64_t kMcuBootedBeforeUs = 4'000'000'000;  // wraps 2^32 in ~5 min

  explicit SimulatedBoard(sim::SimBackend& sim) : kernel(folder.path() + "/sys"), sim_(sim) {
    hal::Hal devices = sim_.hal();
    const std::string d = "sys/bus/iio/devices/iio:device0";
    folder.write(d + "/name", "bmi160\n");
    folder.write(d + "/buffer/enable", "0\n");
    folder.write(d + "/buffer/length", "2\n");
    folder.write(d + "/current_timestamp_clock", "realtime\n");
    folder.write(d + "/in_anglvel_scale", "0.0001\n");
    folder.write(d + "/in_accel_scale", "0.001\n");
    const char* names[] = {"anglvel_x", "anglvel_y", "anglvel_z", "accel_x",
                           "accel_y",   "accel_z",   "timestamp"};
    for (int i = 0; i < 7; ++i) {
      const std::string e = d + "/scan_elements/in_" + names[i];
      folder.write(e + "_en", "0\n");
      folder.write(e + "_index", std::to_string(i) + "\n");
      folder.write(e + "_type", i < 6 ? "le:s16/16>>0\n" : "le:s64/64>>0\n");
    }
    ::mkdir((folder.path() + "/dev").c_str(), 0755);
    fifo_ = folder.path() + "/dev/iio:device0";
    ::mkfifo(fifo_.c_str(), 0600);
    depth_node_ = &kernel.add_v4l2("/sim/depth");
    left_node_ = &kernel.add_v4l2("/sim/left");
    right_node_ = &kernel.add_v4l2("/sim/right");
    master_ = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK);
    if (master_ >= 0 && grantpt(master_) == 0 && unlockpt(master_) == 0) slave_ = ptsname(master_);

    board.name = "simulated";
    board.sysfs_root = folder.path() + "/sys";
    board.realtime.policy = qcs605::RealtimePolicy::off;
    board.depth.device = "/sim/depth";
    board.depth.info = devices.depth.info();
    board.stereo.left_device = "/sim/left";
    board.stereo.right_device = "/sim/right";
    board.stereo.info = devices.stereo.info();
    board.imu.device_name = "bmi160";
    board.imu.dev_dir = folder.path() + "/dev";
    board.imu.sample_rate_hz = devices.imu.info().sample_rate_hz;
    board.imu.queue_capacity = 1024;
    board.base.device = slave_;
    board.base.baud = 921600;
    board.base.left_wheel_m_per_tick = board.base.right_wheel_m_per_tick = kMetresPerTick;
    board.base.limits = devices.drive.limits();
    board.base_startup_timeout_s = 0.5;

    depth_frame_.allocate(board.depth.info.intrinsics);
    stereo_frame_.allocate(board.stereo.info.intrinsics);
    z16_.assign(depth_frame_.depth_m.size() * 2, 0);
    scans_.reserve(24 * 256);
    kernel.now_source = [this] { return sim_.now_ns(); };
    kernel.sleep_to = [this](std::int64_t deadline_ns) { advance_to(deadline_ns); };
  }
  ~SimulatedBoard() {
    if (imu_writer_ >= 0) ::close(imu_writer_);
    if (master_ >= 0) ::close(master_);
  }

  TemporaryFolder folder;
  FakeKernel kernel;
  qcs605::BoardConfig board;
  std::uint64_t commands_executed = 0;

 private:
  void advance_to(std::int64_t deadline_ns) {
    hal::Hal devices = sim_.hal();
    receive_commands();
    // The MCU's time to live: no newer command within it stops the wheels.
    if (have_command_ &&
        sim_.now_ns() - command_received_ns_ > command_.time_to_live_ms * 1'000'000LL)
      devices.drive.command({0.0, 0.0});
    devices.clock.sleep_until_ns(deadline_ns);

    if (devices.depth.read(depth_frame_) == hal::ReadResult::new_data) {
      for (std::size_t i = 0; i < depth_frame_.depth_m.size(); ++i) {
        const double mm = std::lround(depth_frame_.depth_m[i] * 1000.0);
        const auto counts = static_cast<std::uint16_t>(mm < 0 ? 0 : (mm > 65535 ? 0 : mm));
        z16_[2 * i] = static_cast<std::uint8_t>(counts & 0xFF);
        z16_[2 * i + 1] = static_cast<std::uint8_t>(counts >> 8);
      }
      depth_node_->capture(depth_frame_.sequence, depth_frame_.stamp_ns, z16_);
    }
    if (devices.stereo.read(stereo_frame_) == hal::ReadResult::new_data) {
      // The simulator does not number its stereo frames; a V4L2 driver counts every frame.
      left_node_->capture(stereo_sequence_, stereo_frame_.stamp_ns, stereo_frame_.left);
      right_node_->capture(stereo_sequence_, stereo_frame_.stamp_ns, stereo_frame_.right);
      ++stereo_sequence_;
    }
    publish_imu(devices.imu);
    hal::WheelOdometry odometry;
    std::uint8_t frame[qcs605::mcu::kMaxFrameBytes];
    if (devices.drive.read_odometry(odometry) == hal::ReadResult::new_data) {
      const auto left =
          static_cast<std::int32_t>(std::lround(odometry.left_wheel_m / kMetresPerTick));
      const auto right =
          static_cast<std::int32_t>(std::lround(odometry.right_wheel_m / kMetresPerTick));
      // The MCU's clock: microseconds since it booted, kMcuBootedBeforeUs before the simulation.
      const auto mcu_time_us =
          static_cast<std::uint32_t>(odometry.stamp_ns / 1000 + kMcuBootedBeforeUs);
      send(frame, qcs605::mcu::encode_odometry({mcu_time_us, left, right}, frame));
    }
    std::uint8_t flags = devices.drive.bumper().pressed ? qcs605::mcu::kBumperPressed : 0;
    send(frame, qcs605::mcu::encode_status({0, flags, 0, command_.sequence}, frame));
  }

  void receive_commands() {
    std::uint8_t chunk[256];
    for (;;) {
      const ssize_t got = ::read(master_, chunk, sizeof chunk);
      if (got <= 0) break;
      std::size_t offset = 0;
      while (offset < static_cast<std::size_t>(got)) {
        offset += parser_.feed(chunk + offset, static_cast<std::size_t>(got) - offset);
        qcs605::mcu::FrameParser::Frame f;
        while (parser_.next(f)) {
          qcs605::mcu::VelocityCommandMessage m;
          if (f.type != qcs605::mcu::kVelocityCommand ||
              !qcs605::mcu::decode_velocity(f.payload, f.length, m))
            continue;
          if (have_command_ && static_cast<std::int16_t>(m.sequence - command_.sequence) <= 0)
            continue;
          command_ = m;
          have_command_ = true;
          command_received_ns_ = sim_.now_ns();
          ++commands_executed;
          sim_.hal().drive.command({m.linear_mm_s / 1000.0, m.angular_mrad_s / 1000.0});
        }
      }
    }
  }

  void publish_imu(hal::Imu& imu) {
    if (imu_writer_ < 0) imu_writer_ = ::open(fifo_.c_str(), O_WRONLY | O_NONBLOCK);
    hal::ImuSample samples[64];
    std::size_t n;
    while ((n = imu.read(samples, 64)) > 0) {
      if (imu_writer_ < 0) continue;  // the backend has not opened the IMU yet
      scans_.clear();
      for (std::size_t k = 0; k < n; ++k) {
        std::uint8_t scan[24] = {};
        for (int axis = 0; axis < 6; ++axis) {
          const double v = axis < 3 ? samples[k].gyro_rad_s[axis] / kGyroScale
                                    : samples[k].accel_m_s2[axis - 3] / kAccelScale;
          const auto counts =
              static_cast<std::int16_t>(std::lround(std::fmax(-32768.0, std::fmin(32767.0, v))));
          scan[2 * axis] = static_cast<std::uint8_t>(static_cast<std::uint16_t>(counts) & 0xFF);
          scan[2 * axis + 1] = static_cast<std::uint8_t>(static_cast<std::uint16_t>(counts) >> 8);
        }
        for (int b = 0; b < 8; ++b)
          scan[16 + b] =
              static_cast<std::uint8_t>(static_cast<std::uint64_t>(samples[k].stamp_ns) >> (8 * b));
        scans_.insert(scans_.end(), scan, scan + 24);
      }
      if (::write(imu_writer_, scans_.data(), scans_.size()) != static_cast<ssize_t>(scans_.size()))
        ++imu_write_failures;
    }
  }

  void send(const std::uint8_t* bytes, std::size_t n) {
    if (::write(master_, bytes, n) != static_cast<ssize_t>(n)) ++mcu_write_failures;
  }

 public:
  std::uint64_t imu_write_failures = 0;
  std::uint64_t mcu_write_failures = 0;

 private:
  sim::SimBackend& sim_;
  std::string fifo_;
  std::string slave_;
  int master_ = -1;
  int imu_writer_ = -1;
  FakeV4l2Device* depth_node_ = nullptr;
  FakeV4l2Device* left_node_ = nullptr;
  FakeV4l2Device* right_node_ = nullptr;
  qcs605::mcu::FrameParser parser_;
  qcs605::mcu::VelocityCommandMessage command_;
  bool have_command_ = false;
  std::int64_t command_received_ns_ = 0;
  std::uint32_t stereo_sequence_ = 0;
  hal::DepthFrame depth_frame_;
  hal::StereoFrame stereo_frame_;
  std::vector<std::uint8_t> z16_;
  std::vector<std::uint8_t> scans_;
};

}  // namespace sae::test
