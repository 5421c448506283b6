#pragma once
// Parts of sae-sim's summary.json that read the engine against the simulator's truth: the visual
// front-end's loop closures, the relocalisations against a loaded map, and the missions' own
// figures (goal loop, SAE's lighthouses, ALC and phases).
#include <vector>

#include "engine/engine.hpp"
#include "fsm/missions/sae_mission.hpp"
#include "fsm/planners/frontier_goal_loop.hpp"
#include "hal/support/pose2.hpp"
#include "tools/common/run_files.hpp"

namespace sae::tools::sae_sim {

// Loop-closure quality (false closures, recall) and the front-end's counters. `truth` and
// `distance_m`: per live keyframe, its true pose (map frame) and the distance driven at it.
void write_visual_summary(tools::JsonWriter& json, const engine::Engine& engine,
                          const std::vector<Pose2>& truth, const std::vector<double>& distance_m);
// Relocalisations against a loaded map and the first false ones.
void write_relocalisation_summary(tools::JsonWriter& json, const engine::Engine& engine,
                                  const std::vector<Pose2>& truth, bool map_loaded);
// The goal loop's counters (FE and SAE).
void write_goal_statistics(tools::JsonWriter& json, const fsm::GoalLoopStatistics& st);
// A mission machine's plan counts and the state it ended in (plans_sent, motion_failures,
// planning_failures, final_state): the SAE and the navigation summaries write the same keys.
void write_step_statistics(tools::JsonWriter& json, const fsm::StepStatistics& st,
                           const fsm::MissionMachine& mission);
// SAE's exploration times, goals, lighthouses, ALC, transitions and phases.
void write_sae_summary(tools::JsonWriter& json, const fsm::SaeMission& sae);

}  // namespace sae::tools::sae_sim
