#include "fsm/missions/mission_options.hpp"

namespace sae::fsm {

Status MissionOptions::validate() const {
  Status s = exploration.validate();
  if (s) s = fe.validate();
  if (s) s = sae.validate();
  return s;
}

void MissionOptions::declare_settings(SettingsScope root) {
  exploration.declare_settings(root.scope("explore"));
  fe.declare_settings(root.scope("fe"));
  sae.declare_settings(root.scope("sae"));
}

std::string mission_settings_text(const MissionOptions& options) { return settings_text(options); }

}  // namespace sae::fsm
