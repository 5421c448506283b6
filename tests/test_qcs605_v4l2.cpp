// V4L2 capture, the Z16 depth sensor and the stereo camera against a fake V4L2 kernel: buffer
// negotiation, format changes, EAGAIN, error flags, sequence gaps, clocks, stereo pairing.
#include <catch2/catch.hpp>

#include "platform/qcs605/depth_sensor.hpp"
#include "platform/qcs605/stereo_camera.hpp"
#include "platform/qcs605/v4l2_capture.hpp"
#include "tests/qcs605/fake_kernel.hpp"

using namespace sae;
using sae::qcs605::FrameView;
using sae::qcs605::V4l2Capture;
using sae::qcs605::V4l2CaptureOptions;

namespace {

V4l2CaptureOptions grey_options(const std::string& device, int width, int height) {
  V4l2CaptureOptions o;
  o.device = device;
  o.width_px = width;
  o.height_px = height;
  o.pixel_format = V4L2_PIX_FMT_GREY;
  o.buffers = 4;
  o.min_buffers = 2;
  return o;
}

std::vector<std::uint8_t> filled(std::size_t bytes, std::uint8_t value) {
  return std::vector<std::uint8_t>(bytes, value);
}

constexpr std::int64_t kMs = 1'000'000;

// A fake capture node /dev/video0 and a capture on it, not open yet.
struct Node {
  test::FakeKernel kernel;
  test::FakeV4l2Device& node = kernel.add_v4l2("/dev/video0");
  V4l2Capture capture{kernel};
  FrameView frame;
};

// The same, opened for 8 x 4 GREY frames in 4 buffers.
struct OpenNode : Node {
  OpenNode() { REQUIRE(capture.open(grey_options("/dev/video0", 8, 4))); }
};

}  // namespace

TEST_CASE_METHOD(OpenNode,
                 "a capture node is opened with the format asked and every granted buffer queued") {
  CHECK(node.streaming);
  CHECK(node.width == 8);
  CHECK(node.height == 4);
  CHECK(node.pixel_format == V4L2_PIX_FMT_GREY);
  CHECK(capture.buffers_granted() == 4);
  CHECK(node.queued.size() == 4);
  capture.close();
  CHECK_FALSE(node.streaming);
  CHECK(node.unmapped == 4);
}

TEST_CASE_METHOD(Node, "fewer buffers than asked are used when enough, refused below the minimum") {
  node.max_buffers = 3;
  REQUIRE(capture.open(grey_options("/dev/video0", 8, 4)));
  CHECK(capture.buffers_granted() == 3);
  capture.close();

  node.max_buffers = 1;
  const Status s = capture.open(grey_options("/dev/video0", 8, 4));
  REQUIRE_FALSE(s);
  CHECK_THAT(s.message(), Catch::Contains("/dev/video0") &&
                              Catch::Contains("asked for 4 buffers, the driver granted 1"));
  CHECK_FALSE(capture.is_open());
}

TEST_CASE_METHOD(Node, "a driver that changes the format is refused with what it gave") {
  node.give_width = 640;
  node.give_height = 480;
  Status s = capture.open(grey_options("/dev/video0", 320, 240));
  REQUIRE_FALSE(s);
  CHECK_THAT(s.message(), Catch::Contains("asked for 320x240 GREY, the driver gave 640x480 GREY"));

  node.give_width = node.give_height = 0;
  node.give_pixel_format = V4L2_PIX_FMT_YUYV;
  s = capture.open(grey_options("/dev/video0", 320, 240));
  REQUIRE_FALSE(s);
  CHECK_THAT(s.message(), Catch::Contains("the driver gave 320x240 YUYV"));
}

TEST_CASE("a node that is missing, not a capture node or not streaming is refused by name") {
  test::FakeKernel kernel;
  V4l2Capture capture(kernel);
  Status s = capture.open(grey_options("/nonexistent/video9", 8, 4));
  REQUIRE_FALSE(s);
  CHECK_THAT(s.message(), Catch::Contains("/nonexistent/video9: cannot open: ENOENT"));

  test::FakeV4l2Device& node = kernel.add_v4l2("/dev/video1");
  node.capabilities = V4L2_CAP_VIDEO_OUTPUT | V4L2_CAP_STREAMING;
  s = capture.open(grey_options("/dev/video1", 8, 4));
  REQUIRE_FALSE(s);
  CHECK_THAT(s.message(), Catch::Contains("/dev/video1: not a video capture node"));

  node.capabilities = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_READWRITE;
  s = capture.open(grey_options("/dev/video1", 8, 4));
  REQUIRE_FALSE(s);
  CHECK_THAT(s.message(), Catch::Contains("streaming"));
}

TEST_CASE("a multi-planar node (one plane, as Qualcomm's camss) streams like a single-planar one") {
  test::FakeKernel kernel;
  test::FakeV4l2Device& node = kernel.add_v4l2("/dev/video3");
  node.capabilities = V4L2_CAP_VIDEO_CAPTURE_MPLANE | V4L2_CAP_STREAMING;
  node.extra_stride_bytes = 8;
  V4l2Capture capture(kernel);
  REQUIRE(capture.open(grey_options("/dev/video3", 8, 4)));
  CHECK(node.stride == 16);
  CHECK(capture.stride_bytes() == 16);
  CHECK(node.queued.size() == 4);
  FrameView frame;
  CHECK(capture.latest(frame) == hal::ReadResult::no_new_data);
  node.capture(0, 10 * kMs, filled(32, 4));
  node.capture(1, 20 * kMs, filled(32, 5));
  REQUIRE(capture.latest(frame) == hal::ReadResult::new_data);
  CHECK(frame.sequence == 1);
  CHECK(frame.data[0] == 5);
  CHECK(frame.bytes == 64);
  node.capture(2, 30 * kMs, filled(32, 6), V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC, 20);  // short
  CHECK(capture.latest(frame) == hal::ReadResult::no_new_data);
  CHECK(capture.counters().short_frames == 1);
  capture.close();
  CHECK(node.unmapped == 4);
}

TEST_CASE_METHOD(OpenNode, "each read keeps the newest frame and gives every older one back") {
  // Nothing captured yet: DQBUF answers EAGAIN at once.
  CHECK(capture.latest(frame) == hal::ReadResult::no_new_data);

  node.capture(0, 100 * kMs, filled(32, 1));
  node.capture(1, 133 * kMs, filled(32, 2));
  node.capture(2, 166 * kMs, filled(32, 3));
  REQUIRE(capture.latest(frame) == hal::ReadResult::new_data);
  CHECK(frame.sequence == 2);
  CHECK(frame.stamp_ns == 166 * kMs);
  CHECK(frame.data[0] == 3);
  CHECK(frame.stride_bytes == 8);
  CHECK(capture.counters().skipped_for_newer == 2);
  CHECK(capture.counters().dropped == 0);
  // Two given back at once, the newest held until the next read: 4 - 1 queued.
  CHECK(node.queued.size() == 3);
  CHECK(capture.latest(frame) == hal::ReadResult::no_new_data);
  CHECK(node.queued.size() == 4);

  // Many more frames than buffers over many reads: the buffers keep circulating.
  for (std::uint32_t i = 3; i < 40; ++i) {
    node.capture(i, (100 + 33 * static_cast<std::int64_t>(i)) * kMs, filled(32, 9));
    REQUIRE(capture.latest(frame) == hal::ReadResult::new_data);
    CHECK(frame.sequence == i);
  }
  CHECK(node.frames_lost_no_buffer == 0);
  CHECK(capture.counters().delivered == 38);
}

TEST_CASE_METHOD(OpenNode,
                 "read seldom, a node fills its buffers and loses newer frames unless drained") {
  // 10 frames at 10 Hz and no read: the 4 buffers hold frames 0-3, the driver drops 4-9 (a real
  // driver with no buffer queued does the same), and the next read delivers frame 3, 0.6 s old.
  for (std::uint32_t i = 0; i < 10; ++i)
    node.capture(i, (100 + 100 * static_cast<std::int64_t>(i)) * kMs, filled(32, 1));
  CHECK(node.frames_lost_no_buffer == 6);
  REQUIRE(capture.latest(frame) == hal::ReadResult::new_data);
  CHECK(frame.sequence == 3);
  CHECK(frame.stamp_ns == 400 * kMs);

  // Drained after every frame (what the backend does between ticks): the read after 10 more
  // frames delivers the last one, nothing is lost, and only one buffer is ever kept back.
  for (std::uint32_t i = 10; i < 20; ++i) {
    node.capture(i, (100 + 100 * static_cast<std::int64_t>(i)) * kMs, filled(32, 2));
    capture.drain();
    CHECK(node.queued.size() == 3);
  }
  CHECK(node.frames_lost_no_buffer == 6);
  REQUIRE(capture.latest(frame) == hal::ReadResult::new_data);
  CHECK(frame.sequence == 19);
  CHECK(frame.stamp_ns == 2000 * kMs);
  CHECK(frame.data[0] == 2);
  // The drops counted are the 6 the driver lost before, seen as the gap from 3 to 10.
  CHECK(capture.counters().dropped == 6);
  // A drained frame is handed out once.
  capture.drain();
  CHECK(capture.latest(frame) == hal::ReadResult::no_new_data);
  CHECK(node.queued.size() == 4);
}

TEST_CASE_METHOD(OpenNode, "a fault found while draining is reported by the next read") {
  node.capture(0, 50 * kMs, filled(32, 0));
  capture.drain();
  node.capture(1, 40 * kMs, filled(32, 0));  // back in time
  capture.drain();
  CHECK(capture.counters().clock_faults == 1);
  // Neither the frame before the fault nor the faulty one is delivered.
  CHECK(capture.latest(frame) == hal::ReadResult::fault);
  CHECK(node.queued.size() == 4);
  node.capture(2, 60 * kMs, filled(32, 3));
  REQUIRE(capture.latest(frame) == hal::ReadResult::new_data);
  CHECK(frame.sequence == 2);
}

TEST_CASE_METHOD(OpenNode, "sequence gaps count as drops, across the 32-bit wrap") {
  node.capture(10, 1 * kMs, filled(32, 0));
  REQUIRE(capture.latest(frame) == hal::ReadResult::new_data);
  node.capture(15, 2 * kMs, filled(32, 0));  // 11, 12, 13, 14 never arrived
  REQUIRE(capture.latest(frame) == hal::ReadResult::new_data);
  CHECK(capture.counters().dropped == 4);
  node.capture(0xFFFFFFFEu, 3 * kMs,
               filled(32, 0));  // 16 .. 0xFFFFFFFD missing: 0xFFFFFFFD - 16 + 1 = 0xFFFFFFEE
  REQUIRE(capture.latest(frame) == hal::ReadResult::new_data);
  node.capture(1, 4 * kMs, filled(32, 0));  // 0xFFFFFFFF and 0 missing
  REQUIRE(capture.latest(frame) == hal::ReadResult::new_data);
  CHECK(capture.counters().dropped == 4u + 0xFFFFFFEEu + 2u);
}

TEST_CASE_METHOD(OpenNode,
                 "frames flagged as errors or short are skipped and their buffers given back") {
  node.capture(0, 1 * kMs, filled(32, 5), V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_ERROR);
  CHECK(capture.latest(frame) == hal::ReadResult::no_new_data);
  CHECK(capture.counters().error_frames == 1);
  node.capture(1, 2 * kMs, filled(32, 5), V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC, 31);
  CHECK(capture.latest(frame) == hal::ReadResult::no_new_data);
  CHECK(capture.counters().short_frames == 1);
  CHECK(node.queued.size() == 4);
  // A good frame after a bad one in the same read is delivered.
  node.capture(2, 3 * kMs, filled(32, 5), V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_ERROR);
  node.capture(3, 4 * kMs, filled(32, 6));
  REQUIRE(capture.latest(frame) == hal::ReadResult::new_data);
  CHECK(frame.sequence == 3);
  CHECK(frame.data[0] == 6);
  CHECK(capture.counters().error_frames == 2);
}

TEST_CASE_METHOD(OpenNode,
                 "a stream not stamped with CLOCK_MONOTONIC, or going back in time, is refused") {
  node.capture(0, 1 * kMs, filled(32, 0), V4L2_BUF_FLAG_TIMESTAMP_COPY);
  CHECK(capture.latest(frame) == hal::ReadResult::fault);
  CHECK(capture.counters().clock_faults == 1);

  node.capture(1, 50 * kMs, filled(32, 0));
  REQUIRE(capture.latest(frame) == hal::ReadResult::new_data);
  node.capture(2, 40 * kMs, filled(32, 0));
  CHECK(capture.latest(frame) == hal::ReadResult::fault);
  node.capture(3, 50 * kMs, filled(32, 0));  // equal is not after
  CHECK(capture.latest(frame) == hal::ReadResult::fault);
  CHECK(capture.counters().clock_faults == 3);
  CHECK(node.queued.size() == 4);
}

TEST_CASE("Z16 depth is millimetres to metres, 0 stays invalid, padded rows are skipped") {
  test::FakeKernel kernel;
  test::FakeV4l2Device& node = kernel.add_v4l2("/dev/video2");
  node.extra_stride_bytes = 6;  // 3 pixels of padding per row
  V4l2Capture capture(kernel);
  V4l2CaptureOptions o = grey_options("/dev/video2", 3, 2);
  o.pixel_format = V4L2_PIX_FMT_Z16;
  REQUIRE(capture.open(o));
  CHECK(capture.stride_bytes() == 12);
  hal::DepthSensorInfo info;
  info.intrinsics.width_px = 3;
  info.intrinsics.height_px = 2;
  qcs605::Qcs605DepthSensor depth(capture, info, 0.001);
  hal::DepthFrame frame;
  frame.allocate(info.intrinsics);

  // Little-endian counts: 0, 1000, 1234 / 65535, 1, 4000.
  const std::vector<std::uint8_t> pixels = {0x00, 0x00, 0xE8, 0x03, 0xD2, 0x04,
                                            0xFF, 0xFF, 0x01, 0x00, 0xA0, 0x0F};
  node.capture(7, 5 * kMs, pixels);
  REQUIRE(depth.read(frame) == hal::ReadResult::new_data);
  CHECK(frame.stamp_ns == 5 * kMs);
  CHECK(frame.sequence == 7);
  CHECK(frame.at(0, 0) == 0.0f);
  CHECK(frame.at(0, 1) == Approx(1.000).epsilon(1e-6));
  CHECK(frame.at(0, 2) == Approx(1.234).epsilon(1e-6));
  CHECK(frame.at(1, 0) == Approx(65.535).epsilon(1e-6));
  CHECK(frame.at(1, 1) == Approx(0.001).epsilon(1e-6));
  CHECK(frame.at(1, 2) == Approx(4.000).epsilon(1e-6));
  CHECK(depth.read(frame) == hal::ReadResult::no_new_data);
}

TEST_CASE("two stereo nodes pair within the tolerance and wait for a late partner") {
  test::FakeKernel kernel;
  test::FakeV4l2Device& left_node = kernel.add_v4l2("/dev/video4");
  test::FakeV4l2Device& right_node = kernel.add_v4l2("/dev/video5");
  V4l2Capture left(kernel), right(kernel);
  REQUIRE(left.open(grey_options("/dev/video4", 4, 2)));
  REQUIRE(right.open(grey_options("/dev/video5", 4, 2)));
  hal::StereoCameraInfo info;
  info.intrinsics.width_px = 4;
  info.intrinsics.height_px = 2;
  qcs605::Qcs605StereoCamera stereo(left, right, info, 5 * kMs);
  hal::StereoFrame frame;
  frame.allocate(info.intrinsics);

  left_node.capture(0, 100 * kMs, filled(8, 11));
  right_node.capture(0, 103 * kMs, filled(8, 22));  // 3 ms apart: a pair
  REQUIRE(stereo.read(frame) == hal::ReadResult::new_data);
  CHECK(frame.left[0] == 11);
  CHECK(frame.right[7] == 22);
  CHECK(frame.stamp_ns == 103 * kMs);
  CHECK(stereo.counters().worst_skew_ns == 3 * kMs);

  // The left frame comes now, its partner on the next read.
  left_node.capture(1, 133 * kMs, filled(8, 12));
  CHECK(stereo.read(frame) == hal::ReadResult::no_new_data);
  CHECK(stereo.counters().skew_rejected == 1);
  right_node.capture(1, 134 * kMs, filled(8, 23));
  REQUIRE(stereo.read(frame) == hal::ReadResult::new_data);
  CHECK(frame.left[0] == 12);
  CHECK(frame.right[0] == 23);
  CHECK(frame.stamp_ns == 134 * kMs);

  // 20 ms apart: never a pair, and nothing delivered twice.
  left_node.capture(2, 166 * kMs, filled(8, 13));
  right_node.capture(2, 186 * kMs, filled(8, 24));
  CHECK(stereo.read(frame) == hal::ReadResult::no_new_data);
  CHECK(stereo.read(frame) == hal::ReadResult::no_new_data);
  CHECK(stereo.counters().pairs == 2);
}

TEST_CASE("one side-by-side stream is split into left and right halves") {
  test::FakeKernel kernel;
  test::FakeV4l2Device& node = kernel.add_v4l2("/dev/video6");
  V4l2Capture capture(kernel);
  REQUIRE(capture.open(grey_options("/dev/video6", 6, 2)));
  hal::StereoCameraInfo info;
  info.intrinsics.width_px = 3;
  info.intrinsics.height_px = 2;
  qcs605::Qcs605StereoCamera stereo(capture, info);
  hal::StereoFrame frame;
  frame.allocate(info.intrinsics);
  node.capture(0, 10 * kMs, {1, 2, 3, 101, 102, 103, 4, 5, 6, 104, 105, 106});
  REQUIRE(stereo.read(frame) == hal::ReadResult::new_data);
  CHECK(frame.left == std::vector<std::uint8_t>{1, 2, 3, 4, 5, 6});
  CHECK(frame.right == std::vector<std::uint8_t>{101, 102, 103, 104, 105, 106});
  CHECK(frame.stamp_ns == 10 * kMs);
}
