#include "engine/exploration_mission.hpp"

#include <algorithm>

namespace sae::engine {

Status reserve_exploration_mission(const std::string& strategy, const algos::OccupancyOptions& map,
                                   const fsm::MissionOptions& options, double footprint_radius_m,
                                   double time_limit_s, fsm::SaeMission& sae, fsm::FeMission& fe,
                                   fsm::Mission*& mission) {
  mission = nullptr;
  if (strategy != "sae" && strategy != "fe")
    return Status::error("strategy '" + strategy + "' is not an exploration (sae, fe)");
  algos::OccupancyGrid geometry;  // start-up only: the snapshot geometry the planners size for
  Status s = geometry.reserve(map);
  if (!s) return s.with_context("engine configuration");
  fsm::ExplorationOptions exploration = options.exploration;
  exploration.explorer.costmap.footprint_radius_m = footprint_radius_m;
  if (strategy == "sae") {
    fsm::SaeOptions sae_options = options.sae;
    sae_options.max_discovery_s = std::min(sae_options.max_discovery_s, time_limit_s);
    s = sae.reserve(exploration, sae_options, geometry);
    mission = &sae;
  } else {
    fsm::FeMissionOptions fe_options = options.fe;
    fe_options.max_exploration_s = std::min(fe_options.max_exploration_s, time_limit_s);
    s = fe.reserve(exploration, fe_options, geometry);
    mission = &fe;
  }
  if (!s) {
    mission = nullptr;
    return s.with_context(strategy + " mission");
  }
  return Status::ok();
}

Status check_settings_together(const EngineOptions& engine, const fsm::MissionOptions& mission) {
  const int max_features = engine.visual.perception.features.max_features;
  if (mission.sae.alc.view_score_threshold >= max_features)
    return Status::error(
        "sae.view_score_threshold = " + std::to_string(mission.sae.alc.view_score_threshold) +
        " features is not below visual.max_features = " + std::to_string(max_features) +
        ": a keyframe scores at most the features kept, so no lighthouse would "
        "ever be made");
  return Status::ok();
}

}  // namespace sae::engine
