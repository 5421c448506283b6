#pragma once
// The settings of a run's exploration mission: what FE and SAE share (explore.*), FE's own (fe.*)
// and SAE's own (sae.*). Whichever mission runs reads the shared part from here, so a tuned beta
// or home tolerance is the same for both strategies of a comparison.
#include <string>

#include "fsm/missions/exploration_options.hpp"
#include "fsm/missions/fe_mission.hpp"
#include "fsm/missions/sae_options.hpp"
#include "hal/support/settings_registry.hpp"
#include "hal/support/status.hpp"

namespace sae::fsm {

struct MissionOptions {
  ExplorationOptions exploration;
  FeMissionOptions fe;
  SaeOptions sae;

  Status validate() const;
  // explore.*, fe.* and sae.* (SAE's renamed keys are refused with their new names).
  void declare_settings(SettingsScope root);
};

// The mission's keys and values as configuration lines (SettingsRegistry::text), what a replay
// log records for the mission.
std::string mission_settings_text(const MissionOptions& options);

}  // namespace sae::fsm
