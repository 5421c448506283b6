#include "tools/common/fault_summary.hpp"

namespace sae::tools {

void write_fault_summary(JsonWriter& json, const sim::SimBackend& sim,
                         const engine::Engine& engine) {
  const sim::FaultCounters& f = sim.fault_counters();
  const engine::EngineCounters& c = engine.counters();
  const algos::VisualCounters& v = engine.visual().counters();
  json.begin_object("faults");
  json.begin_object("injected")
      .value("depth_blackout_frames", f.depth_blackout_frames)
      .value("depth_fault_reads", f.depth_fault_reads)
      .value("depth_dropout_frames", f.depth_dropout_frames)
      .value("depth_max_range_frames", f.depth_max_range_frames)
      .value("odometry_fault_reads", f.odometry_fault_reads)
      .value("wheel_slip_steps", f.wheel_slip_steps)
      .value("stereo_fault_reads", f.stereo_fault_reads)
      .value("stereo_frames_dropped", f.stereo_frames_dropped)
      .value("imu_samples_dropped", f.imu_samples_dropped)
      .value("imu_samples_stuck", f.imu_samples_stuck)
      .value("imu_spikes", f.imu_spikes)
      .value("imu_samples_saturated", f.imu_samples_saturated)
      .value("kidnaps", f.kidnaps)
      .value("clock_jumps", f.clock_jumps)
      .value("wrong_loop_candidates", v.test_wrong_candidates)
      .end_object();
  json.begin_object("detected")
      .value("camera_frames_missing", c.camera_frames_missing)
      .value("camera_pairs_stale", c.camera_pairs_stale)
      .value("stereo_faults", c.stereo_faults)
      .value("imu_samples_rejected", c.imu_samples_rejected)
      .value("imu_samples_saturated", c.imu_samples_saturated)
      .value("imu_spikes_rejected", c.imu_spikes_rejected)
      .value("gyro_fault_ticks", c.gyro_faults)
      .value("depth_dropouts", c.depth_dropouts)
      .value("depth_frames_max_range", c.depth_frames_max_range)
      .value("depth_faults", c.depth_faults)
      .value("odometry_faults", c.odometry_faults)
      .value("wheel_slip_detected", c.wheel_slip_detected)
      .value("clock_jumps", c.clock_jumps)
      .value("ticks_missed", c.ticks_missed)
      .value("watchdog_stops", c.watchdog_stops)
      .value("watchdog_recoveries", c.watchdog_recoveries)
      .value("watchdog_ticks", c.watchdog_ticks)
      .value("wrong_loop_candidates_accepted", v.test_wrong_candidates_accepted)
      .value("kidnaps_detected", c.kidnaps_detected)
      .end_object();
  json.end_object();
}

}  // namespace sae::tools
