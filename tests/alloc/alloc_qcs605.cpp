// The QCS605 drivers allocate nothing per read once open: V4L2 depth and stereo frames from a
// fake V4L2 kernel, IMU samples from a FIFO, odometry and commands over a pty.
#include <fcntl.h>
#include <unistd.h>

#include <catch2/catch.hpp>

#include "engine/allocation_counter.hpp"
#include "platform/qcs605/base_drive.hpp"
#include "platform/qcs605/depth_sensor.hpp"
#include "platform/qcs605/iio_imu.hpp"
#include "platform/qcs605/stereo_camera.hpp"
#include "platform/qcs605/v4l2_capture.hpp"
#include "tests/qcs605/board_devices.hpp"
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
  REQUIRE(test::write_six_axis_imu(folder, "imu", "0.001", "0.01"));
  test::FakeKernel kernel(folder.path() + "/sys");
  qcs605::IioImu imu(kernel);
  qcs605::IioImuOptions imu_options;
  imu_options.device_name = "imu";
  imu_options.dev_dir = folder.path() + "/dev";
  REQUIRE(imu.open(imu_options));
  const int writer = ::open((folder.path() + "/dev/iio:device0").c_str(), O_WRONLY | O_NONBLOCK);
  REQUIRE(writer >= 0);

  test::PseudoTerminal mcu_line;
  REQUIRE(mcu_line.is_open());
  const int master = mcu_line.master;
  test::ManualClock clock(1);
  qcs605::SerialBaseDrive drive(kernel, clock);
  qcs605::SerialBaseOptions base;
  base.device = mcu_line.slave;
  base.left_wheel_m_per_tick = base.right_wheel_m_per_tick = 0.001;
  base.limits = test::test_base_limits();
  REQUIRE(drive.open(base));

  std::uint64_t allocations = 0;
  std::size_t samples = 0;
  int odometry_messages = 0;
  hal::ImuSample out[16];
  hal::WheelOdometry odometry;
  const std::int16_t still[6] = {};
  std::uint8_t scan[test::kSixAxisScanBytes];
  std::uint8_t frame[qcs605::mcu::kMaxFrameBytes], sink[256];
  for (int i = 0; i < 50; ++i) {
    for (int k = 0; k < 4; ++k) {
      test::encode_six_axis_scan(still, 1000 * (4 * i + k + 1), scan);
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
}
