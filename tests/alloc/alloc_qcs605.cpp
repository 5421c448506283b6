// The QCS605 drivers allocate nothing per read once open: V4L2 depth and stereo frames from a
// fake V4L2 kernel, IMU samples from a FIFO, odometry and commands over a pty.
#include <fcntl.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include <catch2/catch.hpp>

#include "engine/allocation_counter.hpp"
#include "platform/qcs605/base_drive.hpp"
#include "platform/qcs605/depth_sensor.hpp"
#include "platform/qcs605/iio_imu.hpp"
#include "platform/qcs605/stereo_camera.hpp"
#include "platform/qcs605/v4l2_capture.hpp"
#include "tests/qcs605/fake_kernel.hpp"

using namespace sae;

TEST_CASE("V4L2 depth and stereo reads allocate nothing") {
  REQUIRE(engine::allocation_counting_enabled());
  test::FakeKernel kernel;
  test::FakeV4l2Device& depth_node = kernel.add_v4l2("/fake/depth");
  test::FakeV4l2Device& left_node = kernel.add_v4l2("/fake/left");
  test::FakeV4l2Device& right_node = kernel.add_v4l2("/fake/right");
  qcs605::V4l2Capture depth_capture(kernel), left(kernel), right(kernel);
  qcs605::V4l2CaptureOptions o;
  o.width_px = 16;
  o.height_px = 8;
  o.device = "/fake/depth";
  o.pixel_format = V4L2_PIX_FMT_Z16;
  REQUIRE(depth_capture.open(o));
  o.pixel_format = V4L2_PIX_FMT_GREY;
  o.device = "/fake/left";
  REQUIRE(left.open(o));
  o.device = "/fake/right";
  REQUIRE(right.open(o));
  hal::DepthSensorInfo depth_info;
  depth_info.intrinsics.width_px = 16;
  depth_info.intrinsics.height_px = 8;
  hal::StereoCameraInfo stereo_info;
  stereo_info.intrinsics.width_px = 16;
  stereo_info.intrinsics.height_px = 8;
  qcs605::Qcs605DepthSensor depth(depth_capture, depth_info, 0.001);
  qcs605::Qcs605StereoCamera stereo(left, right, stereo_info, 5'000'000);
  hal::DepthFrame depth_frame;
  depth_frame.allocate(depth_info.intrinsics);
  hal::StereoFrame stereo_frame;
  stereo_frame.allocate(stereo_info.intrinsics);
  const std::vector<std::uint8_t> depth_pixels(256, 7), grey(128, 9);

  std::uint64_t allocations = 0;
  int delivered = 0;
  for (std::uint32_t i = 0; i < 50; ++i) {
    const std::int64_t t = 1'000'000'000 + 33'000'000 * static_cast<std::int64_t>(i);
    depth_node.capture(i, t, depth_pixels);
    if (i % 7 != 3) left_node.capture(i, t, grey);  // some frames dropped
    right_node.capture(i, t + 1'000'000, grey);
    engine::AllocationScope scope;
    delivered += depth.read(depth_frame) == hal::ReadResult::new_data;
    delivered += stereo.read(stereo_frame) == hal::ReadResult::new_data;
    allocations += scope.allocations();
  }
  CHECK(delivered > 80);
  CHECK(allocations == 0);
}

TEST_CASE("IIO IMU reads and serial base commands and odometry allocate nothing") {
  test::TemporaryFolder folder;
  const std::string d = "sys/bus/iio/devices/iio:device0";
  folder.write(d + "/name", "imu\n");
  folder.write(d + "/buffer/enable", "0\n");
  folder.write(d + "/buffer/length", "2\n");
  folder.write(d + "/current_timestamp_clock", "realtime\n");
  folder.write(d + "/in_anglvel_scale", "0.001\n");
  folder.write(d + "/in_accel_scale", "0.01\n");
  const char* names[] = {"anglvel_x", "anglvel_y", "anglvel_z", "accel_x",
                         "accel_y",   "accel_z",   "timestamp"};
  for (int i = 0; i < 7; ++i) {
    const std::string e = d + "/scan_elements/in_" + names[i];
    folder.write(e + "_en", "0\n");
    folder.write(e + "_index", std::to_string(i) + "\n");
    folder.write(e + "_type", i < 6 ? "le:s16/16>>0\n" : "le:s64/64>>0\n");
  }
  mkdir((folder.path() + "/dev").c_str(), 0755);
  REQUIRE(mkfifo((folder.path() + "/dev/iio:device0").c_str(), 0600) == 0);
  test::FakeKernel kernel(folder.path() + "/sys");
  qcs605::IioImu imu(kernel);
  qcs605::IioImuOptions imu_options;
  imu_options.device_name = "imu";
  imu_options.dev_dir = folder.path() + "/dev";
  REQUIRE(imu.open(imu_options));
  const int writer = ::open((folder.path() + "/dev/iio:device0").c_str(), O_WRONLY | O_NONBLOCK);
  REQUIRE(writer >= 0);

  const int master = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK);
  REQUIRE(master >= 0);
  REQUIRE(grantpt(master) == 0);
  REQUIRE(unlockpt(master) == 0);
  struct StepClock final : hal::Clock {
    hal::TimeNs now_ns() const override { return now; }
    void sleep_until_ns(hal::TimeNs t) override { now = t; }
    hal::TimeNs now = 1;
  } clock;
  qcs605::SerialBaseDrive drive(kernel, clock);
  qcs605::SerialBaseOptions base;
  base.device = ptsname(master);
  base.left_wheel_m_per_tick = base.right_wheel_m_per_tick = 0.001;
  base.limits = {0.5, 2.0, 1.0, 4.0, 0.23, 0.17};
  REQUIRE(drive.open(base));

  std::uint64_t allocations = 0;
  std::size_t samples = 0;
  int odometry_messages = 0;
  hal::ImuSample out[16];
  hal::WheelOdometry odometry;
  std::uint8_t scan[24] = {};
  std::uint8_t frame[qcs605::mcu::kMaxFrameBytes], sink[256];
  for (int i = 0; i < 50; ++i) {
    for (int k = 0; k < 4; ++k) {
      const std::int64_t stamp = 1000 * (4 * i + k + 1);
      for (int b = 0; b < 8; ++b) scan[16 + b] = static_cast<std::uint8_t>(stamp >> (8 * b));
      REQUIRE(::write(writer, scan, sizeof scan) == 24);
    }
    const std::size_t n = qcs605::mcu::encode_odometry({0, i, -i}, frame);
    REQUIRE(::write(master, frame, n) == static_cast<ssize_t>(n));
    clock.now += 10'000'000;
    engine::AllocationScope scope;
    samples += imu.read(out, 16);
    odometry_messages += drive.read_odometry(odometry) == hal::ReadResult::new_data;
    drive.command({0.1, 0.2});
    allocations += scope.allocations();
    while (::read(master, sink, sizeof sink) > 0) {
    }
  }
  CHECK(samples == 200);
  CHECK(odometry_messages == 50);
  CHECK(allocations == 0);
  ::close(writer);
  ::close(master);
}
