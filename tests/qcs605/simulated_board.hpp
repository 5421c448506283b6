#pragma once
// The simulator behind the QCS605 backend's fake devices, for the end-to-end tests: each time the
// backend's clock sleeps, the simulator advances to the deadline and what its sensors produced is
// published the way the real devices would: depth as Z16 millimetre frames and the stereo pair as
// two GREY frames on fake V4L2 nodes, IMU scans (little-endian 16-bit, scaled) into the IIO FIFO of
// a sysfs tree, wheel odometry, bumper and heartbeat from a fake motor MCU on a pty, which also
// executes the host's velocity commands (newest sequence, time to live) on the simulated base.
#include <fcntl.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "platform/qcs605/board.hpp"
#include "platform/qcs605/mcu_protocol.hpp"
#include "platform/sim/sim_backend.hpp"
#include "tests/qcs605/board_devices.hpp"
#include "tests/qcs605/fake_kernel.hpp"

namespace sae::test {

class SimulatedBoard {
 public:
  static constexpr double kGyroScale = 0.0001;  // rad/s per count
  static constexpr double kAccelScale = 0.001;  // m/s2 per count
  static constexpr double kMetresPerTick = 0.00001;
  static constexpr std::int64_t kMcuBootedBeforeUs = 4'000'000'000;  // wraps 2^32 in ~5 min

  explicit SimulatedBoard(sim::SimBackend& sim)
      : kernel(folder.path() + "/sys"), mcu_(mcu_line_.master), sim_(sim) {
    hal::Hal devices = sim_.hal();
    write_six_axis_imu(folder, "bmi160", "0.0001", "0.001");
    fifo_ = FakeIioDevice(folder, "iio:device0").fifo_path();
    depth_node_ = &kernel.add_v4l2("/sim/depth");
    left_node_ = &kernel.add_v4l2("/sim/left");
    right_node_ = &kernel.add_v4l2("/sim/right");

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
    board.base.device = mcu_line_.slave;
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
  }

  TemporaryFolder folder;
  FakeKernel kernel;
  qcs605::BoardConfig board;
  std::uint64_t commands_executed = 0;

 private:
  void advance_to(std::int64_t deadline_ns) {
    hal::Hal devices = sim_.hal();
    mcu_.receive(sim_.now_ns(), [this](const qcs605::mcu::VelocityCommandMessage& m) {
      ++commands_executed;
      sim_.hal().drive.command({m.linear_mm_s / 1000.0, m.angular_mrad_s / 1000.0});
    });
    // The MCU's time to live: no newer command within it stops the wheels.
    if (mcu_.time_to_live_expired(sim_.now_ns())) devices.drive.command({0.0, 0.0});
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
    if (devices.drive.read_odometry(odometry) == hal::ReadResult::new_data) {
      const auto left =
          static_cast<std::int32_t>(std::lround(odometry.left_wheel_m / kMetresPerTick));
      const auto right =
          static_cast<std::int32_t>(std::lround(odometry.right_wheel_m / kMetresPerTick));
      // The MCU's clock: microseconds since it booted, kMcuBootedBeforeUs before the simulation.
      const auto mcu_time_us =
          static_cast<std::uint32_t>(odometry.stamp_ns / 1000 + kMcuBootedBeforeUs);
      mcu_.send_odometry(mcu_time_us, left, right);
    }
    mcu_.send_status(devices.drive.bumper().pressed ? qcs605::mcu::kBumperPressed : 0);
  }

  void publish_imu(hal::Imu& imu) {
    if (imu_writer_ < 0) imu_writer_ = ::open(fifo_.c_str(), O_WRONLY | O_NONBLOCK);
    hal::ImuSample samples[64];
    std::size_t n;
    while ((n = imu.read(samples, 64)) > 0) {
      if (imu_writer_ < 0) continue;  // the backend has not opened the IMU yet
      scans_.clear();
      for (std::size_t k = 0; k < n; ++k) {
        std::int16_t counts[6];
        for (int axis = 0; axis < 6; ++axis) {
          const double v = axis < 3 ? samples[k].gyro_rad_s[axis] / kGyroScale
                                    : samples[k].accel_m_s2[axis - 3] / kAccelScale;
          counts[axis] =
              static_cast<std::int16_t>(std::lround(std::fmax(-32768.0, std::fmin(32767.0, v))));
        }
        std::uint8_t scan[kSixAxisScanBytes];
        encode_six_axis_scan(counts, samples[k].stamp_ns, scan);
        scans_.insert(scans_.end(), scan, scan + kSixAxisScanBytes);
      }
      if (::write(imu_writer_, scans_.data(), scans_.size()) != static_cast<ssize_t>(scans_.size()))
        ++imu_write_failures;
    }
  }

 public:
  std::uint64_t imu_write_failures = 0;
  std::uint64_t mcu_write_failures() const { return mcu_.write_failures; }

 private:
  PseudoTerminal mcu_line_;
  FakeMcu mcu_;
  sim::SimBackend& sim_;
  std::string fifo_;
  int imu_writer_ = -1;
  FakeV4l2Device* depth_node_ = nullptr;
  FakeV4l2Device* left_node_ = nullptr;
  FakeV4l2Device* right_node_ = nullptr;
  std::uint32_t stereo_sequence_ = 0;
  hal::DepthFrame depth_frame_;
  hal::StereoFrame stereo_frame_;
  std::vector<std::uint8_t> z16_;
  std::vector<std::uint8_t> scans_;
};

}  // namespace sae::test
