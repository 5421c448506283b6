#include "engine/exploration_mission.hpp"

namespace sae::engine {

Status reserve_exploration_mission(const std::string& strategy, const algos::OccupancyOptions& map,
                                   fsm::SaeOptions sae_options, double footprint_radius_m,
                                   double fe_time_limit_s, fsm::SaeMission& sae, fsm::FeMission& fe,
                                   fsm::Mission*& mission) {
  mission = nullptr;
  if (strategy != "sae" && strategy != "fe")
    return Status::error("strategy '" + strategy + "' is not an exploration (sae, fe)");
  algos::OccupancyGrid geometry;  // start-up only: the snapshot geometry the planners size for
  Status s = geometry.reserve(map);
  if (!s) return s.with_context("engine configuration");
  if (strategy == "sae") {
    sae_options.explorer.costmap.footprint_radius_m = footprint_radius_m;
    s = sae.reserve(sae_options, geometry);
    mission = &sae;
  } else {
    fsm::FeMissionOptions fe_options;
    fe_options.explorer.costmap.footprint_radius_m = footprint_radius_m;
    fe_options.max_exploration_s = fe_time_limit_s;
    s = fe.reserve(fe_options, geometry);
    mission = &fe;
  }
  if (!s) {
    mission = nullptr;
    return s.with_context(strategy + " mission");
  }
  return Status::ok();
}

}  // namespace sae::engine
