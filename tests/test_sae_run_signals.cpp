// sae-run's stop on SIGINT and SIGTERM, end to end on real nodes: the program (sae-run-stand-in:
// tools/sae-run/main.cpp with fake V4L2 nodes for the cameras, tests/qcs605/stand_in_kernel.cpp)
// runs as a child process on a board whose motor MCU is this test on the master side of a real
// pty (odometry, heartbeat, and the commands decoded with the protocol's CRC) and whose IMU is a
// sysfs tree with a FIFO the test writes IIO scans into. After the engine has ticked a while the
// test sends the signal and checks: the last frame the base received is a zero-velocity command
// with time to live 0 (stop at once), sae-run exits 0 (documented in tools/README.md), and the map
// and summary.json are written.
#include <fcntl.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "platform/qcs605/mcu_protocol.hpp"
#include "tests/qcs605/board_devices.hpp"
#include "tests/qcs605/fake_kernel.hpp"
#include "tests/support.hpp"

using namespace sae;
namespace mcu = sae::qcs605::mcu;

namespace {

std::int64_t monotonic_ns() {
  timespec t{};
  ::clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

// The devices of the board: the IIO tree and FIFO, the pty, and the board file naming them.
struct FakeBoard {
  test::TemporaryFolder folder;
  test::PseudoTerminal mcu_line;
  std::string fifo = test::FakeIioDevice(folder, "iio:device0").fifo_path();
  FakeBoard() {
    REQUIRE(test::write_six_axis_imu(folder, "bmi160", "0.0001", "0.001"));
    REQUIRE(mcu_line.is_open());
    const std::string& slave = mcu_line.slave;
    folder.write("test.board",
                 "board.name = signal-test\n"
                 "realtime.policy = off\n"
                 "sysfs_root = " +
                     folder.path() +
                     "/sys\n"
                     "depth.device = /fake/depth\n"
                     "depth.width_px = 56\n"
                     "depth.height_px = 43\n"
                     "depth.fx_px = 49.0\n"
                     "depth.fy_px = 49.0\n"
                     "depth.cx_px = 28.0\n"
                     "depth.cy_px = 21.5\n"
                     "depth.min_range_m = 0.1\n"
                     "depth.max_range_m = 4.0\n"
                     "depth.frame_rate_hz = 15\n"
                     "stereo.mode = two_nodes\n"
                     "stereo.left_device = /fake/left\n"
                     "stereo.right_device = /fake/right\n"
                     "stereo.width_px = 160\n"
                     "stereo.height_px = 100\n"
                     "stereo.fx_px = 100.0\n"
                     "stereo.fy_px = 100.0\n"
                     "stereo.cx_px = 80.0\n"
                     "stereo.cy_px = 50.0\n"
                     "stereo.baseline_m = 0.06\n"
                     "stereo.frame_rate_hz = 10\n"
                     "imu.name = bmi160\n"
                     "imu.dev_dir = " +
                     folder.path() +
                     "/dev\n"
                     "imu.sample_rate_hz = 200\n"
                     "base.device = " +
                     slave +
                     "\n"
                     "base.baud = 921600\n"
                     "base.left_wheel_m_per_tick = 0.000125\n"
                     "base.right_wheel_m_per_tick = 0.000125\n"
                     "base.max_linear_m_s = 0.5\n"
                     "base.max_angular_rad_s = 2.0\n"
                     "base.max_linear_accel_m_s2 = 1.0\n"
                     "base.max_angular_accel_rad_s2 = 4.0\n"
                     "base.wheel_base_m = 0.23\n"
                     "base.footprint_radius_m = 0.17\n");
  }
};

// The motor MCU and the IMU, from the test's side.
class Devices {
 public:
  explicit Devices(FakeBoard& board) : mcu(board.mcu_line.master), board_(board) {}
  ~Devices() {
    if (imu_writer_ >= 0) ::close(imu_writer_);
  }
  // One 20 ms step: odometry and heartbeat to the host, four IMU scans (standing still), and
  // every command the host sent so far decoded.
  void step() {
    const std::int64_t now = monotonic_ns();
    const auto mcu_us = static_cast<std::uint32_t>(now / 1000);
    mcu.send_odometry(mcu_us, 1000, 1000);
    mcu.send_status(mcu_us / 1000, 0, mcu.received.empty() ? 0 : mcu.received.back().sequence);
    if (imu_writer_ < 0) imu_writer_ = ::open(board_.fifo.c_str(), O_WRONLY | O_NONBLOCK);
    if (imu_writer_ >= 0) {
      std::uint8_t scans[4 * test::kSixAxisScanBytes];
      const std::int16_t still[6] = {0, 0, 0, 0, 0, 9810};  // 9.81 m/s2 at 0.001 per count
      for (int k = 0; k < 4; ++k)
        test::encode_six_axis_scan(still, now - (3 - k) * 5'000'000,
                                   scans + test::kSixAxisScanBytes * k);
      if (::write(imu_writer_, scans, sizeof scans) < 0) ++imu_write_failures;
    }
    receive();
  }
  // Every command the host wrote so far, into mcu.received (only frames whose CRC-16 matched).
  void receive() { mcu.receive(monotonic_ns()); }
  test::FakeMcu mcu;
  int imu_write_failures = 0;

 private:
  FakeBoard& board_;
  int imu_writer_ = -1;
};

}  // namespace

TEST_CASE("sae-run stops the base with a zero command on SIGINT and SIGTERM, writes its outputs") {
  // A write to the FIFO after sae-run closed it must not kill the test.
  ::signal(SIGPIPE, SIG_IGN);
  for (const int stop_signal : {SIGINT, SIGTERM}) {
    INFO("signal " << strsignal(stop_signal));
    FakeBoard board;
    Devices devices(board);
    const std::string out = board.folder.path() + "/out";
    const std::string log = board.folder.path() + "/log.txt";
    const std::string program = test::tools_dir() + "/sae-run-stand-in";
    devices.step();  // the MCU is heard before the host opens the line
    const pid_t child = ::fork();
    REQUIRE(child >= 0);
    if (child == 0) {
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd >= 0) {
        ::dup2(fd, 1);
        ::dup2(fd, 2);
      }
      const std::string board_file = board.folder.path() + "/test.board";
      ::execl(program.c_str(), program.c_str(), "--board", board_file.c_str(), "--out", out.c_str(),
              "--strategy", "fe", "--duration-s", "120", "--set", "engine.finish_timeout_s=2",
              static_cast<char*>(nullptr));
      ::_exit(127);
    }
    // Run the devices until the host has sent 20 commands (2 s of ticks), then signal it; give
    // up after 60 s.
    const std::int64_t start = monotonic_ns();
    bool signalled = false;
    int status = 0;
    pid_t done = 0;
    while (done == 0 && monotonic_ns() - start < 60'000'000'000) {
      devices.step();
      if (!signalled && devices.mcu.received.size() >= 20) {
        REQUIRE(::kill(child, stop_signal) == 0);
        signalled = true;
      }
      ::usleep(20'000);
      done = ::waitpid(child, &status, WNOHANG);
    }
    if (done == 0) {
      ::kill(child, SIGKILL);
      ::waitpid(child, &status, 0);
      FAIL("sae-run did not exit within 60 s; its output:\n" << board.folder.read("log.txt"));
    }
    devices.receive();  // what the host wrote last, before it closed the line
    INFO("sae-run's output:\n" << board.folder.read("log.txt"));
    CHECK(signalled);
    REQUIRE(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 0);
    REQUIRE(devices.mcu.received.size() >= 21);
    const mcu::VelocityCommandMessage& last = devices.mcu.received.back();
    CHECK(last.linear_mm_s == 0);
    CHECK(last.angular_mrad_s == 0);
    CHECK(last.time_to_live_ms == 0);  // stop at once, not after the usual 300 ms
    // The commands before it were the ticks': numbered one after another, with the time to live.
    for (std::size_t i = 1; i < devices.mcu.received.size(); ++i)
      CHECK(devices.mcu.received[i].sequence == devices.mcu.received[i - 1].sequence + 1);
    CHECK(devices.mcu.received[devices.mcu.received.size() - 2].time_to_live_ms == 300);

    const std::string summary = board.folder.read("out/summary.json");
    CHECK_THAT(summary,
               Catch::Contains(std::string("\"termination\": \"") + strsignal(stop_signal) + "\""));
    CHECK_THAT(summary, Catch::Contains("\"board\": \"signal-test\""));
    // The devices were read: depth frames and IMU samples came through the drivers.
    CHECK_THAT(summary,
               !Catch::Contains("\"depth_frames\": 0,") && !Catch::Contains("\"imu_samples\": 0,"));
    CHECK_THAT(board.folder.read("out/map.yaml"), Catch::Contains("map.pgm"));
    CHECK(board.folder.read("out/map.pgm").rfind("P5", 0) == 0);
    CHECK(board.folder.read("out/trajectory.tum") != "<missing>");
  }
}
