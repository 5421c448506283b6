#include "tools/common/settings.hpp"

#include <cstdio>

#include "engine/exploration_mission.hpp"
#include "engine/run_settings.hpp"
#include "tools/common/exit_codes.hpp"

namespace sae::tools {

namespace {

Status validate_run(const engine::EngineOptions& engine, const fsm::MissionOptions& mission) {
  Status s = engine.validate();
  if (s) s = mission.validate();
  if (s) s = engine::check_settings_together(engine, mission);
  return s;
}

}  // namespace

Status apply_run_settings(const std::string& config_path, const std::vector<std::string>& settings,
                          engine::EngineOptions& engine, fsm::MissionOptions& mission,
                          const ToolSettings& tool) {
  // What was typed, in order, so that options the validation refuses are named by the key, its
  // value and where it was set, not only by the struct field (issue 19).
  struct Applied {
    std::string key, value, where;
  };
  std::vector<Applied> applied;
  const engine::EngineOptions engine_before = engine;
  const fsm::MissionOptions mission_before = mission;
  SettingsRegistry registry;
  engine::declare_run_settings(engine, mission, registry);
  if (tool.declare) tool.declare(registry.root());
  const auto apply = [&](const std::string& key, const std::string& value,
                         const std::string& where) {
    const Status s = registry.apply(key, value, where);
    if (s) applied.push_back({key, value, where});
    return s;
  };
  if (!config_path.empty()) {
    // The file takes every key --set takes (it refused the sae.* ones before: issue 19).
    const Status s = engine::read_config_lines(config_path, apply);
    if (!s) return s;
  }
  for (const std::string& kv : settings) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos) return Status::error("--set " + kv + ": expected KEY=VALUE");
    const Status s = apply(kv.substr(0, eq), kv.substr(eq + 1), "--set " + kv);
    if (!s) return s;
  }
  if (tool.validate) {
    const Status s = tool.validate();
    if (!s) return s;
  }
  const Status valid = validate_run(engine, mission);
  if (valid) return valid;
  // The first setting that the options it started from refuse on its own is the one to name; a
  // refusal that no single setting makes comes from settings that meet (named together).
  for (const Applied& a : applied) {
    engine::EngineOptions one_engine = engine_before;
    fsm::MissionOptions one_mission = mission_before;
    engine::apply_run_setting(a.key, a.value, a.where, one_engine, one_mission);
    const Status alone = validate_run(one_engine, one_mission);
    // "--set KEY=VALUE" already says what was typed; a file's line is named with it.
    if (!alone)
      return alone.with_context(
          a.where.rfind("--set ", 0) == 0 ? a.where : a.where + ": " + a.key + " = " + a.value);
  }
  std::string named;
  for (const Applied& a : applied)
    named += (named.empty() ? "" : ", ") +
             (a.where.rfind("--set ", 0) == 0 ? a.where : a.where + " (" + a.key + ")");
  return valid.with_context("the settings " + (named.empty() ? std::string("(none)") : named) +
                            " together");
}

std::string run_setting_keys(const engine::EngineOptions& engine,
                             const fsm::MissionOptions& mission, const ToolSettings& tool) {
  return engine::run_settings_text(engine, mission, tool.declare);
}

std::optional<int> settle_run_settings(const char* tool, const std::string& config_path,
                                       const std::vector<std::string>& settings, bool list_settings,
                                       engine::EngineOptions& engine, fsm::MissionOptions& mission,
                                       const ToolSettings& tool_settings) {
  const Status s = apply_run_settings(config_path, settings, engine, mission, tool_settings);
  if (!s) {
    std::fprintf(stderr, "%s: %s\n", tool, s.message().c_str());
    return kExitBadInput;
  }
  if (!list_settings) return std::nullopt;
  std::fputs(run_setting_keys(engine, mission, tool_settings).c_str(), stdout);
  return kExitOk;
}

Status reserve_exploration_mission(const std::string& strategy, const algos::OccupancyOptions& map,
                                   const fsm::MissionOptions& options, double footprint_radius_m,
                                   double time_limit_s, fsm::SaeMission& sae, fsm::FeMission& fe,
                                   fsm::Mission*& mission) {
  return engine::reserve_exploration_mission(strategy, map, options, footprint_radius_m,
                                             time_limit_s, sae, fe, mission);
}

}  // namespace sae::tools
