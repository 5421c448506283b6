#pragma once
// The engine's state, counters and tick observer: the types both the engine (engine.hpp) and its
// public API (sae_engine.hpp) hand out. Standard library and hal/ only, so the public API can
// expose them without any algorithm header.
#include <cstdint>

#include "hal/clock.hpp"

namespace sae::engine {

// finishing: the mission has ended and the base is held still while the SLAM back-end completes
// the optimisation and map rebuild it has in hand (bounded by EngineOptions::finish_timeout_s), so
// the map handed over agrees with the final pose graph.
// The engine's life cycle. A plain enum, not the HSM: every transition is a call from the
// integrator (configure, start, pause, stop, finish) checked in that call against one state, with
// no hierarchy, no events of its own and nothing that waits; the tick only reads it.
enum class EngineState {
  unconfigured,
  ready,
  calibrating,
  running,
  paused,
  stopped,
  finishing,
  finished
};
const char* to_string(EngineState state);

struct EngineCounters {
  std::uint64_t depth_frames = 0;
  std::uint64_t depth_faults = 0;
  std::uint64_t odometry_faults = 0;
  std::uint64_t imu_samples = 0;
  std::uint64_t gyro_faults = 0;
  std::uint64_t encoder_faults = 0;
  std::uint64_t keyframes_refused_capacity = 0;  // keyframe store full
  std::uint64_t snapshots = 0;
  std::uint64_t bumper_ticks = 0;
  std::uint64_t plans_sent = 0;
  std::uint64_t stereo_faults = 0;
  std::uint64_t zero_velocity_holds = 0;            // scheduled stops for a gyro bias update
  std::uint64_t zero_velocity_holds_timed_out = 0;  // of those, ended without one
  // Faults detected (each also in summary.json under "faults"):
  std::uint64_t camera_frames_missing = 0;  // keyframes whose camera read gave no new pair
  std::uint64_t camera_pairs_stale = 0;     // keyframes whose pair was too far from their time
  std::uint64_t imu_samples_rejected = 0;   // gyro samples non-finite, implausible or saturated
  std::uint64_t imu_samples_saturated = 0;  // of those, at the gyro's full scale
  std::uint64_t imu_spikes_rejected = 0;    // of those, in range but a step the wheels did not make
  std::uint64_t depth_dropouts = 0;         // depth frames without a single return (not used)
  std::uint64_t depth_frames_max_range = 0;  // depth frames mostly at max range (not used)
  std::uint64_t wheel_slip_detected = 0;     // updates where the encoders' turn left the gyro's
  std::uint64_t clock_jumps = 0;             // ticks that started more than 1.5 periods late
  std::uint64_t ticks_missed = 0;            // control periods those jumps skipped
  std::uint64_t watchdog_stops = 0;          // base stopped: a sensor silent past the watchdog
  std::uint64_t watchdog_recoveries = 0;     // every sensor back: driving resumed
  std::uint64_t watchdog_ticks = 0;          // ticks held still by the watchdog
  std::uint64_t kidnaps_detected =
      0;  // depth scans suddenly stopped fitting the map (counted only)
};

// Called after every tick of run() (the tools record trajectories and show progress here).
class TickObserver {
 public:
  virtual ~TickObserver() = default;
  virtual void after_tick(hal::TimeNs now_ns) = 0;
};

}  // namespace sae::engine
