#include "engine/engine_options.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "hal/core/input_file.hpp"

namespace sae::engine {

Status EngineOptions::validate() const {
  ValidationReport report("engine");
  report.require_range("engine.control_rate_hz", control_rate_hz, 1.0, 100.0, "Hz");
  report.require_range("engine.snapshot_rate_hz", snapshot_rate_hz, 0.1, control_rate_hz, "Hz");
  report.require(memory_budget_bytes >= (1u << 20) && memory_budget_bytes <= (std::size_t{2} << 30),
                 "engine.memory_budget_bytes = " + std::to_string(memory_budget_bytes) +
                     " bytes is outside [1 MiB, 2 GiB]");
  report.require(imu_batch_capacity >= 1 && imu_batch_capacity <= 100000,
                 "engine.imu_batch_capacity must be within [1, 100000] samples");
  report.require_range("engine.max_linear_m_s", max_linear_m_s, 0.01, 3.0, "m/s");
  report.require_range("engine.max_angular_rad_s", max_angular_rad_s, 0.05, 10.0, "rad/s");
  report.require_range("engine.finish_timeout_s", finish_timeout_s, 0.0, 3600.0, "s");
  report.require_range("engine.zero_velocity_period_s", zero_velocity_period_s, 0.0, 86400.0, "s");
  report.require_range("engine.zero_velocity_hold_max_s", zero_velocity_hold_max_s, 0.1, 60.0, "s");
  report.require_range("engine.sensor_watchdog_s", sensor_watchdog_s, 0.0, 3600.0, "s");
  report.require_range("engine.depth_max_range_reject_fraction", depth_max_range_reject_fraction,
                       0.01, 1.0, "");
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

namespace {

enum class Kind { real, count, flag };
struct Key {
  const char* name;
  Kind kind;
  double* (*real_field)(EngineOptions&);
  std::size_t* (*count_field)(EngineOptions&);
  bool* (*flag_field)(EngineOptions&) = nullptr;
};

#define SAE_REAL(field) [](EngineOptions& o) -> double* { return &o.field; }
#define SAE_COUNT(field) [](EngineOptions& o) -> std::size_t* { return &o.field; }
#define SAE_FLAG(field) nullptr, nullptr, [](EngineOptions& o) -> bool* { return &o.field; }
const Key kKeys[] = {
    {"engine.control_rate_hz", Kind::real, SAE_REAL(control_rate_hz), nullptr},
    {"engine.snapshot_rate_hz", Kind::real, SAE_REAL(snapshot_rate_hz), nullptr},
    {"engine.memory_budget_bytes", Kind::count, nullptr, SAE_COUNT(memory_budget_bytes)},
    {"engine.imu_batch_capacity", Kind::count, nullptr, SAE_COUNT(imu_batch_capacity)},
    {"engine.max_linear_m_s", Kind::real, SAE_REAL(max_linear_m_s), nullptr},
    {"engine.max_angular_rad_s", Kind::real, SAE_REAL(max_angular_rad_s), nullptr},
    {"engine.finish_timeout_s", Kind::real, SAE_REAL(finish_timeout_s), nullptr},
    {"engine.zero_velocity_period_s", Kind::real, SAE_REAL(zero_velocity_period_s), nullptr},
    {"engine.zero_velocity_hold_max_s", Kind::real, SAE_REAL(zero_velocity_hold_max_s), nullptr},
    {"engine.sensor_watchdog_s", Kind::real, SAE_REAL(sensor_watchdog_s), nullptr},
    {"engine.depth_max_range_reject_fraction", Kind::real,
     SAE_REAL(depth_max_range_reject_fraction), nullptr},
    {"map.resolution_m", Kind::real, SAE_REAL(map.resolution_m), nullptr},
    {"map.width_m", Kind::real, SAE_REAL(map.width_m), nullptr},
    {"map.height_m", Kind::real, SAE_REAL(map.height_m), nullptr},
    {"map.log_odds_hit", Kind::real, SAE_REAL(map.log_odds_hit), nullptr},
    {"map.log_odds_miss", Kind::real, SAE_REAL(map.log_odds_miss), nullptr},
    {"map.log_odds_min", Kind::real, SAE_REAL(map.log_odds_min), nullptr},
    {"map.log_odds_max", Kind::real, SAE_REAL(map.log_odds_max), nullptr},
    {"map.free_threshold", Kind::real, SAE_REAL(map.free_threshold), nullptr},
    {"map.occupied_threshold", Kind::real, SAE_REAL(map.occupied_threshold), nullptr},
    {"scan.min_range_m", Kind::real, SAE_REAL(scan.min_range_m), nullptr},
    {"scan.max_range_m", Kind::real, SAE_REAL(scan.max_range_m), nullptr},
    {"keyframe.distance_m", Kind::real, SAE_REAL(keyframe_policy.distance_m), nullptr},
    {"keyframe.angle_rad", Kind::real, SAE_REAL(keyframe_policy.angle_rad), nullptr},
    {"keyframe.max_interval_s", Kind::real, SAE_REAL(keyframe_policy.max_interval_s), nullptr},
    {"keyframe.capacity", Kind::count, nullptr, SAE_COUNT(keyframes.capacity)},
    {"slam.translation_sigma_per_m", Kind::real, SAE_REAL(slam.translation_sigma_per_m), nullptr},
    {"slam.heading_sigma_per_rad", Kind::real, SAE_REAL(slam.heading_sigma_per_rad), nullptr},
    {"slam.heading_sigma_per_m", Kind::real, SAE_REAL(slam.heading_sigma_per_m), nullptr},
    {"slam.max_edges", Kind::count, nullptr, SAE_COUNT(slam.max_edges)},
    {"slam.max_factor_blocks", Kind::count, nullptr, SAE_COUNT(slam.max_factor_blocks)},
    {"slam.rebuild_keyframes_per_tick", Kind::count, nullptr,
     SAE_COUNT(slam.rebuild_keyframes_per_tick)},
    {"slam.enabled", Kind::flag, SAE_FLAG(slam.enabled)},
    {"slam.scan_match_edges", Kind::flag, SAE_FLAG(slam.scan_match_edges)},
    {"visual.enabled", Kind::flag, SAE_FLAG(visual.enabled)},
    {"visual.loop_closure_enabled", Kind::flag, SAE_FLAG(visual.loop_closure_enabled)},
    {"visual.work_units_per_tick", Kind::count, nullptr, SAE_COUNT(visual.work_units_per_tick)},
    {"visual.capture_slots", Kind::count, nullptr, SAE_COUNT(visual.capture_slots)},
    {"visual.ransac_iterations_per_slice", Kind::count, nullptr,
     SAE_COUNT(visual.ransac_iterations_per_slice)},
    {"visual.stereo_features_per_step", Kind::count, nullptr,
     SAE_COUNT(visual.perception.stereo_features_per_step)},
    {"visual.stored_features", Kind::count, nullptr, SAE_COUNT(visual.stored_features)},
    {"visual.store_capacity_keyframes", Kind::count, nullptr,
     SAE_COUNT(visual.store_capacity_keyframes)},
    {"visual.min_store_capacity_keyframes", Kind::count, nullptr,
     SAE_COUNT(visual.min_store_capacity_keyframes)},
    {"visual.min_points_to_store", Kind::count, nullptr, SAE_COUNT(visual.min_points_to_store)},
    {"visual.cull_distance_m", Kind::real, SAE_REAL(visual.cull_distance_m), nullptr},
    {"visual.cull_angle_rad", Kind::real, SAE_REAL(visual.cull_angle_rad), nullptr},
    {"visual.cull_shared_fraction", Kind::real, SAE_REAL(visual.cull_shared_fraction), nullptr},
    {"visual.cull_from_fraction", Kind::real, SAE_REAL(visual.cull_from_fraction), nullptr},
    {"visual.cull_max_hamming", Kind::count, nullptr, SAE_COUNT(visual.cull_max_hamming)},
    {"visual.min_path_separation_m", Kind::real, SAE_REAL(visual.min_path_separation_m), nullptr},
    {"visual.test_wrong_candidate_fraction", Kind::real,
     SAE_REAL(visual.test_wrong_candidate_fraction), nullptr},
    {"visual.max_verifications", Kind::count, nullptr, SAE_COUNT(visual.max_verifications)},
    {"visual.consistency_chi2", Kind::real, SAE_REAL(visual.consistency_chi2), nullptr},
    {"visual.keyframes_between_closures", Kind::count, nullptr,
     SAE_COUNT(visual.keyframes_between_closures)},
    {"visual.max_closure_sigma_m", Kind::real, SAE_REAL(visual.max_closure_sigma_m), nullptr},
    {"visual.closure_covariance_scale", Kind::real, SAE_REAL(visual.closure_covariance_scale),
     nullptr},
    {"visual.max_closure_sigma_rad", Kind::real, SAE_REAL(visual.max_closure_sigma_rad), nullptr},
    {"visual.gate_chi2", Kind::real, SAE_REAL(visual.candidates.gate_chi2), nullptr},
    {"visual.max_appearance_checks", Kind::count, nullptr,
     SAE_COUNT(visual.candidates.max_appearance_checks)},
    {"visual.min_matches", Kind::count, nullptr, SAE_COUNT(visual.candidates.min_matches)},
    {"relocalisation.saved_keyframes_per_tick", Kind::count, nullptr,
     SAE_COUNT(relocalisation.saved_keyframes_per_tick)},
    {"relocalisation.max_sigma_m", Kind::real, SAE_REAL(relocalisation.max_sigma_m), nullptr},
    {"relocalisation.max_sigma_rad", Kind::real, SAE_REAL(relocalisation.max_sigma_rad), nullptr},
    {"relocalisation.min_matches", Kind::count, nullptr, SAE_COUNT(relocalisation.min_matches)},
    {"relocalisation.guided_search", Kind::flag, SAE_FLAG(relocalisation.guided_search)},
    {"relocalisation.prior_radius_m", Kind::real, SAE_REAL(relocalisation.prior_radius_m), nullptr},
    {"relocalisation.prior_max_yaw_rad", Kind::real, SAE_REAL(relocalisation.prior_max_yaw_rad),
     nullptr},
    {"relocalisation.prior_candidates", Kind::count, nullptr,
     SAE_COUNT(relocalisation.prior_candidates)},
    {"relocalisation.lost_after_failed_queries", Kind::count, nullptr,
     SAE_COUNT(relocalisation.lost_after_failed_queries)},
    {"relocalisation.lost_sweep_slots", Kind::count, nullptr,
     SAE_COUNT(relocalisation.lost_sweep_slots)},
    {"relocalisation.correct_pose", Kind::flag, SAE_FLAG(relocalisation.correct_pose)},
    {"kidnap.enabled", Kind::flag, SAE_FLAG(kidnap.enabled)},
    {"kidnap.tolerance_cells", Kind::count, nullptr, SAE_COUNT(scan_agreement.tolerance_cells)},
    {"kidnap.confident_free_log_odds", Kind::real, SAE_REAL(scan_agreement.confident_free_log_odds),
     nullptr},
    {"kidnap.min_judged_beams", Kind::count, nullptr, SAE_COUNT(kidnap.min_judged_beams)},
    {"kidnap.contradicting_fraction", Kind::real, SAE_REAL(kidnap.contradicting_fraction), nullptr},
    {"kidnap.agreeing_fraction", Kind::real, SAE_REAL(kidnap.agreeing_fraction), nullptr},
    {"kidnap.agreeing_scans", Kind::count, nullptr, SAE_COUNT(kidnap.agreeing_scans)},
    {"kidnap.breaking_scans", Kind::count, nullptr, SAE_COUNT(kidnap.breaking_scans)},
    {"tick_budget.perception_work_units", Kind::count, nullptr,
     SAE_COUNT(tick_budget.perception_work_units)},
    {"tick_budget.slam_work_units", Kind::count, nullptr, SAE_COUNT(tick_budget.slam_work_units)},
    {"tick_budget.relocaliser_work_units", Kind::count, nullptr,
     SAE_COUNT(tick_budget.relocaliser_work_units)},
    {"tick_budget.snapshot_work_units", Kind::count, nullptr,
     SAE_COUNT(tick_budget.snapshot_work_units)},
    {"tick_budget.mission_work_units", Kind::count, nullptr,
     SAE_COUNT(tick_budget.mission_work_units)},
    {"tick_budget.motion_work_units", Kind::count, nullptr,
     SAE_COUNT(tick_budget.motion_work_units)},
    {"tick_budget.calibration_work_units", Kind::count, nullptr,
     SAE_COUNT(tick_budget.calibration_work_units)},
    {"motion.safety_margin_m", Kind::real, SAE_REAL(motion.safety_margin_m), nullptr},
    {"motion.unobserved_margin_m", Kind::real, SAE_REAL(motion.unobserved_margin_m), nullptr},
    {"motion.lookahead_m", Kind::real, SAE_REAL(motion.lookahead_m), nullptr},
    {"odometry.wheel_base_m", Kind::real, SAE_REAL(dead_reckoning.wheel_base_m), nullptr},
    {"odometry.max_gyro_step_rad_s", Kind::real, SAE_REAL(dead_reckoning.max_gyro_step_rad_s),
     nullptr},
    {"odometry.max_gyro_spike_samples", Kind::count, nullptr,
     SAE_COUNT(dead_reckoning.max_gyro_spike_samples)},
    {"odometry.wheel_slip_turn_rad", Kind::real, SAE_REAL(dead_reckoning.wheel_slip_turn_rad),
     nullptr},
    {"odometry.wheel_slip_updates", Kind::count, nullptr,
     SAE_COUNT(dead_reckoning.wheel_slip_updates)},
    {"odometry.gyro_calibration_s", Kind::real, SAE_REAL(dead_reckoning.gyro_calibration_s),
     nullptr},
    {"odometry_calibration.enabled", Kind::flag, SAE_FLAG(odometry_calibration.enabled)},
    {"odometry_calibration.apply_gyro_scale", Kind::flag,
     SAE_FLAG(odometry_calibration.apply_gyro_scale)},
    {"odometry_calibration.max_reference_back", Kind::count, nullptr,
     SAE_COUNT(odometry_calibration.max_reference_back)},
    {"odometry_calibration.max_reference_turn_rad", Kind::real,
     SAE_REAL(odometry_calibration.max_reference_turn_rad), nullptr},
    {"odometry_calibration.max_reference_distance_m", Kind::real,
     SAE_REAL(odometry_calibration.max_reference_distance_m), nullptr},
    {"odometry_calibration.icp_iterations", Kind::count, nullptr,
     SAE_COUNT(odometry_calibration.icp_iterations)},
    {"odometry_calibration.iterations_per_tick", Kind::count, nullptr,
     SAE_COUNT(odometry_calibration.iterations_per_tick)},
    {"odometry_calibration.max_correspondence_m", Kind::real,
     SAE_REAL(odometry_calibration.max_correspondence_m), nullptr},
    {"odometry_calibration.min_correspondence_m", Kind::real,
     SAE_REAL(odometry_calibration.min_correspondence_m), nullptr},
    {"odometry_calibration.search_beams", Kind::count, nullptr,
     SAE_COUNT(odometry_calibration.search_beams)},
    {"odometry_calibration.normal_beams", Kind::count, nullptr,
     SAE_COUNT(odometry_calibration.normal_beams)},
    {"odometry_calibration.max_normal_spread", Kind::real,
     SAE_REAL(odometry_calibration.max_normal_spread), nullptr},
    {"odometry_calibration.point_sigma_quadratic_per_m", Kind::real,
     SAE_REAL(odometry_calibration.point_sigma_quadratic_per_m), nullptr},
    {"odometry_calibration.max_range_m", Kind::real, SAE_REAL(odometry_calibration.max_range_m),
     nullptr},
    {"odometry_calibration.normal_gap_m", Kind::real, SAE_REAL(odometry_calibration.normal_gap_m),
     nullptr},
    {"odometry_calibration.min_inliers", Kind::count, nullptr,
     SAE_COUNT(odometry_calibration.min_inliers)},
    {"odometry_calibration.point_sigma_m", Kind::real, SAE_REAL(odometry_calibration.point_sigma_m),
     nullptr},
    {"odometry_calibration.max_residual_rms_sigmas", Kind::real,
     SAE_REAL(odometry_calibration.max_residual_rms_sigmas), nullptr},
    {"odometry_calibration.min_direction_share", Kind::real,
     SAE_REAL(odometry_calibration.min_direction_share), nullptr},
    {"odometry_calibration.min_interval_distance_m", Kind::real,
     SAE_REAL(odometry_calibration.min_interval_distance_m), nullptr},
    {"odometry_calibration.min_interval_turn_rad", Kind::real,
     SAE_REAL(odometry_calibration.min_interval_turn_rad), nullptr},
    {"odometry_calibration.measurement_inflation", Kind::real,
     SAE_REAL(odometry_calibration.measurement_inflation), nullptr},
    {"odometry_calibration.gyro_turn_sigma_rad", Kind::real,
     SAE_REAL(odometry_calibration.gyro_turn_sigma_rad), nullptr},
    {"odometry_calibration.wheel_slip_sigma_m_per_sqrt_m", Kind::real,
     SAE_REAL(odometry_calibration.wheel_slip_sigma_m_per_sqrt_m), nullptr},
    {"odometry_calibration.prior_scale_sigma", Kind::real,
     SAE_REAL(odometry_calibration.prior_scale_sigma), nullptr},
    {"odometry_calibration.prior_track_width_sigma", Kind::real,
     SAE_REAL(odometry_calibration.prior_track_width_sigma), nullptr},
    {"odometry_calibration.outlier_gate_sigma", Kind::real,
     SAE_REAL(odometry_calibration.outlier_gate_sigma), nullptr},
    {"odometry_calibration.apply_sigma", Kind::real, SAE_REAL(odometry_calibration.apply_sigma),
     nullptr},
    {"odometry_calibration.converged_sigma", Kind::real,
     SAE_REAL(odometry_calibration.converged_sigma), nullptr},
    {"odometry_calibration.constraint_max_correction_m", Kind::real,
     SAE_REAL(odometry_calibration.constraint_max_correction_m), nullptr},
    {"odometry_calibration.constraint_max_correction_rad", Kind::real,
     SAE_REAL(odometry_calibration.constraint_max_correction_rad), nullptr},
    {"odometry_calibration.constraint_degenerate_sigma_m", Kind::real,
     SAE_REAL(odometry_calibration.constraint_degenerate_sigma_m), nullptr},
};
#undef SAE_REAL
#undef SAE_COUNT
#undef SAE_FLAG

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

}  // namespace

Status apply_config_value(const std::string& key, const std::string& value, EngineOptions& options,
                          const std::string& where) {
  for (const Key& k : kKeys) {
    if (key != k.name) continue;
    const char* begin = value.c_str();
    char* end = nullptr;
    errno = 0;
    if (k.kind == Kind::real) {
      const double v = std::strtod(begin, &end);
      if (value.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
        return Status::error(where + ": value '" + value + "' for " + key +
                             " is not a finite number");
      *k.real_field(options) = v;
    } else if (k.kind == Kind::flag) {
      if (value == "true" || value == "1")
        *k.flag_field(options) = true;
      else if (value == "false" || value == "0")
        *k.flag_field(options) = false;
      else
        return Status::error(where + ": value '" + value + "' for " + key +
                             " is not true or false");
    } else {
      // Decimal digits only: strtoull would skip leading blanks and wrap " -5" to 2^64 - 5.
      if (value.empty() || value.find_first_not_of("0123456789") != std::string::npos)
        return Status::error(where + ": value '" + value + "' for " + key +
                             " is not a non-negative whole number");
      const unsigned long long v = std::strtoull(begin, &end, 10);
      if (*end != '\0' || errno == ERANGE)
        return Status::error(where + ": value '" + value + "' for " + key +
                             " is not a non-negative whole number");
      *k.count_field(options) = static_cast<std::size_t>(v);
    }
    return Status::ok();
  }
  return Status::error(where + ": unknown setting '" + key +
                       "' (sae-sim --list-settings lists them)");
}

Status read_config_lines(
    const std::string& path,
    const std::function<Status(const std::string& key, const std::string& value,
                               const std::string& where)>& apply) {
  std::string text;
  // A configuration is a few hundred lines; 16 MiB is far beyond any.
  const Status read = read_input_file(path, 16u << 20, text);
  if (!read) return read.with_context("configuration file");
  std::istringstream in(text);
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    line = trim(line);
    if (line.empty()) continue;
    const std::string where = path + ":" + std::to_string(number);
    const auto eq = line.find('=');
    if (eq == std::string::npos)
      return Status::error(where + ": expected 'key = value', got '" + line + "'");
    const Status s = apply(trim(line.substr(0, eq)), trim(line.substr(eq + 1)), where);
    if (!s) return s;
  }
  return Status::ok();
}

Status apply_config_file(const std::string& path, EngineOptions& options) {
  return read_config_lines(
      path, [&options](const std::string& key, const std::string& value, const std::string& where) {
        return apply_config_value(key, value, options, where);
      });
}

namespace {
std::string key_lines(const EngineOptions& options, const char* real_format) {
  EngineOptions copy = options;
  std::string out;
  char buffer[160];
  for (const Key& k : kKeys) {
    if (k.kind == Kind::real)
      std::snprintf(buffer, sizeof buffer, real_format, k.name, *k.real_field(copy));
    else if (k.kind == Kind::flag)
      std::snprintf(buffer, sizeof buffer, "%s = %s\n", k.name,
                    *k.flag_field(copy) ? "true" : "false");
    else
      std::snprintf(buffer, sizeof buffer, "%s = %zu\n", k.name, *k.count_field(copy));
    out += buffer;
  }
  return out;
}

}  // namespace

std::string config_keys(const EngineOptions& options) { return key_lines(options, "%s = %g\n"); }
// 17 significant digits: strtod gives back the same double.
std::string config_text(const EngineOptions& options) { return key_lines(options, "%s = %.17g\n"); }

}  // namespace sae::engine
