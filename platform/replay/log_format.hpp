#pragma once
// The replay log: what one run read from its HAL, in call order, and what each tick decided.
//
//   header   8 bytes magic "SAELOG\r\n", u32 format version, u64 schema hash
//   record   u16 type, u16 header check (low half of the CRC-32C of type and length),
//            u32 payload length, payload, u32 CRC-32C of everything before it in the record
//
// All values little-endian, field by field (never a struct copy). Every record's layout is
// written once below, as a visit() over its fields; the writer, the reader, the size computation
// and the schema text all go through it, and the schema hash is the CRC-32C of that text (every
// field's name and type, record by record), so any change to a layout changes the hash and an
// old log is refused instead of misread. Readers skip record types they do not know.
//
// A run's log: the metadata records (build, config, mission, devices, run) first, then per tick
// every HAL call in order (clock_now, clock_sleep, imu_read, odometry_read, depth_read,
// stereo_read, bumper, command) and the tick's end (tick_end). `dropped` marks records the
// recorder's ring had no room for.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "engine/tick_record.hpp"
#include "hal/hal.hpp"

namespace sae::replay {

constexpr char kLogMagic[8] = {'S', 'A', 'E', 'L', 'O', 'G', '\r', '\n'};
constexpr std::uint32_t kLogVersion = 1;
constexpr std::size_t kLogHeaderBytes = 8 + 4 + 8;
constexpr std::size_t kRecordHeaderBytes = 8;
constexpr std::size_t kRecordTrailerBytes = 4;
// A length above this is corruption, not a record (the largest real one is a stereo pair).
constexpr std::uint32_t kMaxPayloadBytes = 64u << 20;

enum class RecordType : std::uint16_t {
  build = 1,
  config = 2,
  mission = 3,
  devices = 4,
  run = 5,
  clock_now = 16,
  clock_sleep = 17,
  imu_read = 18,
  odometry_read = 19,
  depth_read = 20,
  stereo_read = 21,
  bumper = 22,
  command = 23,
  tick_end = 32,
  dropped = 48,
};
// "depth_read", ..., or "unknown" for a type this build does not know.
const char* record_type_name(std::uint16_t type);
bool is_known_record_type(std::uint16_t type);
// The schema text (every record's fields, in order) and its hash, written in the header.
const std::string& schema_text();
std::uint64_t schema_hash();
// The file header: magic, this version, this schema hash.
void write_log_header(std::uint8_t (&out)[kLogHeaderBytes]);

// --- Record payloads -------------------------------------------------------------------------

struct BuildRecord {
  std::string commit, compiler, target, flags;
};
// The engine configuration as `key = value` lines (engine::config_text: every key, exact values).
struct ConfigRecord {
  std::string engine_config;
};
// What the tool gave the mission: strategy sae / fe / route, the sae.* settings (exact), the
// footprint the planners use, the mission's time limit, and for route the waypoints (chosen by
// the tool on the true world, so only the log can give them back).
struct MissionRecord {
  std::string strategy;
  std::string settings;
  double footprint_radius_m = 0.0;
  double time_limit_s = 0.0;
  std::vector<Point2> waypoints;
};
struct DevicesRecord {
  hal::DepthSensorInfo depth;
  hal::StereoCameraInfo stereo;
  hal::ImuInfo imu;
  hal::BaseLimits limits;
};
struct RunRecord {
  std::uint64_t seed = 0;
  std::string world;    // the simulator's world; empty on a device
  std::string backend;  // "sim", "qcs605"
  double drift = 0.0;
  double duration_s = 0.0;  // the limit given to Engine::run
  std::string board;        // a device run: the board, every key as board_keys() lists them
};
struct ClockNowRecord {
  hal::TimeNs now_ns = 0;
};
struct ClockSleepRecord {
  hal::TimeNs deadline_ns = 0;
};
// `samples` points at room for `samples_capacity` samples (the engine's batch when replaying).
struct ImuReadRecord {
  std::uint64_t capacity = 0;  // what the engine asked for
  std::uint32_t count = 0;
  hal::ImuSample* samples = nullptr;
  std::size_t samples_capacity = 0;
};
struct OdometryReadRecord {
  std::uint8_t result = 0;
  hal::WheelOdometry odometry;
};
// The frame is written only with new_data (the engine reads a frame only then).
struct DepthReadRecord {
  std::uint8_t result = 0;
  hal::DepthFrame* frame = nullptr;
};
struct StereoReadRecord {
  std::uint8_t result = 0;
  hal::StereoFrame* frame = nullptr;
};
struct BumperRecord {
  std::uint8_t pressed = 0;
};
struct CommandRecord {
  hal::VelocityCommand command;
};
struct TickEndRecord {
  engine::TickEnd end;
};
struct DroppedRecord {
  std::uint64_t records = 0;
  std::uint64_t bytes = 0;
};

// --- Layouts -----------------------------------------------------------------------------------
// A visitor V has u8, u32, i32, u64, i64, f64 (name, value&), text(name, std::string&),
// points(name, std::vector<Point2>&), floats(name, std::vector<float>&, count),
// bytes(name, std::vector<std::uint8_t>&, count), imu_samples(name, samples, count, capacity),
// and `static constexpr bool kSchema` (true when only the field list is wanted: every optional
// part is then visited once).

template <class V>
void visit_pose(V& v, const char* name, Pose2& p) {
  v.f64(name, p.x);
  v.f64("y", p.y);
  v.f64("yaw", p.yaw);
}

template <class V>
void visit(V& v, BuildRecord& r) {
  v.text("commit", r.commit);
  v.text("compiler", r.compiler);
  v.text("target", r.target);
  v.text("flags", r.flags);
}
template <class V>
void visit(V& v, ConfigRecord& r) {
  v.text("engine_config", r.engine_config);
}
template <class V>
void visit(V& v, MissionRecord& r) {
  v.text("strategy", r.strategy);
  v.text("settings", r.settings);
  v.f64("footprint_radius_m", r.footprint_radius_m);
  v.f64("time_limit_s", r.time_limit_s);
  v.points("waypoints", r.waypoints);
}
template <class V>
void visit(V& v, DevicesRecord& r) {
  hal::DepthIntrinsics& d = r.depth.intrinsics;
  v.i32("depth.width_px", d.width_px);
  v.i32("depth.height_px", d.height_px);
  v.f64("depth.fx_px", d.fx_px);
  v.f64("depth.fy_px", d.fy_px);
  v.f64("depth.cx_px", d.cx_px);
  v.f64("depth.cy_px", d.cy_px);
  v.f64("depth.min_range_m", r.depth.min_range_m);
  v.f64("depth.max_range_m", r.depth.max_range_m);
  visit_pose(v, "depth.mount.x", r.depth.mount);
  v.f64("depth.frame_rate_hz", r.depth.frame_rate_hz);
  hal::CameraIntrinsics& c = r.stereo.intrinsics;
  v.i32("stereo.width_px", c.width_px);
  v.i32("stereo.height_px", c.height_px);
  v.f64("stereo.fx_px", c.fx_px);
  v.f64("stereo.fy_px", c.fy_px);
  v.f64("stereo.cx_px", c.cx_px);
  v.f64("stereo.cy_px", c.cy_px);
  v.f64("stereo.baseline_m", r.stereo.baseline_m);
  visit_pose(v, "stereo.mount.x", r.stereo.mount);
  v.f64("stereo.frame_rate_hz", r.stereo.frame_rate_hz);
  v.f64("imu.sample_rate_hz", r.imu.sample_rate_hz);
  v.f64("limits.max_linear_m_s", r.limits.max_linear_m_s);
  v.f64("limits.max_angular_rad_s", r.limits.max_angular_rad_s);
  v.f64("limits.max_linear_accel_m_s2", r.limits.max_linear_accel_m_s2);
  v.f64("limits.max_angular_accel_rad_s2", r.limits.max_angular_accel_rad_s2);
  v.f64("limits.wheel_base_m", r.limits.wheel_base_m);
  v.f64("limits.footprint_radius_m", r.limits.footprint_radius_m);
}
template <class V>
void visit(V& v, RunRecord& r) {
  v.u64("seed", r.seed);
  v.text("world", r.world);
  v.text("backend", r.backend);
  v.f64("drift", r.drift);
  v.f64("duration_s", r.duration_s);
  v.text("board", r.board);
}
template <class V>
void visit(V& v, ClockNowRecord& r) {
  v.i64("now_ns", r.now_ns);
}
template <class V>
void visit(V& v, ClockSleepRecord& r) {
  v.i64("deadline_ns", r.deadline_ns);
}
template <class V>
void visit(V& v, ImuReadRecord& r) {
  v.u64("capacity", r.capacity);
  v.imu_samples("samples", r.samples, r.count, r.samples_capacity);
}
template <class V>
void visit_imu_sample(V& v, hal::ImuSample& s) {
  v.i64("stamp_ns", s.stamp_ns);
  v.f64("gyro_x", s.gyro_rad_s[0]);
  v.f64("gyro_y", s.gyro_rad_s[1]);
  v.f64("gyro_z", s.gyro_rad_s[2]);
  v.f64("accel_x", s.accel_m_s2[0]);
  v.f64("accel_y", s.accel_m_s2[1]);
  v.f64("accel_z", s.accel_m_s2[2]);
}
template <class V>
void visit(V& v, OdometryReadRecord& r) {
  v.u8("result", r.result);
  v.i64("stamp_ns", r.odometry.stamp_ns);
  v.f64("left_wheel_m", r.odometry.left_wheel_m);
  v.f64("right_wheel_m", r.odometry.right_wheel_m);
}
// A frame read: the result, then, with new data only (the engine reads a frame only then), the
// frame's stamp, sequence and size; false when nothing more of the frame is written.
template <class V, class Frame>
bool visit_frame_head(V& v, std::uint8_t& result, Frame* frame) {
  v.u8("result", result);
  if (!V::kSchema && result != static_cast<std::uint8_t>(hal::ReadResult::new_data)) return false;
  v.i64("stamp_ns", frame->stamp_ns);
  v.u32("sequence", frame->sequence);
  v.i32("width_px", frame->width_px);
  v.i32("height_px", frame->height_px);
  return true;
}
template <class V>
void visit(V& v, DepthReadRecord& r) {
  if (!visit_frame_head(v, r.result, r.frame)) return;
  v.floats("depth_m", r.frame->depth_m, r.frame->pixel_count());
}
template <class V>
void visit(V& v, StereoReadRecord& r) {
  if (!visit_frame_head(v, r.result, r.frame)) return;
  hal::StereoFrame& f = *r.frame;
  v.f64("exposure", f.exposure);
  v.bytes("left", f.left, f.pixel_count());
  v.bytes("right", f.right, f.pixel_count());
}
template <class V>
void visit(V& v, BumperRecord& r) {
  v.u8("pressed", r.pressed);
}
template <class V>
void visit(V& v, CommandRecord& r) {
  v.f64("linear_m_s", r.command.linear_m_s);
  v.f64("angular_rad_s", r.command.angular_rad_s);
}
template <class V>
void visit(V& v, TickEndRecord& r) {
  engine::TickEnd& e = r.end;
  v.u64("tick", e.tick);
  v.i64("now_ns", e.now_ns);
  v.u8("engine_state", e.engine_state);
  v.u8("mission_state", e.mission_state);
  v.f64("linear_m_s", e.linear_m_s);
  v.f64("angular_rad_s", e.angular_rad_s);
  v.u64("output_hash", e.output_hash);
  v.u64("perception_hash", e.perception_hash);
  v.u64("grid_hash", e.grid_hash);
  v.u64("slam_hash", e.slam_hash);
  v.u64("mission_hash", e.mission_hash);
  v.u64("motion_hash", e.motion_hash);
}
template <class V>
void visit(V& v, DroppedRecord& r) {
  v.u64("records", r.records);
  v.u64("bytes", r.bytes);
}

// Everything a log says about its run before the first tick.
struct LogMetadata {
  BuildRecord build;
  ConfigRecord config;
  MissionRecord mission;
  DevicesRecord devices;
  RunRecord run;
};
// Calls `f` on each metadata record, in the order a log holds them.
template <class F>
void for_each_record(LogMetadata& metadata, F&& f) {
  f(metadata.build);
  f(metadata.config);
  f(metadata.mission);
  f(metadata.devices);
  f(metadata.run);
}
// This build's commit (at configure time), compiler, target and flags.
BuildRecord this_build();

// The record type of each payload struct.
constexpr RecordType type_of(const BuildRecord&) { return RecordType::build; }
constexpr RecordType type_of(const ConfigRecord&) { return RecordType::config; }
constexpr RecordType type_of(const MissionRecord&) { return RecordType::mission; }
constexpr RecordType type_of(const DevicesRecord&) { return RecordType::devices; }
constexpr RecordType type_of(const RunRecord&) { return RecordType::run; }
constexpr RecordType type_of(const ClockNowRecord&) { return RecordType::clock_now; }
constexpr RecordType type_of(const ClockSleepRecord&) { return RecordType::clock_sleep; }
constexpr RecordType type_of(const ImuReadRecord&) { return RecordType::imu_read; }
constexpr RecordType type_of(const OdometryReadRecord&) { return RecordType::odometry_read; }
constexpr RecordType type_of(const DepthReadRecord&) { return RecordType::depth_read; }
constexpr RecordType type_of(const StereoReadRecord&) { return RecordType::stereo_read; }
constexpr RecordType type_of(const BumperRecord&) { return RecordType::bumper; }
constexpr RecordType type_of(const CommandRecord&) { return RecordType::command; }
constexpr RecordType type_of(const TickEndRecord&) { return RecordType::tick_end; }
constexpr RecordType type_of(const DroppedRecord&) { return RecordType::dropped; }

// Payload bytes of a record (the size visitor).
struct SizeVisitor {
  static constexpr bool kSchema = false;
  std::size_t size = 0;
  void u8(const char*, std::uint8_t&) { size += 1; }
  void u32(const char*, std::uint32_t&) { size += 4; }
  void i32(const char*, std::int32_t&) { size += 4; }
  void u64(const char*, std::uint64_t&) { size += 8; }
  void i64(const char*, std::int64_t&) { size += 8; }
  void f64(const char*, double&) { size += 8; }
  void text(const char*, std::string& s) { size += 4 + s.size(); }
  void points(const char*, std::vector<Point2>& p) { size += 4 + 16 * p.size(); }
  void floats(const char*, std::vector<float>&, std::size_t count) { size += 4 + 4 * count; }
  void bytes(const char*, std::vector<std::uint8_t>&, std::size_t count) { size += 4 + count; }
  void imu_samples(const char*, hal::ImuSample*, std::uint32_t& count, std::size_t) {
    SizeVisitor one;
    hal::ImuSample sample;
    visit_imu_sample(one, sample);
    size += 4 + one.size * static_cast<std::size_t>(count);
  }
};
template <class R>
std::size_t payload_size(R& record) {
  SizeVisitor v;
  visit(v, record);
  return v.size;
}

}  // namespace sae::replay
