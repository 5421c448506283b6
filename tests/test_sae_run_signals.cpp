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
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "platform/qcs605/mcu_protocol.hpp"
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
  int master = -1;
  std::string fifo;
  FakeBoard() {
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
    fifo = folder.path() + "/dev/iio:device0";
    REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
    master = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK);
    REQUIRE(master >= 0);
    REQUIRE(grantpt(master) == 0);
    REQUIRE(unlockpt(master) == 0);
    const std::string slave = ptsname(master);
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
  ~FakeBoard() { ::close(master); }
};

// The motor MCU and the IMU, from the test's side.
class Devices {
 public:
  explicit Devices(FakeBoard& board) : board_(board) {}
  ~Devices() {
    if (imu_writer_ >= 0) ::close(imu_writer_);
  }
  // One 20 ms step: odometry and heartbeat to the host, four IMU scans (standing still), and
  // every command the host sent so far decoded.
  void step() {
    const std::int64_t now = monotonic_ns();
    std::uint8_t frame[mcu::kMaxFrameBytes];
    const auto mcu_us = static_cast<std::uint32_t>(now / 1000);
    send(frame, mcu::encode_odometry({mcu_us, 1000, 1000}, frame));
    send(frame, mcu::encode_status({mcu_us / 1000, 0, 0, last_sequence_}, frame));
    if (imu_writer_ < 0) imu_writer_ = ::open(board_.fifo.c_str(), O_WRONLY | O_NONBLOCK);
    if (imu_writer_ >= 0) {
      std::uint8_t scans[4 * 24] = {};
      for (int k = 0; k < 4; ++k) {
        std::uint8_t* scan = scans + 24 * k;
        const std::int16_t accel_z = 9810;  // 9.81 m/s2 at 0.001 per count
        scan[10] = static_cast<std::uint8_t>(accel_z & 0xFF);
        scan[11] = static_cast<std::uint8_t>(accel_z >> 8);
        const auto stamp = static_cast<std::uint64_t>(now - (3 - k) * 5'000'000);
        for (int b = 0; b < 8; ++b) scan[16 + b] = static_cast<std::uint8_t>(stamp >> (8 * b));
      }
      if (::write(imu_writer_, scans, sizeof scans) < 0) ++imu_write_failures;
    }
    receive();
  }
  void receive() {
    std::uint8_t chunk[256];
    for (;;) {
      const ssize_t got = ::read(board_.master, chunk, sizeof chunk);
      if (got <= 0) break;  // nothing more, or the host closed its side (EIO)
      std::size_t offset = 0;
      while (offset < static_cast<std::size_t>(got)) {
        offset += parser_.feed(chunk + offset, static_cast<std::size_t>(got) - offset);
        mcu::FrameParser::Frame f;
        while (parser_.next(f)) {  // only frames whose CRC-16 matched
          mcu::VelocityCommandMessage m;
          if (f.type != mcu::kVelocityCommand || !mcu::decode_velocity(f.payload, f.length, m))
            continue;
          commands.push_back(m);
          last_sequence_ = m.sequence;
        }
      }
    }
  }
  std::vector<mcu::VelocityCommandMessage> commands;
  int imu_write_failures = 0;

 private:
  void send(const std::uint8_t* bytes, std::size_t n) {
    if (::write(board_.master, bytes, n) != static_cast<ssize_t>(n)) ++mcu_write_failures_;
  }
  FakeBoard& board_;
  int imu_writer_ = -1;
  mcu::FrameParser parser_;
  std::uint16_t last_sequence_ = 0;
  int mcu_write_failures_ = 0;
};

std::string read_text(const std::string& path) {
  std::string text;
  FILE* f = std::fopen(path.c_str(), "r");
  if (!f) return "<missing>";
  char chunk[512];
  std::size_t n;
  while ((n = std::fread(chunk, 1, sizeof chunk, f)) > 0) text.append(chunk, n);
  std::fclose(f);
  return text;
}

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
      if (!signalled && devices.commands.size() >= 20) {
        REQUIRE(::kill(child, stop_signal) == 0);
        signalled = true;
      }
      ::usleep(20'000);
      done = ::waitpid(child, &status, WNOHANG);
    }
    if (done == 0) {
      ::kill(child, SIGKILL);
      ::waitpid(child, &status, 0);
      FAIL("sae-run did not exit within 60 s; its output:\n" << read_text(log));
    }
    devices.receive();  // what the host wrote last, before it closed the line
    INFO("sae-run's output:\n" << read_text(log));
    CHECK(signalled);
    REQUIRE(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 0);
    REQUIRE(devices.commands.size() >= 21);
    const mcu::VelocityCommandMessage& last = devices.commands.back();
    CHECK(last.linear_mm_s == 0);
    CHECK(last.angular_mrad_s == 0);
    CHECK(last.time_to_live_ms == 0);  // stop at once, not after the usual 300 ms
    // The commands before it were the ticks': numbered one after another, with the time to live.
    for (std::size_t i = 1; i < devices.commands.size(); ++i)
      CHECK(devices.commands[i].sequence == devices.commands[i - 1].sequence + 1);
    CHECK(devices.commands[devices.commands.size() - 2].time_to_live_ms == 300);

    const std::string summary = read_text(out + "/summary.json");
    CHECK_THAT(summary,
               Catch::Contains(std::string("\"termination\": \"") + strsignal(stop_signal) + "\""));
    CHECK_THAT(summary, Catch::Contains("\"board\": \"signal-test\""));
    // The devices were read: depth frames and IMU samples came through the drivers.
    CHECK_THAT(summary,
               !Catch::Contains("\"depth_frames\": 0,") && !Catch::Contains("\"imu_samples\": 0,"));
    CHECK_THAT(read_text(out + "/map.yaml"), Catch::Contains("map.pgm"));
    CHECK(read_text(out + "/map.pgm").rfind("P5", 0) == 0);
    CHECK(read_text(out + "/trajectory.tum") != "<missing>");
  }
}
