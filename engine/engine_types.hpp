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
};

// Called after every tick of run() (the tools record trajectories and show progress here).
class TickObserver {
 public:
  virtual ~TickObserver() = default;
  virtual void after_tick(hal::TimeNs now_ns) = 0;
};

}  // namespace sae::engine
