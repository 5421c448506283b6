#include "tools/common/replay_setup.hpp"

#include <fstream>

#include "fsm/sae_options.hpp"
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
    const std::string content = trim(text.substr(start, end - start));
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
  Status s = apply_lines(meta.config.engine_config, path + ": config record",
                         [&](const std::string& k, const std::string& v, const std::string& at) {
                           return engine::apply_config_value(k, v, options, at);
                         });
  if (!s) return s;
  fsm::SaeOptions sae_options;
  if (meta.mission.strategy == "sae") {
    s = apply_lines(meta.mission.settings, path + ": mission record",
                    [&](const std::string& k, const std::string& v, const std::string& at) {
                      return fsm::apply_sae_setting(k, v, sae_options, at);
                    });
    if (!s) return s;
  }
  for (const std::string& kv : settings) {
    const auto eq = kv.find('=');
    const std::string key = kv.substr(0, eq);
    s = key.rfind("sae.", 0) == 0
            ? fsm::apply_sae_setting(key, kv.substr(eq + 1), sae_options, "--set " + kv)
            : engine::apply_config_value(key, kv.substr(eq + 1), options, "--set " + kv);
    if (!s) return s;
  }

  if (meta.mission.strategy == "route") {
    s = mission.route.reserve(fsm::RouteOptions{});
    if (s)
      s = mission.route.set_route(meta.mission.waypoints.data(), meta.mission.waypoints.size());
    mission.mission = &mission.route;
  } else if (meta.mission.strategy == "sae" || meta.mission.strategy == "fe") {
    // SAE's discovery cap came with its recorded settings.
    s = reserve_exploration_mission(meta.mission.strategy, options.map, sae_options,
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
