#include "platform/qcs605/board.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "hal/support/key_value_text.hpp"
#include "hal/support/number_text.hpp"

namespace sae::qcs605 {

namespace {

enum class Kind { real, count, text, cpu_list, matrix, stereo_mode, policy };

struct Key {
  const char* name;
  const char* unit;  // "" for none
  Kind kind;
  double* (*real)(BoardConfig&) = nullptr;
  std::uint64_t (*count_get)(const BoardConfig&) = nullptr;
  void (*count_set)(BoardConfig&, std::uint64_t) = nullptr;
  std::string* (*text)(BoardConfig&) = nullptr;
};

#define SAE_REAL(key, unit, field)                                 \
  Key {                                                            \
    key, unit, Kind::real, [](BoardConfig& b) { return &b.field; } \
  }
#define SAE_TEXT(key, field)                                                                \
  Key {                                                                                     \
    key, "", Kind::text, nullptr, nullptr, nullptr, [](BoardConfig& b) { return &b.field; } \
  }
#define SAE_COUNT(key, unit, field, type)                                         \
  Key {                                                                           \
    key, unit, Kind::count, nullptr,                                              \
        [](const BoardConfig& b) { return static_cast<std::uint64_t>(b.field); }, \
        [](BoardConfig& b, std::uint64_t v) { b.field = static_cast<type>(v); }   \
  }

// A camera's intrinsics (its image size and pinhole) and its mount on the base: the same keys
// under depth.* and stereo.*.
#define SAE_INTRINSICS(device, intrinsics, width_unit)                 \
  SAE_COUNT(device ".width_px", width_unit, intrinsics.width_px, int), \
      SAE_COUNT(device ".height_px", "px", intrinsics.height_px, int), \
      SAE_REAL(device ".fx_px", "px", intrinsics.fx_px),               \
      SAE_REAL(device ".fy_px", "px", intrinsics.fy_px),               \
      SAE_REAL(device ".cx_px", "px", intrinsics.cx_px),               \
      SAE_REAL(device ".cy_px", "px", intrinsics.cy_px)
#define SAE_MOUNT(device, mount)                                                            \
  SAE_REAL(device ".mount_x_m", "m", mount.x), SAE_REAL(device ".mount_y_m", "m", mount.y), \
      SAE_REAL(device ".mount_yaw_rad", "rad", mount.yaw)

const Key kKeys[] = {
    SAE_TEXT("board.name", name),
    SAE_TEXT("sysfs_root", sysfs_root),
    Key{"realtime.policy", "off | best_effort | required", Kind::policy},
    SAE_COUNT("realtime.fifo_priority", "1..99", realtime.fifo_priority, int),
    Key{"realtime.cpus", "CPU ids, comma-separated", Kind::cpu_list},
    SAE_COUNT("realtime.prefault_stack_bytes", "bytes", realtime.prefault_stack_bytes, std::size_t),

    SAE_TEXT("depth.device", depth.device),
    SAE_INTRINSICS("depth", depth.info.intrinsics, "px"),
    SAE_REAL("depth.min_range_m", "m", depth.info.min_range_m),
    SAE_REAL("depth.max_range_m", "m", depth.info.max_range_m),
    SAE_REAL("depth.frame_rate_hz", "Hz", depth.info.frame_rate_hz),
    SAE_MOUNT("depth", depth.info.mount),
    SAE_REAL("depth.depth_unit_m", "m per count", depth.depth_unit_m),
    SAE_COUNT("depth.buffers", "buffers", depth.buffers, std::uint32_t),

    Key{"stereo.mode", "two_nodes | side_by_side", Kind::stereo_mode},
    SAE_TEXT("stereo.left_device", stereo.left_device),
    SAE_TEXT("stereo.right_device", stereo.right_device),
    SAE_TEXT("stereo.device", stereo.device),
    SAE_INTRINSICS("stereo", stereo.info.intrinsics, "px (of each image)"),
    SAE_REAL("stereo.baseline_m", "m", stereo.info.baseline_m),
    SAE_REAL("stereo.frame_rate_hz", "Hz", stereo.info.frame_rate_hz),
    SAE_MOUNT("stereo", stereo.info.mount),
    SAE_REAL("stereo.pairing_tolerance_s", "s", stereo.pairing_tolerance_s),
    SAE_COUNT("stereo.buffers", "buffers", stereo.buffers, std::uint32_t),

    SAE_TEXT("imu.name", imu.device_name),
    SAE_TEXT("imu.dev_dir", imu.dev_dir),
    SAE_REAL("imu.sample_rate_hz", "Hz", imu.sample_rate_hz),
    SAE_COUNT("imu.kernel_buffer_samples", "samples", imu.kernel_buffer_samples, std::size_t),
    SAE_COUNT("imu.queue_capacity", "samples", imu.queue_capacity, std::size_t),
    Key{"imu.mount_matrix", "9 numbers, row-major, device frame to body frame", Kind::matrix},

    SAE_TEXT("base.device", base.device),
    SAE_COUNT("base.baud", "baud", base.baud, int),
    SAE_REAL("base.left_wheel_m_per_tick", "m", base.left_wheel_m_per_tick),
    SAE_REAL("base.right_wheel_m_per_tick", "m", base.right_wheel_m_per_tick),
    SAE_REAL("base.command_time_to_live_s", "s", base.command_time_to_live_s),
    SAE_REAL("base.silence_timeout_s", "s", base.silence_timeout_s),
    SAE_REAL("base.mcu_clock.max_skew_ppm", "ppm", base.mcu_clock.max_skew_ppm),
    SAE_REAL("base.mcu_clock.late_window_s", "s", base.mcu_clock.late_window_s),
    SAE_REAL("base.mcu_clock.jump_threshold_s", "s", base.mcu_clock.jump_threshold_s),
    SAE_REAL("base.mcu_clock.reset_after_s", "s", base.mcu_clock.reset_after_s),
    SAE_REAL("base.startup_timeout_s", "s", base_startup_timeout_s),
    SAE_REAL("base.max_linear_m_s", "m/s", base.limits.max_linear_m_s),
    SAE_REAL("base.max_angular_rad_s", "rad/s", base.limits.max_angular_rad_s),
    SAE_REAL("base.max_linear_accel_m_s2", "m/s2", base.limits.max_linear_accel_m_s2),
    SAE_REAL("base.max_angular_accel_rad_s2", "rad/s2", base.limits.max_angular_accel_rad_s2),
    SAE_REAL("base.wheel_base_m", "m", base.limits.wheel_base_m),
    SAE_REAL("base.footprint_radius_m", "m", base.limits.footprint_radius_m),
};

#undef SAE_MOUNT
#undef SAE_INTRINSICS
#undef SAE_REAL
#undef SAE_TEXT
#undef SAE_COUNT

bool parse_count(const std::string& text, std::uint64_t& out) {
  std::size_t v = 0;
  if (!sae::parse_count(text, v) || v > 0x7fffffffu) return false;
  out = v;
  return true;
}

}  // namespace

Status apply_board_value(const std::string& key, const std::string& value, BoardConfig& board,
                         const std::string& where) {
  const Key* found = nullptr;
  for (const Key& k : kKeys)
    if (key == k.name) found = &k;
  if (!found)
    return Status::error(where + ": unknown key '" + key +
                         "' (sae-run --list-board-keys lists every key)");
  const auto bad = [&](const std::string& why) {
    return Status::error(where + ": key '" + key + "': '" + value + "' " + why);
  };
  switch (found->kind) {
    case Kind::real: {
      double v = 0.0;
      if (!parse_real(value, v)) return bad("is not a finite number");
      *found->real(board) = v;
      return Status::ok();
    }
    case Kind::count: {
      std::uint64_t v = 0;
      if (!parse_count(value, v)) return bad("is not a whole number in [0, 2147483647]");
      found->count_set(board, v);
      return Status::ok();
    }
    case Kind::text:
      if (value.empty()) return bad("is empty");
      *found->text(board) = value;
      return Status::ok();
    case Kind::policy:
      if (!parse_realtime_policy(value, board.realtime.policy))
        return bad("is not off, best_effort or required");
      return Status::ok();
    case Kind::stereo_mode:
      if (value == "two_nodes")
        board.stereo.mode = StereoMode::two_nodes;
      else if (value == "side_by_side")
        board.stereo.mode = StereoMode::side_by_side;
      else
        return bad("is not two_nodes or side_by_side");
      return Status::ok();
    case Kind::cpu_list: {
      board.realtime.cpus.clear();
      std::stringstream in(value);
      std::string item;
      while (std::getline(in, item, ',')) {
        std::uint64_t cpu = 0;
        if (!parse_count(trim_blanks(item), cpu) || cpu >= CPU_SETSIZE)
          return bad("is not a comma-separated list of CPU ids");
        board.realtime.cpus.push_back(static_cast<int>(cpu));
      }
      if (board.realtime.cpus.empty()) return bad("lists no CPU");
      return Status::ok();
    }
    case Kind::matrix: {
      std::stringstream in(value);
      Matrix3 m{};
      std::string item;
      std::size_t n = 0;
      while (in >> item) {
        double v = 0.0;
        if (n >= 9 || !parse_real(item, v)) return bad("is not 9 numbers separated by spaces");
        m[n++] = v;
      }
      if (n != 9) return bad("is not 9 numbers separated by spaces");
      board.imu.mount = m;
      return Status::ok();
    }
  }
  return bad("cannot be read");
}

Status load_board_file(const std::string& path, BoardConfig& board) {
  // A board file is ~100 lines.
  const Status s = apply_key_value_file(
      path, 16u << 20, "board file",
      [&board](const std::string& key, const std::string& value, const std::string& where) {
        return apply_board_value(key, value, board, where);
      });
  if (!s) return s;
  return board.validate().with_context(path);
}

std::string board_keys(const BoardConfig& board) {
  BoardConfig copy = board;
  std::string out;
  for (const Key& k : kKeys) {
    std::string value;
    switch (k.kind) {
      case Kind::real:
        value = format_real(*k.real(copy));
        break;
      case Kind::count:
        value = std::to_string(k.count_get(copy));
        break;
      case Kind::text:
        value = *k.text(copy);
        break;
      case Kind::policy:
        value = realtime_policy_name(copy.realtime.policy);
        break;
      case Kind::stereo_mode:
        value = copy.stereo.mode == StereoMode::two_nodes ? "two_nodes" : "side_by_side";
        break;
      case Kind::cpu_list:
        for (const int cpu : copy.realtime.cpus)
          value += (value.empty() ? "" : ",") + std::to_string(cpu);
        break;
      case Kind::matrix:
        for (const double v : copy.imu.mount) value += (value.empty() ? "" : " ") + format_real(v);
        break;
    }
    // A text key not set is printed commented out, so the listing loads back as a board file.
    out += std::string(value.empty() ? "# " : "") + k.name + " = " + value;
    if (k.unit[0]) out += "  # " + std::string(k.unit);
    out += "\n";
  }
  return out;
}

namespace {

// A camera's pinhole under `device` ("depth", "stereo"): an image of 1 to 4096 px a side, focal
// lengths above 0, the principal point on the image.
void require_pinhole(ValidationReport& r, const std::string& device,
                     const hal::CameraIntrinsics& k) {
  const auto key = [&device](const char* name) { return device + "." + name; };
  r.require_range(key("width_px").c_str(), k.width_px, 1, 4096, "px");
  r.require_range(key("height_px").c_str(), k.height_px, 1, 4096, "px");
  r.require_positive(key("fx_px").c_str(), k.fx_px, "px");
  r.require_positive(key("fy_px").c_str(), k.fy_px, "px");
  r.require_range(key("cx_px").c_str(), k.cx_px, 0, k.width_px, "px");
  r.require_range(key("cy_px").c_str(), k.cy_px, 0, k.height_px, "px");
}

}  // namespace

Status BoardConfig::validate() const {
  ValidationReport r("board");
  const auto device_set = [&](const char* key, const std::string& value) {
    r.require(!value.empty(), std::string(key) + " is not set");
  };
  Status s = realtime.validate();
  r.require(s.is_ok(), s.message());

  device_set("depth.device", depth.device);
  require_pinhole(r, "depth", depth.info.intrinsics);
  r.require_positive("depth.max_range_m", depth.info.max_range_m, "m");
  r.require_range("depth.min_range_m", depth.info.min_range_m, 0, depth.info.max_range_m, "m");
  r.require_positive("depth.frame_rate_hz", depth.info.frame_rate_hz, "Hz");
  r.require_positive("depth.depth_unit_m", depth.depth_unit_m, "m");
  r.require_range("depth.buffers", depth.buffers, 2, 16, "buffers");

  if (stereo.mode == StereoMode::two_nodes) {
    device_set("stereo.left_device", stereo.left_device);
    device_set("stereo.right_device", stereo.right_device);
    r.require(stereo.left_device.empty() || stereo.left_device != stereo.right_device,
              "stereo.left_device and stereo.right_device are the same node");
  } else {
    device_set("stereo.device", stereo.device);
  }
  require_pinhole(r, "stereo", stereo.info.intrinsics);
  r.require_positive("stereo.baseline_m", stereo.info.baseline_m, "m");
  r.require_positive("stereo.frame_rate_hz", stereo.info.frame_rate_hz, "Hz");
  r.require_range("stereo.pairing_tolerance_s", stereo.pairing_tolerance_s, 0.0, 0.1, "s");
  r.require_range("stereo.buffers", stereo.buffers, 2, 16, "buffers");

  s = imu.validate();
  r.require(s.is_ok(), s.message());
  s = base.validate();
  r.require(s.is_ok(), s.message());
  r.require_range("base.startup_timeout_s", base_startup_timeout_s, 0.0, 60.0, "s");
  return r.status();
}

}  // namespace sae::qcs605
