#include "platform/sim/fault_model.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "hal/support/declared_ranges.hpp"

namespace sae::sim {

namespace {

void require_window(ValidationReport& report, const char* field, const TimeWindow& window) {
  report.require(std::isfinite(window.start_s) && std::isfinite(window.end_s),
                 std::string("sim.faults.") + field + " window must be finite (s)");
}

void declare_window(SettingsScope scope, const char* name, TimeWindow& window) {
  const SettingsScope times = scope.scope(name);
  times.real("start_s", window.start_s, "s");  // finite: require_window
  times.real("end_s", window.end_s, "s");
}

const char* const kWheelNames[] = {"left", "right"};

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
  check_declared_ranges(*this, report, "sim.faults");
  report.require(wheel_slip_wheel == 0 || wheel_slip_wheel == 1,
                 "sim.faults.wheel_slip_wheel must be 0 (left) or 1 (right)");
  report.require(
      std::isfinite(wheel_slip_region.min_x_m) && std::isfinite(wheel_slip_region.min_y_m) &&
          std::isfinite(wheel_slip_region.max_x_m) && std::isfinite(wheel_slip_region.max_y_m),
      "sim.faults.wheel_slip_region must be finite (m)");
  report.require(std::isfinite(kidnap_at_s),
                 "sim.faults.kidnap_at_s must be finite (s; < 0: never)");
  return report.status();
}

void FaultModel::reset(const FaultOptions& options, std::uint64_t stream_seed) {
  options_ = options;
  random_.reseed(stream_seed);
  counters_ = FaultCounters{};
  jump_times_.period_ns = hal::from_seconds(options.clock_jump_every_s);
  jump_ns_ = hal::from_seconds(options.clock_jump_s);
  if (options.clock_jump.empty() || jump_ns_ <= 0 || jump_times_.period_ns <= 0) {
    jump_times_.next_ns = jump_end_ns_ = 0;
  } else {
    jump_times_.next_ns = hal::from_seconds(options.clock_jump.start_s);
    jump_end_ns_ = hal::from_seconds(options.clock_jump.end_s);
  }
}

hal::TimeNs FaultModel::clock_target(hal::TimeNs now_ns, hal::TimeNs deadline_ns) {
  // Jump times are start, start + every, ... before end; one jump per sleep at most (a jump that
  // lands past later jump times consumes them: the processor was away for all of them).
  if (jump_times_.next_ns >= jump_end_ns_) return deadline_ns;
  // The jump times gone by, up to the last one inside the window.
  jump_times_.pass_all(std::min(now_ns, jump_end_ns_ - 1));
  if (jump_times_.next_ns >= jump_end_ns_ || jump_times_.next_ns > deadline_ns) return deadline_ns;
  ++counters_.clock_jumps;
  const hal::TimeNs target = deadline_ns + jump_ns_;
  jump_times_.pass_all(target);
  return target;
}

void FaultOptions::declare_settings(SettingsScope scope) {
  declare_window(scope, "depth_blackout", depth_blackout);
  declare_window(scope, "depth_fault", depth_fault);
  const Range probability{0.0, 1.0};
  scope.real("depth_dropout_probability", depth_dropout_probability, "probability", probability);
  declare_window(scope, "depth_max_range", depth_max_range);
  scope.real("depth_max_range_probability", depth_max_range_probability, "probability",
             probability);
  declare_window(scope, "odometry_fault", odometry_fault);
  declare_window(scope, "wheel_slip", wheel_slip);
  scope.real("wheel_slip_region.min_x_m", wheel_slip_region.min_x_m, "m");
  scope.real("wheel_slip_region.min_y_m", wheel_slip_region.min_y_m, "m");
  scope.real("wheel_slip_region.max_x_m", wheel_slip_region.max_x_m, "m");
  scope.real("wheel_slip_region.max_y_m", wheel_slip_region.max_y_m, "m");
  scope.real("wheel_slip_factor", wheel_slip_factor, "factor", {0.0, 10.0});
  scope.choice("wheel_slip_wheel", wheel_slip_wheel, kWheelNames, 2);
  declare_window(scope, "stereo_fault", stereo_fault);
  scope.real("stereo_drop_probability", stereo_drop_probability, "probability", probability);
  declare_window(scope, "imu_dropout", imu_dropout);
  declare_window(scope, "gyro_stuck", gyro_stuck);
  scope.real("imu_spike_probability", imu_spike_probability, "probability", probability);
  scope.real("imu_spike_rad_s", imu_spike_rad_s, "rad/s", {0.0, 1000.0});
  declare_window(scope, "imu_saturation", imu_saturation);
  scope.real("kidnap_at_s", kidnap_at_s, "s");
  scope.real("kidnap_distance_m", kidnap_distance_m, "m", {0.0, 10.0});
  declare_window(scope, "clock_jump", clock_jump);
  scope.real("clock_jump_every_s", clock_jump_every_s, "s", {0.01, 3600.0});
  scope.real("clock_jump_s", clock_jump_s, "s", {0.0, 60.0});
}

Status apply_fault_setting(const std::string& key, const std::string& value, FaultOptions& options,
                           const std::string& where) {
  SettingsRegistry registry;
  options.declare_settings(registry.root().scope("sim").scope("faults"));
  return registry.apply("sim.faults." + key, value, where);
}

std::string fault_setting_keys(const FaultOptions& options) {
  FaultOptions copy = options;
  SettingsRegistry registry;
  copy.declare_settings(registry.root().scope("sim").scope("faults"));
  return registry.text();
}

}  // namespace sae::sim
