#include "engine/engine_options.hpp"

#include "hal/support/declared_ranges.hpp"
#include "hal/support/key_value_text.hpp"

namespace sae::engine {

namespace {
// The engine.* keys, beside those of the modules the engine options hold.
void declare_engine_settings(EngineOptions& o, SettingsScope engine) {
  engine.real("control_rate_hz", o.control_rate_hz, "Hz", {1.0, 100.0});
  engine.real("snapshot_rate_hz", o.snapshot_rate_hz, "Hz");  // [0.1, control_rate_hz]
  engine.count("memory_budget_bytes", o.memory_budget_bytes, "bytes",
               {1u << 20, std::size_t{2} << 30});
  engine.count("imu_batch_capacity", o.imu_batch_capacity, "samples", {1, 100000});
  engine.real("max_linear_m_s", o.max_linear_m_s, "m/s", {0.01, 3.0});
  engine.real("max_angular_rad_s", o.max_angular_rad_s, "rad/s", {0.05, 10.0});
  engine.real("finish_timeout_s", o.finish_timeout_s, "s", {0.0, 3600.0});
  engine.real("zero_velocity_period_s", o.zero_velocity_period_s, "s", {0.0, 86400.0});
  engine.real("zero_velocity_hold_max_s", o.zero_velocity_hold_max_s, "s", {0.1, 60.0});
  engine.real("sensor_watchdog_s", o.sensor_watchdog_s, "s", {0.0, 3600.0});
  engine.real("depth_max_range_reject_fraction", o.depth_max_range_reject_fraction, "fraction",
              {0.01, 1.0});
}
}  // namespace

Status EngineOptions::validate() const {
  ValidationReport report("engine");
  check_declared_ranges(*this, declare_engine_settings, report, "engine");
  report.require_range("engine.snapshot_rate_hz", snapshot_rate_hz, 0.1, control_rate_hz, "Hz");
  Status s = report.status();
  if (!s) return s;
  for (const Status& module :
       {map.validate(), scan.validate(), keyframe_policy.validate(), keyframes.validate(),
        dead_reckoning.validate(), scan_agreement.validate(), kidnap.validate(),
        odometry_calibration.validate(), slam.validate(), visual.validate(),
        relocalisation.validate(), motion.validate(), tick_budget.validate()})
    if (!module) return module;
  return Status::ok();
}

void EngineOptions::declare_settings(SettingsScope root) {
  declare_engine_settings(*this, root.scope("engine"));
  map.declare_settings(root.scope("map"));
  scan.declare_settings(root.scope("scan"));
  keyframe_policy.declare_settings(root.scope("keyframe"));
  keyframes.declare_settings(root.scope("keyframe"));
  slam.declare_settings(root.scope("slam"));
  visual.declare_settings(root.scope("visual"));
  relocalisation.declare_settings(root.scope("relocalisation"));
  // The kidnap check is the scan agreement with the map and the detector that reads it.
  kidnap.declare_settings(root.scope("kidnap"));
  scan_agreement.declare_settings(root.scope("kidnap"));
  tick_budget.declare_settings(root.scope("tick_budget"));
  motion.declare_settings(root.scope("motion"));
  dead_reckoning.declare_settings(root.scope("odometry"));
  odometry_calibration.declare_settings(root.scope("odometry_calibration"));
}

Status apply_config_value(const std::string& key, const std::string& value, EngineOptions& options,
                          const std::string& where) {
  SettingsRegistry registry;
  options.declare_settings(registry.root());
  return registry.apply(key, value, where);
}

Status read_config_lines(const std::string& path, const KeyValueApply& apply) {
  // A configuration is a few hundred lines; 16 MiB is far beyond any.
  return apply_key_value_file(path, 16u << 20, "configuration file", apply);
}

Status apply_config_file(const std::string& path, EngineOptions& options) {
  return read_config_lines(
      path, [&options](const std::string& key, const std::string& value, const std::string& where) {
        return apply_config_value(key, value, options, where);
      });
}

std::string config_text(const EngineOptions& options) { return settings_text(options); }

}  // namespace sae::engine
