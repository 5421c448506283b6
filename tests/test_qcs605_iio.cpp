// The IIO IMU against a sysfs tree in a temporary folder and a FIFO standing for
// /dev/iio:deviceN: discovery by name, scan elements from _type / _index, natural alignment,
// big-endian 12-bit signed values with a shift, padding, scale and mount matrices, the order of
// the sysfs writes (timestamp clock before the buffer is enabled).
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>

#include "platform/qcs605/iio_imu.hpp"
#include "platform/qcs605/iio_scan.hpp"
#include "tests/qcs605/board_devices.hpp"
#include "tests/qcs605/fake_kernel.hpp"

using namespace sae;
using qcs605::IioChannelType;
using qcs605::IioScanChannel;

TEST_CASE("scan element types are parsed field by field, and bad ones named") {
  IioChannelType t;
  REQUIRE(qcs605::parse_iio_type("be:s12/16>>4\n", t));
  CHECK(t.big_endian);
  CHECK(t.is_signed);
  CHECK(t.bits == 12);
  CHECK(t.storage_bits == 16);
  CHECK(t.shift == 4);
  CHECK(t.repeat == 1);
  REQUIRE(qcs605::parse_iio_type("le:u10/32X3>>0", t));
  CHECK_FALSE(t.big_endian);
  CHECK_FALSE(t.is_signed);
  CHECK(t.repeat == 3);
  for (const char* bad : {"xe:s12/16>>4", "le:s12/24>>0", "le:s16/16>>4", "le:s12/16", "le:q8/8>>0",
                          "le:s12/16>>4 junk"}) {
    const Status s = qcs605::parse_iio_type(bad, t);
    CHECK_FALSE(s);
    CHECK_THAT(s.message(), Catch::Contains(bad));
  }
}

TEST_CASE("elements sit at multiples of their storage size and the scan pads to the largest") {
  // By hand: u8 at 0; s16 -> 2 (1 padding byte); s32 -> 4; u8 -> 8; s64 -> 16; 24 bytes.
  // The channels arrive out of index order and are sorted first.
  std::vector<IioScanChannel> channels(5);
  const char* types[] = {"le:s64/64>>0", "le:u8/8>>0", "le:s16/16>>0", "le:s32/32>>0",
                         "le:u8/8>>0"};
  const int indices[] = {4, 0, 1, 2, 3};
  for (int i = 0; i < 5; ++i) {
    channels[i].name = "c" + std::to_string(indices[i]);
    channels[i].index = indices[i];
    REQUIRE(qcs605::parse_iio_type(types[i], channels[i].type));
  }
  CHECK(qcs605::layout_iio_scan(channels) == 24);
  CHECK(channels[0].offset_bytes == 0);
  CHECK(channels[1].offset_bytes == 2);
  CHECK(channels[2].offset_bytes == 4);
  CHECK(channels[3].offset_bytes == 8);
  CHECK(channels[4].offset_bytes == 16);
  // Three s16 and one u8: 7 bytes, padded to 8.
  std::vector<IioScanChannel> small(4);
  for (int i = 0; i < 4; ++i) {
    small[i].index = i;
    REQUIRE(qcs605::parse_iio_type(i < 3 ? "le:s16/16>>0" : "le:u8/8>>0", small[i].type));
  }
  CHECK(qcs605::layout_iio_scan(small) == 8);
}

TEST_CASE("elements decode with endianness, shift, mask and sign extension") {
  IioChannelType t;
  REQUIRE(qcs605::parse_iio_type("be:s12/16>>4", t));
  // -5 in 12 bits is 0xFFB; shifted left by 4 with noise 0xF in the low bits: 0xFFBF.
  const std::uint8_t minus_five[] = {0xFF, 0xBF};
  CHECK(qcs605::decode_iio_element(minus_five, t) == -5);
  const std::uint8_t plus_2047[] = {0x7F, 0xF0};  // 0x7FF << 4
  CHECK(qcs605::decode_iio_element(plus_2047, t) == 2047);
  const std::uint8_t minus_2048[] = {0x80, 0x00};
  CHECK(qcs605::decode_iio_element(minus_2048, t) == -2048);
  REQUIRE(qcs605::parse_iio_type("le:u12/16>>0", t));
  const std::uint8_t high_bits_set[] = {0xFF, 0xFF};  // the top 4 bits are not the value's
  CHECK(qcs605::decode_iio_element(high_bits_set, t) == 0xFFF);
  REQUIRE(qcs605::parse_iio_type("le:s64/64>>0", t));
  const std::uint8_t stamp[] = {0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x08};
  CHECK(qcs605::decode_iio_element(stamp, t) == 0x0807060504030201);
}

namespace {

// A BMI160-like device as the kernel shows it: gyro big-endian 12-bit in 16 with a shift of 4,
// accelerometer little-endian 16-bit, a temperature channel the driver must switch off, the
// 64-bit timestamp last. Another IIO device (a magnetometer) sits beside it.
struct ImuTree {
  test::TemporaryFolder folder;
  test::FakeIioDevice imu{folder, "iio:device1"};
  std::string device = imu.sysfs_dir();
  std::string fifo = imu.fifo_path();

  ImuTree() {
    test::FakeIioDevice(folder, "iio:device0").attribute("name", "ak8975");
    imu.attribute("name", "bmi160");
    imu.attribute("buffer/enable", "1");  // left enabled by an earlier run
    imu.attribute("buffer/length", "2");
    imu.attribute("current_timestamp_clock", "realtime");
    imu.attribute("sampling_frequency", "100");
    imu.attribute("in_anglvel_scale", "0.001000");
    imu.attribute("in_accel_scale", "0.000598");
    imu.attribute("in_anglvel_mount_matrix", "0, -1, 0; 1, 0, 0; 0, 0, 1");
    const char* axes[] = {"x", "y", "z"};
    for (int i = 0; i < 3; ++i) {
      imu.element(std::string("anglvel_") + axes[i], i, "be:s12/16>>4", true);
      imu.element(std::string("accel_") + axes[i], 3 + i, "le:s16/16>>0", true);
    }
    imu.element("temp", 6, "le:s16/16>>0", true);
    imu.element("timestamp", 7, "le:s64/64>>0", true);
    REQUIRE(imu.make_fifo());
  }
  qcs605::IioImuOptions options() const {
    qcs605::IioImuOptions o;
    o.device_name = "bmi160";
    o.dev_dir = folder.path() + "/dev";
    o.sample_rate_hz = 200.0;
    o.kernel_buffer_samples = 64;
    o.queue_capacity = 8;
    o.mount = {1, 0, 0, 0, -1, 0, 0, 0, -1};  // upside down: x stays, y and z flip
    return o;
  }
};

// One 24-byte scan: gyro x y z at 0, 2, 4 (big-endian, value << 4), accel at 6, 8, 10, 4 bytes
// of padding, the timestamp at 16.
std::vector<std::uint8_t> scan(int gx, int gy, int gz, int ax, int ay, int az,
                               std::int64_t stamp_ns) {
  std::vector<std::uint8_t> s(24, 0xEE);  // padding bytes hold junk the driver must ignore
  const int gyro[] = {gx, gy, gz};
  for (int i = 0; i < 3; ++i) {
    const unsigned word = ((static_cast<unsigned>(gyro[i]) & 0xFFFu) << 4) | 0x9u;
    s[2 * i] = static_cast<std::uint8_t>(word >> 8);
    s[2 * i + 1] = static_cast<std::uint8_t>(word & 0xFF);
  }
  const int accel[] = {ax, ay, az};
  for (int i = 0; i < 3; ++i) {
    const auto word = static_cast<std::uint16_t>(accel[i]);
    s[6 + 2 * i] = static_cast<std::uint8_t>(word & 0xFF);
    s[7 + 2 * i] = static_cast<std::uint8_t>(word >> 8);
  }
  for (int i = 0; i < 8; ++i)
    s[16 + i] = static_cast<std::uint8_t>((static_cast<std::uint64_t>(stamp_ns) >> (8 * i)) & 0xFF);
  return s;
}

std::size_t index_of(const std::vector<std::string>& log, const std::string& entry) {
  const auto it = std::find(log.begin(), log.end(), entry);
  return it == log.end() ? log.size() : static_cast<std::size_t>(it - log.begin());
}

}  // namespace

TEST_CASE("the IMU is found by name, set up in order and its samples scaled and rotated") {
  ImuTree tree;
  test::FakeKernel kernel(tree.folder.path() + "/sys");
  qcs605::IioImu imu(kernel);
  REQUIRE(imu.open(tree.options()));
  CHECK(imu.device_folder() == "bus/iio/devices/iio:device1");
  CHECK(imu.scan_bytes() == 24);

  // The order of the set-up, from the log of sysfs writes.
  const std::string d = "bus/iio/devices/iio:device1/";
  const auto& log = kernel.sysfs_writes;
  REQUIRE_FALSE(log.empty());
  CHECK(log.front() == d + "buffer/enable=0");
  const std::size_t enable = index_of(log, d + "buffer/enable=1");
  REQUIRE(enable < log.size());
  CHECK(enable == log.size() - 1);
  CHECK(index_of(log, d + "current_timestamp_clock=monotonic\n") < enable);
  CHECK(index_of(log, d + "buffer/length=64") < enable);
  CHECK(index_of(log, d + "scan_elements/in_temp_en=0") < enable);
  CHECK(index_of(log, d + "scan_elements/in_timestamp_en=1") < enable);
  CHECK(index_of(log, d + "scan_elements/in_anglvel_x_en=1") < enable);
  CHECK(index_of(log, d + "sampling_frequency=200") < enable);
  CHECK(tree.folder.read(tree.device + "/current_timestamp_clock") == "monotonic\n");

  const int writer = ::open(tree.fifo.c_str(), O_WRONLY | O_NONBLOCK);
  REQUIRE(writer >= 0);
  hal::ImuSample samples[8];
  CHECK(imu.read(samples, 8) == 0);

  // Gyro raw (-5, 100, -2048) * 0.001 = (-0.005, 0.1, -2.048) rad/s; the kernel's mount matrix
  // (x' = -y, y' = x) gives (-0.1, -0.005, -2.048); the board's (y, z flipped) gives
  // (-0.1, 0.005, 2.048). Accel raw (1000, -1000, 16384) * 0.000598 = (0.598, -0.598, 9.797632)
  // m/s2, no kernel matrix, the board's flip: (0.598, 0.598, -9.797632).
  const std::vector<std::uint8_t> first = scan(-5, 100, -2048, 1000, -1000, 16384, 1234567890123);
  // Half a scan first: nothing until the rest arrives.
  REQUIRE(::write(writer, first.data(), 10) == 10);
  CHECK(imu.read(samples, 8) == 0);
  std::vector<std::uint8_t> rest(first.begin() + 10, first.end());
  const std::vector<std::uint8_t> second = scan(1, 2, 3, 4, 5, 6, 1234567890123 + 5000000);
  rest.insert(rest.end(), second.begin(), second.end());
  REQUIRE(::write(writer, rest.data(), rest.size()) == static_cast<ssize_t>(rest.size()));
  REQUIRE(imu.read(samples, 8) == 2);
  CHECK(samples[0].stamp_ns == 1234567890123);
  CHECK(samples[0].gyro_rad_s[0] == Approx(-0.1));
  CHECK(samples[0].gyro_rad_s[1] == Approx(0.005));
  CHECK(samples[0].gyro_rad_s[2] == Approx(2.048));
  CHECK(samples[0].accel_m_s2[0] == Approx(0.598));
  CHECK(samples[0].accel_m_s2[1] == Approx(0.598));
  CHECK(samples[0].accel_m_s2[2] == Approx(-9.797632));
  CHECK(samples[1].stamp_ns == 1234567890123 + 5000000);
  // Gyro (1, 2, 3) mrad/s -> kernel (-2, 1, 3) -> board (-2, -1, -3).
  CHECK(samples[1].gyro_rad_s[0] == Approx(-0.002));
  CHECK(samples[1].gyro_rad_s[1] == Approx(-0.001));
  CHECK(samples[1].gyro_rad_s[2] == Approx(-0.003));

  // A sample stamped before the last is dropped and counted.
  const std::vector<std::uint8_t> late = scan(0, 0, 0, 0, 0, 0, 1000);
  REQUIRE(::write(writer, late.data(), late.size()) == 24);
  CHECK(imu.read(samples, 8) == 0);
  CHECK(imu.counters().rejected_stamp == 1);
  ::close(writer);

  imu.close();
  CHECK(tree.folder.read(tree.device + "/buffer/enable") == "0");
}

TEST_CASE("samples beyond the queue drop the oldest; reads hand out at most the capacity") {
  ImuTree tree;
  test::FakeKernel kernel(tree.folder.path() + "/sys");
  qcs605::IioImu imu(kernel);
  qcs605::IioImuOptions o = tree.options();
  o.queue_capacity = 3;
  REQUIRE(imu.open(o));
  const int writer = ::open(tree.fifo.c_str(), O_WRONLY | O_NONBLOCK);
  REQUIRE(writer >= 0);
  std::vector<std::uint8_t> bytes;
  for (int i = 1; i <= 5; ++i) {
    const auto s = scan(0, 0, 0, 0, 0, 0, i * 1000);
    bytes.insert(bytes.end(), s.begin(), s.end());
  }
  REQUIRE(::write(writer, bytes.data(), bytes.size()) == 120);
  hal::ImuSample samples[8];
  REQUIRE(imu.read(samples, 2) == 2);  // the three newest are queued: 3000, 4000, 5000
  CHECK(samples[0].stamp_ns == 3000);
  CHECK(samples[1].stamp_ns == 4000);
  REQUIRE(imu.read(samples, 8) == 1);
  CHECK(samples[0].stamp_ns == 5000);
  CHECK(imu.counters().dropped_overflow == 2);
  ::close(writer);
}

TEST_CASE("a missing device, channel or timestamp clock is refused with what and where") {
  ImuTree tree;
  test::FakeKernel kernel(tree.folder.path() + "/sys");
  qcs605::IioImu imu(kernel);
  qcs605::IioImuOptions o = tree.options();
  o.device_name = "lsm6dsr";
  Status s = imu.open(o);
  REQUIRE_FALSE(s);
  CHECK_THAT(s.message(), Catch::Contains("no IIO device named 'lsm6dsr'") &&
                              Catch::Contains("iio:device0 'ak8975', iio:device1 'bmi160'"));

  std::filesystem::remove(tree.folder.path() + "/" + tree.device + "/scan_elements/in_accel_y_en");
  s = imu.open(tree.options());
  REQUIRE_FALSE(s);
  CHECK_THAT(s.message(), Catch::Contains("scan elements missing: in_accel_y") &&
                              Catch::Contains("iio:device1"));

  ImuTree old_kernel;
  std::filesystem::remove(old_kernel.folder.path() + "/" + old_kernel.device +
                          "/current_timestamp_clock");
  test::FakeKernel kernel2(old_kernel.folder.path() + "/sys");
  qcs605::IioImu imu2(kernel2);
  s = imu2.open(old_kernel.options());
  REQUIRE_FALSE(s);
  CHECK_THAT(s.message(), Catch::Contains("cannot set the timestamp clock to monotonic"));
  // The buffer was never enabled.
  CHECK(index_of(kernel2.sysfs_writes, "bus/iio/devices/iio:device1/buffer/enable=1") ==
        kernel2.sysfs_writes.size());
}

TEST_CASE("the kernel's mount matrix is read as three rows of three numbers, anything else named") {
  qcs605::Matrix3 m{};
  // The form the IIO ABI documents (in_mount_matrix), blanks and a trailing newline allowed.
  REQUIRE(qcs605::parse_iio_mount_matrix("0, 1, 0; -1, 0, 0; 0, 0, 1\n", m));
  const double expected[9] = {0, 1, 0, -1, 0, 0, 0, 0, 1};
  for (int i = 0; i < 9; ++i) CHECK(m[static_cast<std::size_t>(i)] == expected[i]);
  REQUIRE(qcs605::parse_iio_mount_matrix("0.5,0,0;0,0.5,0;0,0,-1e0", m));
  CHECK(m[0] == 0.5);
  CHECK(m[8] == -1.0);
  for (const char* bad :
       {"", "1, 0, 0; 0, 1, 0", "1, 0, 0; 0, 1, 0; 0, 0", "1, 0; 0, 1, 0; 0, 0, 1, 0",
        "1, 0, 0; 0, 1, 0; 0, 0, 1; 0", "1, 0, 0; 0, 1, 0; 0, 0, x", "nan, 0, 0; 0, 1, 0; 0, 0, 1",
        "1 0 0; 0 1 0; 0 0 1", "1, 0, 0, 0; 1, 0; 0, 0, 1"}) {
    INFO(bad);
    const Status s = qcs605::parse_iio_mount_matrix(bad, m);
    REQUIRE_FALSE(s);
    CHECK(s.message().find("is not 'a, b, c; d, e, f; g, h, i'") != std::string::npos);
  }
}
