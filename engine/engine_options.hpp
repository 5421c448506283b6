#pragma once
// Every setting and capacity of the engine in one place, with documented defaults and units.
#include <cstddef>
#include <functional>
#include <string>

#include "algos/estimation/dead_reckoning.hpp"
#include "algos/estimation/kidnap_detector.hpp"
#include "algos/mapping/keyframe_store.hpp"
#include "algos/mapping/occupancy_grid.hpp"
#include "algos/mapping/scan.hpp"
#include "algos/mapping/scan_agreement.hpp"
#include "algos/motion/motion_planner.hpp"
#include "algos/perception/map_relocaliser.hpp"
#include "algos/perception/visual_frontend.hpp"
#include "algos/slam/slam_backend.hpp"
#include "engine/tick_budget.hpp"
#include "hal/support/settings_registry.hpp"
#include "hal/support/status.hpp"

namespace sae::engine {

struct EngineOptions {
  double control_rate_hz = 10.0;  // ticks per second: one drive command each
  double snapshot_rate_hz = 2.0;  // world snapshots per second (planners read only these)
  // Every start-up reservation must fit, a thirty-second of the target's 2 GB. The defaults
  // reserve 64.8 MB of its 67.1 MB for a 40 m x 40 m map at 5 cm (the frontier planners 15.8 MB,
  // the SLAM back-end for 6144 keyframes 10.6 MB, the visual front-end with 3072 stored keyframes
  // 28.2 MB). With a saved map to relocalise in, the live feature store gets what the budget
  // leaves after the map (algos::VisualOptions::min_store_capacity_keyframes).
  std::size_t memory_budget_bytes = 64u << 20;
  std::size_t imu_batch_capacity = 64;  // IMU samples drained per tick
  double max_linear_m_s = 0.30;    // engine-side speed cap (the base clamps to its own limits too)
  double max_angular_rad_s = 1.0;  // engine-side turn-rate cap
  // After the mission ends, the base stands still for at most this long while the SLAM back-end
  // finishes its optimisation and map rebuild (the final global correction reaches the map).
  double finish_timeout_s = 120.0;
  // Zero-velocity updates on a schedule. The dead reckoning re-estimates the gyro bias whenever
  // the base stands still, but exploring it rarely does (3 times in 2400 s on aws_bookstore), and
  // a MEMS gyro's bias wanders: on generated home 16 at drift 1 the heading drifted 40 degrees in
  // 500 s of travel. When the bias has not been re-estimated for zero_velocity_period_s while
  // running, the engine brakes and holds the base still until one is made (about 1.5 s: braking,
  // then dead_reckoning.stationary_settle_s + stationary_min_s at rest), for at most
  // zero_velocity_hold_max_s. The motion planner's clocks skip the hold. 0: never hold.
  double zero_velocity_period_s = 60.0;
  double zero_velocity_hold_max_s = 4.0;
  // Sensor watchdog, in HAL-clock seconds: while running, when the depth sensor has given no
  // usable frame, the encoders no new reading or the IMU no sample for longer than this, the
  // engine brakes the base and holds it still (the mission goes on ticking, the motion planner's
  // clocks skip the hold) until every one of them is back. 0.5 s is five depth frames at 10 Hz:
  // at 0.3 m/s the base has gone 0.15 m on what it last saw, inside the planner's clearance.
  // The camera is not watched: driving does not need it (it is read only on keyframes). 0: off.
  double sensor_watchdog_s = 0.5;
  // A depth frame with at least this fraction of its pixels at or beyond the sensor's maximum
  // range is a burst of max-range readings (a real scene never puts every pixel at exactly the
  // limit), and is not used; neither is a frame with no return at all (a dropout). 1: only a
  // frame entirely at max range.
  double depth_max_range_reject_fraction = 0.9;

  algos::OccupancyOptions map;
  algos::ScanOptions scan;
  algos::KeyframePolicyOptions keyframe_policy;
  // 6144 keyframes: the 20-episode set's longest run (SAE, default world, seed 1) takes 3 524.
  algos::KeyframeStoreOptions keyframes{6144};
  algos::DeadReckoningOptions dead_reckoning;
  // Kidnap detection: each usable depth scan, before it is integrated, is judged against the map
  // around the predicted pose (scan_agreement), and a sudden break of agreement is counted
  // (kidnaps_detected). It does not act: a false detection must not change a fault-free run.
  algos::ScanAgreementOptions scan_agreement;
  algos::KidnapDetectorOptions kidnap;
  // Wheel and gyro scale estimated from the keyframes' depth scans, applied to dead reckoning
  // (and so to the odometry edges of the pose graph) once converged.
  algos::OdometryCalibrationOptions odometry_calibration;
  algos::slam::SlamOptions slam;
  algos::VisualOptions visual;
  algos::RelocalisationOptions relocalisation;
  // The local planner. The engine overrides the control period, the speed caps (the smaller of
  // these and max_linear_m_s / max_angular_rad_s above), the footprint (from the base drive) and
  // the scan capacity (from the depth sensor); every other field is used as given.
  algos::MotionOptions motion;
  // Work units per tick for each stage of the tick (engine/tick_budget.hpp).
  TickBudgetOptions tick_budget;

  // Checks this struct and every module's options; the message names each bad field.
  Status validate() const;
  // Every key of the engine and its modules (engine.*, map.*, scan.*, ...), each module's
  // declared by its options struct.
  void declare_settings(SettingsScope root);
};

// Reads a configuration file's `key = value` lines ('#' starts a comment, blank lines are skipped)
// and hands each to `apply` with "path:line" to name it in messages; stops at the first error.
// A start-up operation (it reads the file).
Status read_config_lines(
    const std::string& path,
    const std::function<Status(const std::string& key, const std::string& value,
                               const std::string& where)>& apply);
// read_config_lines() into options, for the engine's keys alone; a run's file, which may hold the
// mission's keys too, goes through run_settings.hpp (EngineSettings::apply_file and
// tools::apply_run_settings do).
// Errors name the file and line.
Status apply_config_file(const std::string& path, EngineOptions& options);
// One setting, e.g. apply_config_value("map.resolution_m", "0.05", options, "--set").
Status apply_config_value(const std::string& key, const std::string& value, EngineOptions& options,
                          const std::string& where);
// Every key with its value, one `key = value` line each (the unit as a comment), every number in
// the shortest form that reads back to the same bits: --list-settings prints it, a replay log
// records it, and apply_config_file() on it rebuilds these options exactly.
std::string config_text(const EngineOptions& options);

}  // namespace sae::engine
