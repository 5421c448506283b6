#pragma once
// sae-sim's navigation run on a saved map (issue 15), judged against the simulator's truth on the
// tool side only: the goals reached (within 0.3 m of the true goal, no collision on the leg), the
// relocalisations (correct / wrong against the true keyframe pose), the time the relocaliser was
// lost and the mission in recovery, and the paper's Fig. 7 heatmap. Nothing here reaches the
// engine.
#include <cstdint>
#include <string>
#include <vector>

#include "algos/map_file/loaded_map.hpp"
#include "engine/engine.hpp"
#include "fsm/missions/navigate_mission.hpp"
#include "platform/sim/sim_backend.hpp"
#include "tools/common/run_files.hpp"

namespace sae::tools {

// Goals within this of the truth count as reached (the 0.3 m).
constexpr double kGoalReachedM = 0.3;

struct NavigationGoalResult {
  Point2 goal;         // map frame (the true start pose)
  bool ended = false;  // the mission ended the leg
  bool mission_reached = false;
  double true_error_m = 0.0;  // true position at the leg's end to the goal
  std::uint64_t collisions = 0;
  double end_time_s = 0.0;
  bool reached = false;  // judged: mission reached, within kGoalReachedM of the truth, no contact
};

// Wraps the run's recorder (trajectories, keyframe truth) and watches the mission's goal records.
class NavigationObserver final : public engine::TickObserver {
 public:
  NavigationObserver(const engine::Engine& engine, const sim::SimBackend& sim,
                     const fsm::NavigateMission& mission, engine::TickObserver& recorder,
                     const std::vector<Pose2>& goals_map);
  void after_tick(hal::TimeNs now_ns) override;

  std::vector<NavigationGoalResult> goals;
  std::uint64_t lost_ticks = 0;
  std::uint64_t ticks = 0;

 private:
  const engine::Engine& engine_;
  const sim::SimBackend& sim_;
  const fsm::NavigateMission& mission_;
  engine::TickObserver& recorder_;
  std::size_t records_seen_ = 0;
  std::uint64_t collisions_at_leg_start_ = 0;
};

// Writes the "navigation" object of summary.json. `keyframe_truth` / `keyframe_distance_m`: per
// live keyframe, its true pose (map frame) and the distance driven when it was taken.
// `saved_map`: the map navigated in, whose keyframes' phases split the relocalisations
// ("relocalisations_by_phase": by the phase the matched saved keyframe was taken in).
void write_navigation_summary(
    JsonWriter& json, const engine::Engine& engine, const algos::map_file::LoadedMap& saved_map,
    const fsm::NavigateMission& mission, const NavigationObserver& observer,
    const std::vector<Pose2>& keyframe_truth, const std::vector<double>& keyframe_distance_m,
    double return_home_error_m, std::uint64_t collisions, double period_s);

// The paper's Fig. 7 on the saved map: the cells the robot truly drove through in light blue,
// each relocalisation at its keyframe's true cell (0.25 m squares) shaded from light to dark blue
// by count, and cells where relocalisations repeated without the robot moving (less than 0.1 m
// driven since the previous one) in red.
Status write_relocalisation_heatmap(const std::string& path, const algos::OccupancyGrid& map,
                                    const std::vector<Pose2>& route_map,
                                    const algos::MapRelocaliser& relocaliser,
                                    const std::vector<Pose2>& keyframe_truth,
                                    const std::vector<double>& keyframe_distance_m);

}  // namespace sae::tools
