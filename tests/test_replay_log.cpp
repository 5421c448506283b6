// The replay log format and its reader (platform/replay): the CRC against the standard check
// value, a synthetic log read back, and the defined outcomes for a cut-off tail, a flipped byte,
// an unknown record type, another header and a full recording ring. Offsets and record numbers in
// the expected messages follow from the synthetic log's layout (5 metadata records, then 8 records
// per tick).
#include <catch2/catch.hpp>
#include <cinttypes>
#include <cstdio>

#include "platform/replay/crc32c.hpp"
#include "platform/replay/log_reader.hpp"
#include "platform/replay/record_ring.hpp"

using namespace sae;
using namespace sae::replay;

namespace {

constexpr std::size_t kMetadataRecords = 5;
constexpr std::size_t kRecordsPerTick = 8;

struct SyntheticLog {
  std::vector<std::uint8_t> bytes;
  std::vector<std::size_t> offsets;  // of every record
};

class LogBuilder {
 public:
  LogBuilder() {
    REQUIRE(ring_.reserve(1u << 20));
    std::uint8_t header[kLogHeaderBytes];
    write_log_header(header);
    log_.bytes.assign(header, header + kLogHeaderBytes);
  }
  template <class R>
  void add(R record) {
    log_.offsets.push_back(log_.bytes.size());
    REQUIRE(ring_.write(record));
    ring_.drain_to(log_.bytes);
  }
  SyntheticLog& log() { return log_; }

 private:
  RecordRing ring_;
  SyntheticLog log_;
};

hal::DepthFrame depth_frame(float first) {
  hal::DepthFrame f;
  f.allocate(hal::DepthIntrinsics{4, 2, 2.0, 2.0, 1.5, 0.5});
  for (std::size_t i = 0; i < f.depth_m.size(); ++i) f.depth_m[i] = first + static_cast<float>(i);
  f.stamp_ns = 5;
  f.sequence = 9;
  return f;
}

SyntheticLog make_log(int ticks) {
  LogBuilder b;
  b.add(BuildRecord{"abc", "g++", "x86_64", "-O2"});
  b.add(ConfigRecord{"engine.control_rate_hz = 10\n"});
  MissionRecord mission;
  mission.strategy = "route";
  mission.waypoints = {{0.0, 0.0}, {1.5, -2.0}};
  b.add(mission);
  DevicesRecord devices;
  devices.depth.intrinsics = {4, 2, 2.0, 2.0, 1.5, 0.5};
  devices.stereo.intrinsics = {4, 2, 2.0, 2.0, 1.5, 0.5};
  b.add(devices);
  b.add(RunRecord{7, "generated:1", "sim", 1.0, 30.0, ""});
  for (int t = 1; t <= ticks; ++t) {
    b.add(ClockNowRecord{t * 100'000'000ll});
    hal::ImuSample samples[2];
    samples[1].gyro_rad_s[2] = 0.25 * t;
    ImuReadRecord imu;
    imu.capacity = 64;
    imu.count = 2;
    imu.samples = samples;
    imu.samples_capacity = 2;
    b.add(imu);
    OdometryReadRecord odometry;
    odometry.odometry.left_wheel_m = 0.1 * t;
    b.add(odometry);
    hal::DepthFrame frame = depth_frame(static_cast<float>(t));
    b.add(DepthReadRecord{0, &frame});
    b.add(BumperRecord{0});
    b.add(CommandRecord{{0.2, -0.1}});
    b.add(ClockNowRecord{t * 100'000'000ll + 1});
    TickEndRecord end;
    end.end.tick = static_cast<std::uint64_t>(t);
    end.end.output_hash = 0x1234 + static_cast<std::uint64_t>(t);
    b.add(end);
  }
  return b.log();
}

std::size_t record_of(int tick, std::size_t k) {
  return kMetadataRecords + kRecordsPerTick * static_cast<std::size_t>(tick - 1) + k;
}

bool starts_with(const std::string& s, const std::string& prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

}  // namespace

TEST_CASE("CRC-32C gives the standard check value") {
  CHECK(crc32c("123456789", 9) == 0xE3069283u);
  CHECK(crc32c("", 0) == 0u);
  // Continuing a CRC over a split input gives the CRC of the whole.
  CHECK(crc32c_update(crc32c("1234", 4), "56789", 5) == 0xE3069283u);
}

TEST_CASE("the schema text lists every record type and field, and the header carries its hash") {
  const std::string& text = schema_text();
  for (const char* name :
       {"build", "config", "mission", "devices", "run", "clock_now", "clock_sleep", "imu_read",
        "odometry_read", "depth_read", "stereo_read", "bumper", "command", "tick_end", "dropped"})
    CHECK(text.find(std::string(" ") + name + " {") != std::string::npos);
  CHECK(text.find("u64 motion_hash;") != std::string::npos);
  CHECK(text.find("u32+(i64 stamp_ns;f64 gyro_x;") != std::string::npos);
  std::uint8_t header[kLogHeaderBytes];
  write_log_header(header);
  std::uint64_t stored = 0;
  for (int i = 7; i >= 0; --i) stored = (stored << 8) | header[12 + i];
  CHECK(stored == schema_hash());
}

TEST_CASE("a log reads back: metadata, one index entry per tick record, payloads") {
  SyntheticLog s = make_log(3);
  LogReader log;
  REQUIRE(log.open(s.bytes, "t.log"));
  CHECK(log.complete());
  CHECK(log.complete_ticks() == 3);
  CHECK(log.entries().size() == 3 * kRecordsPerTick);
  CHECK(log.metadata().mission.strategy == "route");
  REQUIRE(log.metadata().mission.waypoints.size() == 2);
  CHECK(log.metadata().mission.waypoints[1].y == -2.0);
  CHECK(log.metadata().run.world == "generated:1");
  CHECK(log.metadata().devices.depth.intrinsics.width_px == 4);
  const LogEntry& depth = log.entries()[kRecordsPerTick + 3];  // tick 2
  CHECK(depth.tick == 2);
  CHECK(depth.offset == s.offsets[record_of(2, 3)]);
  hal::DepthFrame frame;
  frame.allocate(log.metadata().devices.depth.intrinsics);
  DepthReadRecord r{1, &frame};
  REQUIRE(log.decode(depth, r));
  CHECK(r.result == 0);
  CHECK(frame.depth_m[7] == 9.0f);
  CHECK(frame.sequence == 9);
  TickEndRecord end;
  REQUIRE(log.decode(log.entries()[log.tick_end_entry(3)], end));
  CHECK(end.end.output_hash == 0x1237);
}

TEST_CASE("a cut-off log is read up to its last complete tick, naming the byte offset") {
  const SyntheticLog s = make_log(3);
  const std::size_t record = s.offsets[record_of(3, 3)];  // tick 3's depth record
  for (const std::size_t cut : {record + 3, record + 20, s.bytes.size() - 1}) {
    LogReader log;
    REQUIRE(log.open(std::vector<std::uint8_t>(s.bytes.begin(), s.bytes.begin() + cut), "t.log"));
    CHECK(log.truncated());
    CHECK(!log.complete());
    const bool in_last_record = cut == s.bytes.size() - 1;
    CHECK(log.truncated_at() == (in_last_record ? s.offsets.back() : record));
    CHECK(log.truncated_in_tick() == 3);
    CHECK(log.complete_ticks() == 2);
    CHECK(log.entries().size() == 2 * kRecordsPerTick);
  }
}

TEST_CASE("a flipped byte is refused naming the record, its byte offset and its tick") {
  const SyntheticLog s = make_log(3);
  const std::size_t record = s.offsets[record_of(2, 2)];  // tick 2's odometry
  const std::string where = "t.log: record " + std::to_string(record_of(2, 2)) +
                            " (odometry_read) at byte " + std::to_string(record) + ", tick 2: ";
  SECTION("in the payload") {
    std::vector<std::uint8_t> bytes = s.bytes;
    bytes[record + kRecordHeaderBytes + 3] ^= 0x10;
    LogReader log;
    const Status st = log.open(bytes, "t.log");
    REQUIRE(!st);
    INFO(st.message());
    CHECK(starts_with(st.message(), where + "CRC-32C 0x"));
    CHECK(st.message().find(" computed: the record is corrupted") != std::string::npos);
  }
  SECTION("in the length") {
    std::vector<std::uint8_t> bytes = s.bytes;
    bytes[record + 5] ^= 0x01;
    LogReader log;
    const Status st = log.open(bytes, "t.log");
    REQUIRE(!st);
    INFO(st.message());
    CHECK(starts_with(st.message(), "t.log: record " + std::to_string(record_of(2, 2)) +
                                        " at byte " + std::to_string(record) +
                                        ", tick 2: corrupted record header (type 0x0013, length " +
                                        std::to_string(25 + 256) + ","));
  }
  SECTION("in the header") {
    std::vector<std::uint8_t> bytes = s.bytes;
    bytes[0] = 'X';
    LogReader log;
    CHECK(log.open(bytes, "t.log").message() ==
          "t.log: not a sae replay log (no SAELOG header at byte 0)");
    bytes = s.bytes;
    bytes[8] = 2;
    CHECK(log.open(bytes, "t.log").message() ==
          "t.log: log format version 2 at byte 8; this build reads version 1");
    bytes = s.bytes;
    bytes[12] ^= 0xFF;
    const std::string m = log.open(bytes, "t.log").message();
    CHECK(starts_with(m, "t.log: log schema 0x"));
    CHECK(m.find("at byte 12 differs from this build's 0x") != std::string::npos);
  }
}

TEST_CASE("a record of an unknown type is skipped and counted") {
  const SyntheticLog s = make_log(3);
  // A type-999 record with a correct header check and CRC, between tick 1 and tick 2.
  std::vector<std::uint8_t> unknown = {0xE7, 0x03, 0, 0, 5, 0, 0, 0, 'h', 'e', 'l', 'l', 'o'};
  const std::uint8_t checked[6] = {unknown[0], unknown[1], unknown[4],
                                   unknown[5], unknown[6], unknown[7]};
  const std::uint32_t check = crc32c(checked, 6);
  unknown[2] = static_cast<std::uint8_t>(check);
  unknown[3] = static_cast<std::uint8_t>(check >> 8);
  const std::uint32_t crc = crc32c(unknown.data(), unknown.size());
  for (int i = 0; i < 4; ++i) unknown.push_back(static_cast<std::uint8_t>(crc >> (8 * i)));
  std::vector<std::uint8_t> bytes = s.bytes;
  const auto at = static_cast<std::ptrdiff_t>(s.offsets[record_of(2, 0)]);
  bytes.insert(bytes.begin() + at, unknown.begin(), unknown.end());
  LogReader log;
  REQUIRE(log.open(bytes, "t.log"));
  CHECK(log.unknown_records() == 1);
  CHECK(log.complete());
  CHECK(log.complete_ticks() == 3);
  CHECK(log.entries().size() == 3 * kRecordsPerTick);
}

TEST_CASE("a full ring drops whole records and marks the gap; the reader stops before it") {
  RecordRing ring;
  REQUIRE(ring.reserve(4096));
  hal::DepthFrame big;
  big.allocate(hal::DepthIntrinsics{100, 4, 1, 1, 1, 1});  // 1600 bytes of depth
  DepthReadRecord depth{0, &big};
  CHECK(ring.write(depth));
  CHECK(ring.write(depth));
  CHECK(!ring.write(depth));  // a third does not fit: dropped, never blocking
  CHECK(ring.dropped_records() == 1);
  std::vector<std::uint8_t> drained;
  ring.drain_to(drained);
  CHECK(ring.used_bytes() == 0);
  ClockNowRecord now{1};
  CHECK(ring.write(now));  // preceded by the marker
  const std::size_t before = drained.size();
  ring.drain_to(drained);
  CHECK(drained.size() - before ==
        RecordRing::dropped_record_bytes() + kRecordHeaderBytes + 8 + kRecordTrailerBytes);
  CHECK(drained[before] == static_cast<std::uint8_t>(RecordType::dropped));

  // In a log: tick 1 whole, then the marker in tick 2; only tick 1 is replayable.
  SyntheticLog s = make_log(2);
  std::vector<std::uint8_t> bytes = s.bytes;
  RecordRing marker_ring;
  REQUIRE(marker_ring.reserve(4096));
  DroppedRecord dropped{3, 600};
  REQUIRE(marker_ring.write(dropped));
  std::vector<std::uint8_t> marker;
  marker_ring.drain_to(marker);
  const auto at = static_cast<std::ptrdiff_t>(s.offsets[record_of(2, 2)]);
  bytes.insert(bytes.begin() + at, marker.begin(), marker.end());
  LogReader log;
  REQUIRE(log.open(bytes, "t.log"));
  CHECK(log.dropped_at_tick() == 2);
  CHECK(log.dropped_records() == 3);
  CHECK(!log.complete());
  CHECK(log.complete_ticks() == 1);
  CHECK(log.entries().size() == kRecordsPerTick);
}
