#pragma once
// The exploration mission of a run, reserved for snapshots of the engine's map with the base's
// footprint: shared by the public API (sae_engine.cpp) and the tools (tools/common/settings.hpp).
#include <string>

#include "algos/mapping/occupancy_grid.hpp"
#include "engine/engine_options.hpp"
#include "fsm/missions/fe_mission.hpp"
#include "fsm/missions/mission_options.hpp"
#include "fsm/missions/sae_mission.hpp"
#include "hal/support/status.hpp"

namespace sae::engine {

// "sae" or "fe" (any other strategy is refused). time_limit_s, the run's, caps FE's exploration
// (fe.max_exploration_s) and SAE's discovery (sae.max_discovery_s). `mission` points at the one
// reserved. Start-up only.
Status reserve_exploration_mission(const std::string& strategy, const algos::OccupancyOptions& map,
                                   const fsm::MissionOptions& options, double footprint_radius_m,
                                   double time_limit_s, fsm::SaeMission& sae, fsm::FeMission& fe,
                                   fsm::Mission*& mission);

// Settings that are each valid but mean nothing together, checked where the engine and the
// mission meet: a lighthouse threshold (sae.view_score_threshold) at or above what the feature
// extractor can score (visual.max_features) would never make a lighthouse.
Status check_settings_together(const EngineOptions& engine, const fsm::MissionOptions& mission);

}  // namespace sae::engine
