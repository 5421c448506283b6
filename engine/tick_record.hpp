#pragma once
// What one tick decided, for record and replay: the tick's number and time, the engine and
// mission states, the drive command, the output hash, and five running sub-hashes that say which
// part of the engine a divergence started in. Each sub-hash folds, once per tick, the state of its
// part after the tick (perception, grid, SLAM, mission, motion), so two runs agree on a sub-hash at
// tick N exactly when that part agreed at every tick up to N. They are read from state the engine
// keeps anyway; nothing here feeds back into a decision.
#include <cstdint>

#include "hal/clock.hpp"

namespace sae::engine {

struct TickEnd {
  std::uint64_t tick = 0;          // 1 for the first tick of the run
  hal::TimeNs now_ns = 0;          // the HAL time the tick ran at
  std::uint8_t engine_state = 0;   // EngineState
  std::uint8_t mission_state = 0;  // fsm::MissionState
  double linear_m_s = 0.0;         // the command written this tick
  double angular_rad_s = 0.0;
  std::uint64_t output_hash = 0;
  // Pose estimate, dead reckoning, scan and keyframe count, device counters.
  std::uint64_t perception_hash = 0;
  // The world snapshot's grid cells, folded when a snapshot is taken (the cells it changed).
  std::uint64_t grid_hash = 0;
  // Pose graph size, loop closures, optimisations, rebuilds, map-from-odometry correction.
  std::uint64_t slam_hash = 0;
  // Mission state, plans sent and every plan's content, the uncertainty reference.
  std::uint64_t mission_hash = 0;
  // The motion planner's status and the command.
  std::uint64_t motion_hash = 0;
};

}  // namespace sae::engine
