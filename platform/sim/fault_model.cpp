#include "platform/sim/fault_model.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace sae::sim {

namespace {

void require_window(ValidationReport& report, const char* field, const TimeWindow& window) {
  report.require(std::isfinite(window.start_s) && std::isfinite(window.end_s),
                 std::string("faults.") + field + " window must be finite (s)");
}

// The fault keys: a name and where its double lives.
struct FaultKey {
  const char* name;
  double* (*field)(FaultOptions&);
};

// clang-format off
#define SAE_FAULT_WINDOW(member) \
  FaultKey{#member ".start_s", [](FaultOptions& o) { return &o.member.start_s; }}, \
  FaultKey{#member ".end_s", [](FaultOptions& o) { return &o.member.end_s; }}
#define SAE_FAULT_VALUE(member) FaultKey{#member, [](FaultOptions& o) { return &o.member; }}
// clang-format on

const FaultKey kFaultKeys[] = {
    SAE_FAULT_WINDOW(depth_blackout),
    SAE_FAULT_WINDOW(depth_fault),
    SAE_FAULT_VALUE(depth_dropout_probability),
    SAE_FAULT_WINDOW(depth_max_range),
    SAE_FAULT_VALUE(depth_max_range_probability),
    SAE_FAULT_WINDOW(odometry_fault),
    SAE_FAULT_WINDOW(wheel_slip),
    SAE_FAULT_VALUE(wheel_slip_region.min_x_m),
    SAE_FAULT_VALUE(wheel_slip_region.min_y_m),
    SAE_FAULT_VALUE(wheel_slip_region.max_x_m),
    SAE_FAULT_VALUE(wheel_slip_region.max_y_m),
    SAE_FAULT_VALUE(wheel_slip_factor),
    SAE_FAULT_WINDOW(stereo_fault),
    SAE_FAULT_VALUE(stereo_drop_probability),
    SAE_FAULT_WINDOW(imu_dropout),
    SAE_FAULT_WINDOW(gyro_stuck),
    SAE_FAULT_VALUE(imu_spike_probability),
    SAE_FAULT_VALUE(imu_spike_rad_s),
    SAE_FAULT_WINDOW(imu_saturation),
    SAE_FAULT_VALUE(kidnap_at_s),
    SAE_FAULT_VALUE(kidnap_distance_m),
    SAE_FAULT_WINDOW(clock_jump),
    SAE_FAULT_VALUE(clock_jump_every_s),
    SAE_FAULT_VALUE(clock_jump_s),
};
#undef SAE_FAULT_WINDOW
#undef SAE_FAULT_VALUE

std::string number_text(double v) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", v);
  return buffer;
}

}  // namespace

Status FaultOptions::validate() const {
  ValidationReport report("FaultOptions");
  require_window(report, "depth_blackout", depth_blackout);
  require_window(report, "depth_fault", depth_fault);
  require_window(report, "depth_max_range", depth_max_range);
  require_window(report, "odometry_fault", odometry_fault);
  require_window(report, "wheel_slip", wheel_slip);
  require_window(report, "stereo_fault", stereo_fault);
  require_window(report, "imu_dropout", imu_dropout);
  require_window(report, "gyro_stuck", gyro_stuck);
  require_window(report, "imu_saturation", imu_saturation);
  require_window(report, "clock_jump", clock_jump);
  report.require_range("faults.depth_dropout_probability", depth_dropout_probability, 0.0, 1.0, "");
  report.require_range("faults.depth_max_range_probability", depth_max_range_probability, 0.0, 1.0,
                       "");
  report.require_range("faults.stereo_drop_probability", stereo_drop_probability, 0.0, 1.0, "");
  report.require_range("faults.imu_spike_probability", imu_spike_probability, 0.0, 1.0, "");
  report.require_range("faults.imu_spike_rad_s", imu_spike_rad_s, 0.0, 1000.0, "rad/s");
  report.require_range("faults.wheel_slip_factor", wheel_slip_factor, 0.0, 10.0, "");
  report.require(wheel_slip_wheel == 0 || wheel_slip_wheel == 1,
                 "faults.wheel_slip_wheel must be 0 (left) or 1 (right)");
  report.require(
      std::isfinite(wheel_slip_region.min_x_m) && std::isfinite(wheel_slip_region.min_y_m) &&
          std::isfinite(wheel_slip_region.max_x_m) && std::isfinite(wheel_slip_region.max_y_m),
      "faults.wheel_slip_region must be finite (m)");
  report.require(std::isfinite(kidnap_at_s), "faults.kidnap_at_s must be finite (s; < 0: never)");
  report.require_range("faults.kidnap_distance_m", kidnap_distance_m, 0.0, 10.0, "m");
  report.require_range("faults.clock_jump_every_s", clock_jump_every_s, 0.01, 3600.0, "s");
  report.require_range("faults.clock_jump_s", clock_jump_s, 0.0, 60.0, "s");
  return report.status();
}

void FaultModel::reset(const FaultOptions& options, std::uint64_t stream_seed) {
  options_ = options;
  random_.reseed(stream_seed);
  counters_ = FaultCounters{};
  jump_every_ns_ = hal::from_seconds(options.clock_jump_every_s);
  jump_ns_ = hal::from_seconds(options.clock_jump_s);
  if (options.clock_jump.empty() || jump_ns_ <= 0 || jump_every_ns_ <= 0) {
    next_jump_ns_ = jump_end_ns_ = 0;
  } else {
    next_jump_ns_ = hal::from_seconds(options.clock_jump.start_s);
    jump_end_ns_ = hal::from_seconds(options.clock_jump.end_s);
  }
}

hal::TimeNs FaultModel::clock_target(hal::TimeNs now_ns, hal::TimeNs deadline_ns) {
  // Jump times are start, start + every, ... before end; one jump per sleep at most (a jump that
  // lands past later jump times consumes them: the processor was away for all of them).
  if (next_jump_ns_ >= jump_end_ns_) return deadline_ns;
  while (next_jump_ns_ < jump_end_ns_ && next_jump_ns_ <= now_ns) next_jump_ns_ += jump_every_ns_;
  if (next_jump_ns_ >= jump_end_ns_ || next_jump_ns_ > deadline_ns) return deadline_ns;
  ++counters_.clock_jumps;
  const hal::TimeNs target = deadline_ns + jump_ns_;
  while (next_jump_ns_ <= target) next_jump_ns_ += jump_every_ns_;
  return target;
}

Status apply_fault_setting(const std::string& key, const std::string& value, FaultOptions& options,
                           const std::string& where) {
  if (key == "wheel_slip_wheel") {
    if (value == "0" || value == "left")
      options.wheel_slip_wheel = 0;
    else if (value == "1" || value == "right")
      options.wheel_slip_wheel = 1;
    else
      return Status::error(where + ": value '" + value +
                           "' for sim.faults.wheel_slip_wheel is not left, right, 0 or 1");
    return Status::ok();
  }
  for (const FaultKey& k : kFaultKeys) {
    if (key != k.name) continue;
    const char* begin = value.c_str();
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(begin, &end);
    if (value.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
      return Status::error(where + ": value '" + value + "' for sim.faults." + key +
                           " is not a finite number");
    *k.field(options) = v;
    return Status::ok();
  }
  return Status::error(where + ": unknown key sim.faults." + key +
                       " (sae-sim --list-settings lists every key)");
}

std::string fault_setting_keys(const FaultOptions& options) {
  FaultOptions copy = options;
  std::string out;
  for (const FaultKey& k : kFaultKeys)
    out += std::string("sim.faults.") + k.name + " = " + number_text(*k.field(copy)) + "\n";
  out += std::string("sim.faults.wheel_slip_wheel = ") +
         (options.wheel_slip_wheel == 0 ? "left" : "right") + "\n";
  return out;
}

}  // namespace sae::sim
