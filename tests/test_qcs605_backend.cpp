// The QCS605 board file, the clock, the real-time set-up and the backend as a whole (every device
// faked: V4L2 nodes in the fake kernel, the IMU in a sysfs tree with a FIFO, the MCU on a pty).
#include <poll.h>
#include <sys/mman.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <fstream>
#include <utility>

#include "platform/qcs605/backend.hpp"
#include "platform/qcs605/board.hpp"
#include "platform/qcs605/clock.hpp"
#include "platform/qcs605/realtime.hpp"
#include "tests/qcs605/board_devices.hpp"
#include "tests/qcs605/fake_kernel.hpp"
#include "tests/refusal_check.hpp"

using namespace sae;

#ifndef SAE_SOURCE_DIR
#define SAE_SOURCE_DIR "."
#endif

namespace {

std::string write_board(const test::TemporaryFolder& folder, const std::string& text) {
  folder.write("test.board", text);
  return folder.path() + "/test.board";
}

std::string example_board() {
  std::ifstream in(std::string(SAE_SOURCE_DIR) + "/platform/qcs605/boards/qcs605-devkit.board");
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

}  // namespace

TEST_CASE("the example board file loads and sets what it says") {
  test::TemporaryFolder folder;
  const std::string text = example_board();
  REQUIRE_FALSE(text.empty());
  qcs605::BoardConfig board;
  const Status s = qcs605::load_board_file(write_board(folder, text), board);
  REQUIRE(s);
  CHECK(board.depth.device == "/dev/video2");
  CHECK(board.depth.info.intrinsics.width_px == 224);
  CHECK(board.stereo.info.baseline_m == 0.06);
  CHECK(board.realtime.cpus == std::vector<int>{6, 7});
  CHECK(board.base.baud == 921600);
  CHECK(board.imu.device_name == "bmi160");
  // board_keys() prints values that load back to the same configuration.
  qcs605::BoardConfig again;
  REQUIRE(qcs605::load_board_file(write_board(folder, qcs605::board_keys(board)), again));
  CHECK(qcs605::board_keys(again) == qcs605::board_keys(board));
}

TEST_CASE("board file errors name the file, the line and the key") {
  test::TemporaryFolder folder;
  qcs605::BoardConfig board;
  // Each board file's text and what its refusal says.
  const std::pair<const char*, const char*> refused[] = {
      {"# c\n\ndepth.width_px = wide\n", "test.board:3: key 'depth.width_px': 'wide'"},
      {"depth.devise = /dev/video0\n", "test.board:1: unknown key 'depth.devise'"},
      {"realtime.policy = maybe\n", "test.board:1: key 'realtime.policy'"},
      {"imu.mount_matrix = 1 0 0 0 1 0 0 0\n", "9 numbers"},
      {"base.device\n", "test.board:1: expected 'key = value'"},
  };
  for (const auto& [text, message] : refused) {
    INFO(text);
    test::check_refusal_names(qcs605::load_board_file(write_board(folder, text), board), {message});
  }
  test::check_refusal_names(qcs605::load_board_file(folder.path() + "/absent.board", board),
                            {"absent.board: cannot open"});
}

TEST_CASE("a board without its devices is refused with every missing key") {
  test::TemporaryFolder folder;
  std::string text = example_board();
  for (const char* key : {"depth.device", "stereo.right_device", "base.device"}) {
    const auto at = text.find(key);
    REQUIRE(at != std::string::npos);
    text.insert(at, "# ");
  }
  qcs605::BoardConfig board;
  const Status s = qcs605::load_board_file(write_board(folder, text), board);
  REQUIRE_FALSE(s);
  CHECK_THAT(s.message(), Catch::Contains("depth.device is not set") &&
                              Catch::Contains("stereo.right_device is not set") &&
                              Catch::Contains("base.device is empty"));
}

TEST_CASE("the clock reads CLOCK_MONOTONIC in ns and resumes a sleep interrupted by a signal") {
  test::FakeKernel kernel;
  kernel.fake_now_ns = 5 * hal::kNsPerSecond + 123;
  qcs605::MonotonicClock clock(kernel);
  CHECK(clock.now_ns() == 5'000'000'123);
  kernel.nanosleep_results = {EINTR, EINTR};
  clock.sleep_until_ns(7'250'000'001);
  REQUIRE(kernel.nanosleep_deadlines.size() == 3);
  for (const timespec& t : kernel.nanosleep_deadlines) {
    CHECK(t.tv_sec == 7);
    CHECK(t.tv_nsec == 250'000'001);
  }
  CHECK(clock.interrupted_sleeps() == 2);
  CHECK(clock.now_ns() == 7'250'000'001);

  // The real kernel: monotonic, and a sleep to a past deadline returns at once.
  qcs605::LinuxKernel linux_kernel;
  qcs605::MonotonicClock real(linux_kernel);
  const hal::TimeNs a = real.now_ns();
  real.sleep_until_ns(a - 1);
  real.sleep_until_ns(a + 1'000'000);
  CHECK(real.now_ns() >= a + 1'000'000);
}

TEST_CASE("real-time set-up: each step reported; required refuses a failure, best effort not") {
  test::FakeKernel kernel;
  qcs605::RealtimeOptions options;
  options.cpus = {6, 7};
  options.fifo_priority = 40;
  options.prefault_stack_bytes = 64 * 1024;
  qcs605::RealtimeReport report;

  options.policy = qcs605::RealtimePolicy::required;
  REQUIRE(qcs605::apply_realtime(kernel, options, report));
  CHECK(kernel.mlockall_calls == 1);
  CHECK(kernel.sched_policy == SCHED_FIFO);
  CHECK(kernel.sched_priority == 40);
  CHECK(CPU_COUNT(&kernel.affinity) == 2);
  CHECK(CPU_ISSET(6, &kernel.affinity));
  CHECK(CPU_ISSET(7, &kernel.affinity));
  CHECK_THAT(report.text(), Catch::Contains("mlockall: ok") &&
                                Catch::Contains("prefault_stack: ok (65536 bytes)") &&
                                Catch::Contains("sched_fifo: ok (priority 40)") &&
                                Catch::Contains("cpu_affinity: ok (CPUs 6,7)"));

  kernel.setscheduler_result = -EPERM;
  Status s = qcs605::apply_realtime(kernel, options, report);
  REQUIRE_FALSE(s);
  CHECK_THAT(s.message(), Catch::Contains("sched_fifo") && Catch::Contains("EPERM"));

  options.policy = qcs605::RealtimePolicy::best_effort;
  REQUIRE(qcs605::apply_realtime(kernel, options, report));
  CHECK_THAT(report.text(),
             Catch::Contains("sched_fifo: FAILED (EPERM") && Catch::Contains("cpu_affinity: ok"));

  // A board that names CPUs the machine does not have.
  kernel.setscheduler_result = 0;
  kernel.online_cpus = 4;
  options.policy = qcs605::RealtimePolicy::required;
  s = qcs605::apply_realtime(kernel, options, report);
  REQUIRE_FALSE(s);
  CHECK_THAT(s.message(), Catch::Contains("CPU 7 is not online (4 CPUs online)"));

  const int calls = kernel.mlockall_calls;
  options.policy = qcs605::RealtimePolicy::off;
  REQUIRE(qcs605::apply_realtime(kernel, options, report));
  CHECK(kernel.mlockall_calls == calls);
  CHECK_THAT(report.text(), Catch::Contains("mlockall: not tried"));
}

namespace {

// Every device of a small board, faked.
struct FakeBoard {
  test::TemporaryFolder folder;
  test::FakeKernel kernel{folder.path() + "/sys"};
  qcs605::BoardConfig board;
  test::PseudoTerminal mcu_line;
  int master = mcu_line.master;

  FakeBoard() {
    REQUIRE(test::write_six_axis_imu(folder, "bmi160", "0.001", "0.01"));
    kernel.add_v4l2("/fake/video2");
    kernel.add_v4l2("/fake/video4");
    kernel.add_v4l2("/fake/video5");
    REQUIRE(mcu_line.is_open());

    board.name = "fake";
    board.sysfs_root = folder.path() + "/sys";
    board.depth.device = "/fake/video2";
    board.depth.info.intrinsics = {4, 2, 2.0, 2.0, 2.0, 1.0};
    board.depth.info.max_range_m = 4.0;
    board.depth.info.frame_rate_hz = 15.0;
    board.stereo.left_device = "/fake/video4";
    board.stereo.right_device = "/fake/video5";
    board.stereo.info.intrinsics = {4, 2, 2.0, 2.0, 2.0, 1.0};
    board.stereo.info.baseline_m = 0.06;
    board.stereo.info.frame_rate_hz = 10.0;
    board.imu.device_name = "bmi160";
    board.imu.dev_dir = folder.path() + "/dev";
    board.base = {mcu_line.slave, 115200, 0.0001, 0.0001, 0.3, 0.25, test::test_base_limits(), {}};
    board.base_startup_timeout_s = 0.2;
  }
};

}  // namespace

TEST_CASE("the backend opens every device of the board and hands out a HAL") {
  FakeBoard fake;
  // The MCU's first status message is already waiting on the line.
  std::uint8_t frame[qcs605::mcu::kMaxFrameBytes];
  const std::size_t n = qcs605::mcu::encode_status({1, 0, 0, 0}, frame);
  REQUIRE(::write(fake.master, frame, n) == static_cast<ssize_t>(n));
  qcs605::Qcs605Backend backend(fake.kernel);
  const Status s = backend.open(fake.board);
  INFO(s.message());
  REQUIRE(s);
  hal::Hal hal = backend.hal();
  CHECK(hal.depth.info().intrinsics.width_px == 4);
  CHECK(hal.stereo.info().baseline_m == 0.06);
  CHECK(hal.drive.limits().max_linear_m_s == 0.5);
  CHECK(hal.clock.now_ns() > 0);
  backend.close();
  // Closing stopped the base: the last frame on the line is a zero command with no time to live.
  // A pseudo-terminal may hand the bytes over in more than one read (a loaded machine split them
  // once): read until the line stays quiet for 200 ms.
  qcs605::mcu::FrameParser parser;
  qcs605::mcu::FrameParser::Frame f;
  qcs605::mcu::VelocityCommandMessage last;
  bool any = false;
  std::size_t total = 0;
  for (;;) {
    pollfd ready{fake.master, POLLIN, 0};
    if (::poll(&ready, 1, 200) <= 0) break;
    std::uint8_t bytes[256];
    const ssize_t got = ::read(fake.master, bytes, sizeof bytes);
    if (got <= 0) break;
    total += static_cast<std::size_t>(got);
    parser.feed(bytes, static_cast<std::size_t>(got));
    while (parser.next(f)) any = qcs605::mcu::decode_velocity(f.payload, f.length, last) || any;
  }
  REQUIRE(total >= 14);
  REQUIRE(any);
  CHECK(last.linear_mm_s == 0);
  CHECK(last.angular_mrad_s == 0);
  CHECK(last.time_to_live_ms == 0);
}

TEST_CASE("the backend refuses to start with every missing device named") {
  FakeBoard fake;
  fake.board.depth.device = "/fake/absent-depth";
  fake.board.imu.device_name = "bmi088";
  qcs605::Qcs605Backend backend(fake.kernel);
  // Nothing on the serial line: the MCU is not heard within the start-up timeout.
  const Status s = backend.open(fake.board);
  REQUIRE_FALSE(s);
  CHECK_THAT(s.message(), Catch::Contains("depth: /fake/absent-depth: cannot open: ENOENT") &&
                              Catch::Contains("imu: no IIO device named 'bmi088'") &&
                              Catch::Contains("no valid frame from the motor MCU within 0.20 s"));
  CHECK_THAT(s.message(), !Catch::Contains("stereo left:"));
  REQUIRE(backend.devices().size() == 5);
  CHECK(backend.devices()[1].status.is_ok());  // stereo left
  CHECK_FALSE(backend.is_open());
}
