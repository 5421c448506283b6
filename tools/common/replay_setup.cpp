#include "tools/common/replay_setup.hpp"

#include <fstream>

#include "engine/run_settings.hpp"
#include "fsm/missions/mission_options.hpp"
#include "hal/core/input_file.hpp"
#include "tools/common/settings.hpp"

namespace sae::tools {

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

// Applies `key = value` lines; `where` names the record in messages.
template <class Apply>
Status apply_lines(const std::string& text, const std::string& where, Apply apply) {
  std::size_t start = 0;
  for (int line = 1; start < text.size(); ++line) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string content = text.substr(start, end - start);
    const auto hash = content.find('#');  // the unit comments of SettingsRegistry::text()
    if (hash != std::string::npos) content.resize(hash);
    content = trim(content);
    start = end + 1;
    if (content.empty()) continue;
    const auto eq = content.find('=');
    const std::string at = where + " line " + std::to_string(line);
    if (eq == std::string::npos) return Status::error(at + ": expected 'key = value'");
    const Status s = apply(trim(content.substr(0, eq)), trim(content.substr(eq + 1)), at);
    if (!s) return s;
  }
  return Status::ok();
}

}  // namespace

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
  Status s = apply_lines(meta.config.engine_config, path + ": config record", apply);
  if (!s) return s;
  // FE's settings were not recorded before FE had keys: those logs replay with its defaults.
  s = apply_lines(meta.mission.settings, path + ": mission record", apply);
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
