#pragma once
// What differs between sae-sim's strategies, each written once: SAE, FE, the scripted route, the
// navigation on a saved map and the relocalisation test (--relocalise-poses). A strategy reserves
// its mission and sets the engine options it needs, drives the run, adds to the map picture,
// writes its own pictures, judges how the mission ended and writes its own part of
// summary.json. make_strategy() is the one place that reads the strategy's name.
#include <memory>
#include <string>
#include <vector>

#include "algos/map_file/loaded_map.hpp"
#include "engine/engine.hpp"
#include "fsm/missions/mission.hpp"
#include "fsm/missions/mission_options.hpp"
#include "fsm/missions/sae_mission.hpp"
#include "platform/replay/recording_hal.hpp"
#include "platform/sim/sim_backend.hpp"
#include "tools/common/outputs.hpp"
#include "tools/common/run_files.hpp"
#include "tools/common/scoring.hpp"
#include "tools/sae-sim/arguments.hpp"
#include "tools/sae-sim/run_observers.hpp"

namespace sae::tools::sae_sim {

// What a strategy reads, and may adjust, before the engine is built.
struct StrategySetup {
  engine::EngineOptions& options;
  fsm::MissionOptions& mission_options;
  const sim::SimBackend& sim;
  const sim::SimOptions& sim_options;
  const std::string& world_name;
  double duration_s;
  std::uint64_t navigate_poses;
};

// What a run is driven with.
struct RunContext {
  engine::Engine& engine;
  sim::SimBackend& sim;
  const sim::SimOptions& sim_options;
  const engine::EngineOptions& options;
  Recorder& recorder;
  const ExplorableArea& area;  // the true explorable area
  const algos::map_file::LoadedMap& saved_map;
  double duration_s;
  replay::RecordingHal* recording;  // --record, else nullptr
};

// What a strategy's outputs read after the run.
struct RunResult {
  const engine::Engine& engine;
  const sim::SimBackend& sim;
  const Recorder& recorder;
  const algos::map_file::LoadedMap& saved_map;
  double return_home_error_m;
  double control_period_s;
};

class Strategy {
 public:
  virtual ~Strategy() = default;
  // The name summary.json and the replay log carry.
  virtual const char* name() const = 0;
  // Reserves the mission (and adjusts the options it needs); before the engine is built.
  virtual Status set_up(StrategySetup& setup) = 0;
  virtual fsm::Mission& mission() = 0;
  // The mission's settings for the replay log; empty when it has none.
  virtual std::string mission_settings() const { return {}; }
  // The waypoints the mission drives, for the replay log and the map picture.
  virtual const std::vector<Point2>& waypoints() const { return no_waypoints_; }
  // Drives the run to its end (the default: to the time limit through the recorder, through the
  // replay recorder with --record). The status of the recording (ok without --record).
  virtual Status run(RunContext& run);
  virtual void add_to_overlay(const engine::Engine& engine, MapOverlay& overlay) const;
  // Pictures of the strategy's own, into `dir` (ending in '/').
  virtual Status write_pictures(const std::string& dir, const RunResult& result) const;
  // Narrows the engine's "mission completed" and termination text by the strategy's own rule.
  virtual void judge_end(bool& mission_completed, std::string& termination) const;
  // The strategy's own part of summary.json.
  virtual void write_summary(JsonWriter& json, const RunResult& result) const;

 private:
  std::vector<Point2> no_waypoints_;
};

// The relocalisation test when args.relocalise_poses > 0, else the strategy args.strategy names
// (parse_arguments checked it).
std::unique_ptr<Strategy> make_strategy(const Arguments& args);

}  // namespace sae::tools::sae_sim
