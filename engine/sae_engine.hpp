#pragma once
// The engine's public API: the one header a firmware main includes (installed as
// <sae/engine/sae_engine.hpp>). It exposes what a firmware needs and nothing of the algorithms:
// settings loaded from a configuration file and KEY=VALUE lines, an engine created on a HAL with
// an exploration mission (everything reserved there, at start-up), commands, ticks, and what the
// engine reports (state, pose, counters, tick statistics, the memory budget). The engine itself,
// its options structs and the missions stay behind two opaque pointers: this header reaches only
// hal/ and the engine's own small value types, so a firmware build never sees algos/ or fsm/.
//
// Costs: create() allocates (it is the start-up); tick() and run() call through one pointer and
// allocate nothing (tests/alloc/alloc_qcs605_end_to_end.cpp counts it).
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "engine/engine_types.hpp"
#include "engine/tick_statistics.hpp"
#include "hal/hal.hpp"
#include "hal/support/pose2.hpp"
#include "hal/support/status.hpp"

namespace sae::engine {

// The engine's and the mission's settings, as sae-run takes them: one registry of the engine keys
// and the mission's (explore.* for both explorations, fe.*, sae.*); `sae-run --list-settings`
// lists them with defaults and units.
class EngineSettings {
 public:
  EngineSettings();
  ~EngineSettings();
  EngineSettings(const EngineSettings& other);
  EngineSettings& operator=(const EngineSettings& other);

  // `key = value` lines of any keys ('#' comments); errors name the file and line.
  Status apply_file(const std::string& path);
  // One setting; `where` names it in errors (e.g. "--set map.resolution_m=0.05").
  Status apply(const std::string& key, const std::string& value, const std::string& where);
  // Checks every setting, and the ones that meet across modules; the message names each bad one.
  Status validate() const;
  // Every key with its current value, one per line: a file apply_file() reads back unchanged.
  std::string keys() const;
  double control_rate_hz() const;

 private:
  friend class SaeEngine;
  struct Options;
  std::unique_ptr<Options> options_;
};

enum class Exploration { sae, frontier };

struct MissionChoice {
  Exploration strategy = Exploration::sae;
  double footprint_radius_m = 0.0;  // the base's (board file: base.footprint_radius_m); > 0
  double time_limit_s = 7200.0;     // caps exploration (SAE's discovery, FE's exploration)
};

// What the engine reports after a tick.
struct EngineReport {
  EngineState state = EngineState::unconfigured;
  Pose2 pose_map;  // the believed pose in the map frame
  double distance_m = 0.0;
  std::size_t keyframes = 0;
  std::uint64_t output_hash = 0;  // equal on every platform for the same inputs
  hal::VelocityCommand last_command;
  bool mission_ended = false;
  bool mission_succeeded = false;
  const char* termination = "";  // why the mission ended ("" while running)
};

class SaeEngine {
 public:
  // Validates the settings, reserves the mission and every capacity of the engine against its
  // memory budget (refusing one over budget with the whole table) and returns the engine, ready
  // to start. `hal` must outlive it.
  static Status create(hal::Hal hal, const EngineSettings& settings, const MissionChoice& mission,
                       std::unique_ptr<SaeEngine>& engine);
  ~SaeEngine();
  SaeEngine(const SaeEngine&) = delete;
  SaeEngine& operator=(const SaeEngine&) = delete;

  // start(): calibrate the gyro standing still, then explore. pause(): hold still; resume().
  // stop(): the mission ends and the base is braked; the next ticks command zero.
  void start();
  void pause();
  void resume();
  void stop();
  // One tick at the current HAL time (a firmware with its own scheduler calls this at the
  // control rate), or run(): ticks to absolute deadlines on the HAL clock until the mission ends,
  // stop() is called (e.g. from `observer`) or `max_duration_s` of HAL time has passed.
  void tick();
  void run(double max_duration_s, TickObserver* observer = nullptr);

  EngineState state() const;
  EngineReport report() const;
  const EngineCounters& counters() const;
  const TickStatistics& statistics() const;  // per stage: thread CPU ms and work units
  std::size_t reserved_bytes() const;
  std::size_t budget_bytes() const;
  std::string budget_table() const;  // every reservation, one per line

 private:
  struct Parts;
  explicit SaeEngine(std::unique_ptr<Parts> parts);
  std::unique_ptr<Parts> parts_;
};

}  // namespace sae::engine
