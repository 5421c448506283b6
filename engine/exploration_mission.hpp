#pragma once
// The exploration mission of a run, reserved for snapshots of the engine's map with the base's
// footprint: shared by the public API (sae_engine.cpp) and the tools (tools/common/settings.hpp).
#include <string>

#include "algos/mapping/occupancy_grid.hpp"
#include "fsm/fe_mission.hpp"
#include "fsm/sae_mission.hpp"
#include "fsm/sae_options.hpp"
#include "hal/core/status.hpp"

namespace sae::engine {

// "sae" or "fe" (any other strategy is refused); fe_time_limit_s caps FE's exploration (SAE's cap
// is max_discovery_s in its options). `mission` points at the one reserved. Start-up only.
Status reserve_exploration_mission(const std::string& strategy, const algos::OccupancyOptions& map,
                                   fsm::SaeOptions sae_options, double footprint_radius_m,
                                   double fe_time_limit_s, fsm::SaeMission& sae, fsm::FeMission& fe,
                                   fsm::Mission*& mission);

}  // namespace sae::engine
