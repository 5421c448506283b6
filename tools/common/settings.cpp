#include "tools/common/settings.hpp"

#include "engine/exploration_mission.hpp"

namespace sae::tools {

namespace {

// One key, the mission's (sae.*) or the engine's: the keys run_setting_keys() lists.
Status apply_run_setting(const std::string& key, const std::string& value, const std::string& where,
                         engine::EngineOptions& engine, fsm::SaeOptions& sae) {
  return key.rfind("sae.", 0) == 0 ? fsm::apply_sae_setting(key, value, sae, where)
                                   : engine::apply_config_value(key, value, engine, where);
}

}  // namespace

Status apply_run_settings(const std::string& config_path, const std::vector<std::string>& settings,
                          engine::EngineOptions& engine, fsm::SaeOptions& sae) {
  // What was typed, in order, so that options the validation refuses are named by the key, its
  // value and where it was set, not only by the struct field (issue 19).
  struct Applied {
    std::string key, value, where;
  };
  std::vector<Applied> applied;
  const engine::EngineOptions engine_before = engine;
  const fsm::SaeOptions sae_before = sae;
  const auto apply = [&](const std::string& key, const std::string& value,
                         const std::string& where) {
    const Status s = apply_run_setting(key, value, where, engine, sae);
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
  Status valid = engine.validate();
  if (valid) valid = sae.validate();
  if (valid) return valid;
  // The first setting that the options it started from refuse on its own is the one to name; a
  // refusal that no single setting makes comes from settings that meet (named together).
  for (const Applied& a : applied) {
    engine::EngineOptions one_engine = engine_before;
    fsm::SaeOptions one_sae = sae_before;
    apply_run_setting(a.key, a.value, a.where, one_engine, one_sae);
    Status alone = one_engine.validate();
    if (alone) alone = one_sae.validate();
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

std::string run_setting_keys(const engine::EngineOptions& engine, const fsm::SaeOptions& sae) {
  return engine::config_keys(engine) + fsm::sae_setting_keys(sae);
}

Status reserve_exploration_mission(const std::string& strategy, const algos::OccupancyOptions& map,
                                   fsm::SaeOptions sae_options, double footprint_radius_m,
                                   double fe_time_limit_s, fsm::SaeMission& sae, fsm::FeMission& fe,
                                   fsm::Mission*& mission) {
  return engine::reserve_exploration_mission(strategy, map, sae_options, footprint_radius_m,
                                             fe_time_limit_s, sae, fe, mission);
}

}  // namespace sae::tools
