#include "tools/common/replay_setup.hpp"

#include <fstream>

#include "engine/run_settings.hpp"
#include "fsm/missions/mission_options.hpp"
#include "hal/support/input_file.hpp"
#include "hal/support/key_value_text.hpp"
#include "tools/common/settings.hpp"

namespace sae::tools {

Status open_replay_log(const std::string& path, replay::LogReader& log) {
  std::vector<std::uint8_t> bytes;
  // About 15 MB a minute with the camera: 4 GiB is over four hours, and more than a desk
  // replays in memory.
  const Status read = read_input_file(path, std::uint64_t{4} << 30, bytes);
  if (!read) return read;
  return log.open(std::move(bytes), path);
}

Status configure_from_log(const replay::LogReader& log, const std::string& path,
                          const std::vector<std::string>& settings, engine::EngineOptions& options,
                          ReplayMission& mission) {
  const replay::LogMetadata& meta = log.metadata();
  fsm::MissionOptions mission_options;
  SettingsRegistry registry;
  engine::declare_run_settings(options, mission_options, registry);
  // A log recorded before a key was renamed names the old key.
  registry.follow_renamed_keys();
  const auto apply = [&registry](const std::string& k, const std::string& v,
                                 const std::string& at) { return registry.apply(k, v, at); };
  // The records hold SettingsRegistry::text(): `key = value` lines with the units as comments.
  const auto record_lines = [&path](const char* record) {
    return [where = path + ": " + record](int line) {
      return where + " line " + std::to_string(line);
    };
  };
  Status s = apply_key_value_text(meta.config.engine_config, record_lines("config record"), apply);
  if (!s) return s;
  // FE's settings were not recorded before FE had keys: those logs replay with its defaults.
  s = apply_key_value_text(meta.mission.settings, record_lines("mission record"), apply);
  if (!s) return s;
  SettingsRegistry typed;  // what the user types now: a renamed key is refused with its new name
  engine::declare_run_settings(options, mission_options, typed);
  for (const std::string& kv : settings) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos) return Status::error("--set " + kv + ": expected KEY=VALUE");
    s = typed.apply(kv.substr(0, eq), kv.substr(eq + 1), "--set " + kv);
    if (!s) return s;
  }

  if (meta.mission.strategy == "route") {
    s = mission.route.reserve(fsm::RouteOptions{});
    if (s)
      s = mission.route.set_route(meta.mission.waypoints.data(), meta.mission.waypoints.size());
    mission.mission = &mission.route;
  } else if (meta.mission.strategy == "sae" || meta.mission.strategy == "fe") {
    // The recorded settings, capped by the recorded time limit as the run was.
    s = reserve_exploration_mission(meta.mission.strategy, options.map, mission_options,
                                    meta.mission.footprint_radius_m, meta.mission.time_limit_s,
                                    mission.sae, mission.fe, mission.mission);
  } else {
    return Status::error(path + ": mission record: strategy '" + meta.mission.strategy +
                         "' cannot be replayed (known: sae, fe, route)");
  }
  if (!s) return s.with_context(path + ": mission record");
  return Status::ok();
}

}  // namespace sae::tools
