#include "tools/sae-eval/episodes.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <system_error>
#include <tuple>

#include "hal/support/input_file.hpp"
#include "tools/common/outputs.hpp"

namespace sae::tools::eval {

namespace {
std::string drift_text(double drift) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", drift);
  return text;
}
std::string make_key(const std::string& world, std::uint64_t seed, double drift,
                     const std::string& strategy) {
  return world + "|" + std::to_string(seed) + "|" + drift_text(drift) + "|" + strategy;
}
bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}
}  // namespace

std::string Episode::key() const { return make_key(world.name, seed, drift, strategy); }
std::string EpisodeResult::key() const { return make_key(world, seed, drift, strategy); }

bool is_relocalisation(const std::string& strategy) { return strategy.rfind("reloc-", 0) == 0; }

Episode relocalisation_of(const Episode& exploration, const std::string& map_path,
                          std::size_t poses) {
  Episode e = exploration;
  e.strategy = "reloc-" + exploration.strategy;
  e.load_map = map_path;
  e.relocalise_poses = poses;
  return e;
}

bool is_navigation(const std::string& strategy) { return strategy.rfind("nav-", 0) == 0; }
bool is_map_test(const std::string& strategy) {
  return is_relocalisation(strategy) || is_navigation(strategy);
}

Episode navigation_of(const Episode& exploration, const std::string& map_path, std::size_t poses) {
  Episode e = exploration;
  e.strategy = "nav-" + exploration.strategy;
  e.load_map = map_path;
  e.navigate_poses = poses;
  return e;
}

std::vector<Episode> make_episodes(const std::vector<WorldSpec>& worlds, std::uint64_t seeds,
                                   const std::vector<double>& drifts,
                                   const std::vector<std::string>& strategies) {
  std::vector<Episode> out;
  for (const WorldSpec& w : worlds)
    for (std::uint64_t s = 1; s <= seeds; ++s)
      for (const double d : drifts)
        for (const std::string& strategy : strategies) out.push_back({w, s, d, strategy, "", 0});
  return out;
}

std::vector<Episode> shard(const std::vector<Episode>& all, std::size_t index, std::size_t count) {
  std::vector<Episode> out;
  std::size_t group = 0;
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (i > 0 && (all[i].world.name != all[i - 1].world.name || all[i].seed != all[i - 1].seed ||
                  all[i].drift != all[i - 1].drift))
      ++group;
    if (group % count == index) out.push_back(all[i]);
  }
  return out;
}

Status find_worlds(const std::string& dir, std::vector<WorldSpec>& out,
                   std::vector<std::string>& skipped) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return Status::error(dir + ": no such folder");
  std::vector<std::string> paths, images;
  std::set<std::string> folders_with_yaml;
  for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (!it->is_regular_file(ec)) continue;
    const std::string p = it->path().string();
    if (ends_with(p, ".yaml") || ends_with(p, ".json")) paths.push_back(p);
    if (ends_with(p, ".yaml")) folders_with_yaml.insert(it->path().parent_path().string());
    if (ends_with(p, ".pgm") || ends_with(p, ".png")) images.push_back(p);
  }
  if (ec) return Status::error(dir + ": cannot list (" + ec.message() + ")");
  std::sort(images.begin(), images.end());
  for (const std::string& p : images)
    if (folders_with_yaml.count(fs::path(p).parent_path().string()) == 0)
      skipped.push_back(p +
                        ": not run: an occupancy image with no map_server *.yaml beside it "
                        "(its metric scale and origin are unknown)");
  if (paths.empty()) return Status::error(dir + ": no map (*.yaml or *.json) under this folder");
  std::sort(paths.begin(), paths.end());
  for (const std::string& p : paths) {
    const fs::path path(p);
    // ROS maps are usually <name>/map.yaml: the folder names the world.
    std::string name = path.stem().string();
    if (name == "map" && path.has_parent_path()) name = path.parent_path().filename().string();
    std::string unique = name;
    for (int k = 2;
         std::any_of(out.begin(), out.end(), [&](const WorldSpec& w) { return w.name == unique; });
         ++k)
      unique = name + "-" + std::to_string(k);
    out.push_back({unique, p, 0});
  }
  return Status::ok();
}

std::string identity_settings(double duration_s, std::size_t relocalisation_poses,
                              std::size_t navigation_poses,
                              const std::vector<std::string>& settings) {
  char text[128];
  std::snprintf(text, sizeof text,
                "duration_s=%.17g; relocalisation_poses=%zu; navigation_poses=%zu; set=",
                duration_s, relocalisation_poses, navigation_poses);
  std::string out = text;
  for (std::size_t i = 0; i < settings.size(); ++i) out += (i ? "," : "") + settings[i];
  return out;
}

Status check_identity(const RunIdentity& expected, const EpisodeResult& record,
                      const std::string& where) {
  if (!record.has_identity) return Status::ok();
  if (record.identity.build != expected.build)
    return Status::error(where + ": episode " + record.key() + " was run by build '" +
                         record.identity.build + "', this run is build '" + expected.build + "'");
  if (record.identity.settings != expected.settings)
    return Status::error(where + ": episode " + record.key() + " was run with settings '" +
                         record.identity.settings + "', this run's are '" + expected.settings +
                         "'");
  return Status::ok();
}

std::string file_hash(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "";
  std::uint64_t h = 1469598103934665603ull;
  char buffer[65536];
  while (in) {
    in.read(buffer, sizeof buffer);
    const std::streamsize n = in.gcount();
    for (std::streamsize i = 0; i < n; ++i)
      h = (h ^ static_cast<unsigned char>(buffer[i])) * 1099511628211ull;
  }
  if (in.bad()) return "";
  char text[24];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(h));
  return text;
}

Status check_inputs(const EpisodeInputs& recorded, const std::string& world_hash_now,
                    const std::string& map_hash_now, const std::string& episode_key,
                    const std::string& where) {
  const auto check = [&](const char* what, const std::string& file, const std::string& hash,
                         const std::string& now) {
    if (file.empty() || hash == now) return Status::ok();
    return Status::error(where + ": episode " + episode_key + " ran on " + what + " " + file +
                         " (hash " + hash + "), which " +
                         (now.empty() ? std::string("no longer loads")
                                      : "has changed since (hash now " + now + ")") +
                         ": its results would be mixed with results of another");
  };
  const Status world =
      check("the world file", recorded.world_file, recorded.world_hash, world_hash_now);
  if (!world) return world;
  return check("the saved map", recorded.map_file, recorded.map_hash, map_hash_now);
}

std::string result_line(const Episode& episode, bool ok, const std::string& message, double wall_s,
                        const std::string& summary_json, const RunIdentity* identity,
                        const EpisodeInputs* inputs) {
  std::ostringstream line;
  char wall[32];
  std::snprintf(wall, sizeof wall, "%.3f", wall_s);
  line << "{\"world\": \"" << json_escape(episode.world.name) << "\", \"seed\": " << episode.seed
       << ", \"drift\": " << drift_text(episode.drift) << ", \"strategy\": \""
       << json_escape(episode.strategy) << "\", \"status\": \"" << (ok ? "ok" : "error")
       << "\", \"message\": \"" << json_escape(message) << "\", \"wall_s\": " << wall;
  if (identity != nullptr)
    line << ", \"build\": \"" << json_escape(identity->build) << "\", \"settings\": \""
         << json_escape(identity->settings) << "\"";
  if (inputs != nullptr && !inputs->world_file.empty())
    line << ", \"world_file\": \"" << json_escape(inputs->world_file) << "\", \"world_hash\": \""
         << json_escape(inputs->world_hash) << "\"";
  if (inputs != nullptr && !inputs->map_file.empty())
    line << ", \"map_file\": \"" << json_escape(inputs->map_file) << "\", \"map_hash\": \""
         << json_escape(inputs->map_hash) << "\"";
  if (ok) {
    // One record per line: JSON strings cannot hold a raw newline, so every newline of the
    // summary is white space and may become a blank.
    std::string flat = summary_json;
    std::replace(flat.begin(), flat.end(), '\n', ' ');
    std::replace(flat.begin(), flat.end(), '\r', ' ');
    line << ", \"summary\": " << flat;
  }
  line << "}";
  return line.str();
}

Status parse_result_line(const std::string& line, const std::string& where, EpisodeResult& out) {
  JsonValue v;
  Status s = parse_json(line, v, where);
  if (!s) return s;
  if (!v.is_object()) return Status::error(where + ": a record must be a JSON object");
  const JsonValue* world = v.find("world");
  const JsonValue* seed = v.find("seed");
  const JsonValue* drift = v.find("drift");
  const JsonValue* strategy = v.find("strategy");
  const JsonValue* status = v.find("status");
  if (world == nullptr || !world->is_string() || seed == nullptr || !seed->is_number() ||
      drift == nullptr || !drift->is_number() || strategy == nullptr || !strategy->is_string() ||
      status == nullptr || !status->is_string())
    return Status::error(where + ": a record needs world, seed, drift, strategy and status fields");
  out = EpisodeResult{};
  out.world = world->as_string();
  const double seed_value = seed->as_number();
  if (!(seed_value >= 0.0 && seed_value < 1e15 && std::floor(seed_value) == seed_value))
    return Status::error(where + ": seed must be a non-negative integer");
  out.seed = static_cast<std::uint64_t>(seed_value);
  out.drift = drift->as_number();
  out.strategy = strategy->as_string();
  out.ok = status->as_string() == "ok";
  out.message = v.string("message", "");
  out.wall_s = v.number("wall_s", 0.0);
  const JsonValue* build = v.find("build");
  const JsonValue* settings = v.find("settings");
  if ((build != nullptr) != (settings != nullptr) || (build != nullptr && !build->is_string()) ||
      (settings != nullptr && !settings->is_string()))
    return Status::error(where + ": a record needs both build and settings as strings, or neither");
  if (build != nullptr) {
    out.has_identity = true;
    out.identity.build = build->as_string();
    out.identity.settings = settings->as_string();
  }
  for (const auto& [file_key, hash_key, file, hash] :
       {std::make_tuple("world_file", "world_hash", &out.inputs.world_file, &out.inputs.world_hash),
        std::make_tuple("map_file", "map_hash", &out.inputs.map_file, &out.inputs.map_hash)}) {
    const JsonValue* f = v.find(file_key);
    const JsonValue* h = v.find(hash_key);
    if ((f != nullptr) != (h != nullptr) || (f != nullptr && !f->is_string()) ||
        (h != nullptr && !h->is_string()))
      return Status::error(where + ": a record needs both " + file_key + " and " + hash_key +
                           " as strings, or neither");
    if (f != nullptr) {
      *file = f->as_string();
      *hash = h->as_string();
    }
  }
  if (out.ok) {
    const JsonValue* summary = v.find("summary");
    if (summary == nullptr || !summary->is_object())
      return Status::error(where + ": an ok record needs a summary object");
    out.summary = *summary;
  }
  return Status::ok();
}

Status read_results(const std::string& path, std::vector<EpisodeResult>& out,
                    std::vector<std::string>& warnings) {
  out.clear();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return Status::ok();
  // Results files grow by ~10 KB an episode: 4 GiB is far beyond any set.
  const Status readable = check_input_file(path, std::uint64_t{4} << 30);
  if (!readable) return readable;
  std::ifstream in(path);
  if (!in) return Status::error(path + ": cannot open");
  std::map<std::string, std::size_t> index;
  std::string line;
  for (std::size_t number = 1; std::getline(in, line); ++number) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    EpisodeResult r;
    const Status s = parse_result_line(line, path + " line " + std::to_string(number), r);
    if (!s) {
      warnings.push_back(s.message() + " (the episode will be run again)");
      continue;
    }
    r.line = number;
    const auto found = index.find(r.key());
    if (found != index.end()) {
      out[found->second] = std::move(r);
    } else {
      index.emplace(r.key(), out.size());
      out.push_back(std::move(r));
    }
  }
  if (in.bad()) return Status::error(path + ": read error");
  return Status::ok();
}

tools::SuccessVerdict episode_verdict(const JsonValue& summary, const SuccessRule& rule) {
  tools::RunOutcome run;
  run.mission_completed = summary.boolean("mission_completed", summary.boolean("success", false));
  run.return_home_error_m = summary.number("return_home_error_m", 1e9);
  run.coverage = summary.number("coverage", 0.0);
  run.map_accuracy = summary.number("map_accuracy", 0.0);
  return tools::judge_success(run, rule);
}

bool episode_succeeded(const JsonValue& summary, const SuccessRule& rule) {
  return episode_verdict(summary, rule).success;
}

tools::SuccessVerdict navigation_verdict(const JsonValue& navigation, const NavigationRule& rule) {
  tools::NavigationOutcome run;
  const double goals = navigation.number("goals", -1.0);
  const double reached = navigation.number("goals_reached", -1.0);
  if (!(goals >= 0.0 && reached >= 0.0 && reached <= goals && goals < 1e15))
    return {false, "goals and goals_reached missing or out of range"};
  run.goals = static_cast<std::uint64_t>(goals);
  run.goals_reached = static_cast<std::uint64_t>(reached);
  run.home_reached = navigation.boolean("home_reached", false);
  run.return_home_error_m = navigation.number("return_home_error_m", 1e9);
  return tools::judge_navigation(run, rule);
}

std::string failure_class(const JsonValue& summary, const SuccessRule& rule) {
  const std::string termination = summary.string("termination", "");
  // A capacity reached ends a mission in its termination ("return home failed: search capacity
  // reached") or, for the keyframe store, shows only in the count of keyframes it refused: the
  // run goes on without them and ends by time or drift.
  if (termination.find("capacity") != std::string::npos ||
      summary.number("keyframes_refused_capacity", 0.0) > 0.0)
    return "capacity";
  if (summary.number("collisions", 0.0) > 0.0) return "collision";
  const bool pose_off = summary.number("online_pose_rmse_m", 0.0) > rule.drift_pose_error_m ||
                        summary.number("ate_rmse_m", 0.0) > rule.drift_pose_error_m;
  if (pose_off || summary.number("map_accuracy", 1.0) < rule.min_map_accuracy)
    return "drift-blocked";
  if (termination.find("time limit") != std::string::npos) return "timeout";
  return "stuck";
}

namespace {
// algos::KeyframePhase's names, in its order (sae-sim's relocalisations_by_phase keys).
const char* const kNavigationPhases[3] = {"none", "discovery", "refinement"};

void add_relocalisation(StrategyFigures& f, const EpisodeResult& r) {
  if (!r.ok) return;  // listed with the errors; exploration figures stay as they are
  const JsonValue* test = r.summary.find("relocalisation_test");
  if (test == nullptr) return;
  ++f.relocalisation_tests;
  f.relocalisations += test->number("correct", 0.0);
  f.relocalisations_wrong += test->number("wrong", 0.0);
  f.relocalisation_poses += test->number("poses", 0.0);
}

void add_navigation(StrategyFigures& f, const EpisodeResult& r, const NavigationRule& rule) {
  if (!r.ok) {
    ++f.navigation_errors;
    return;
  }
  const JsonValue* nav = r.summary.find("navigation");
  if (nav == nullptr) return;
  ++f.navigation_tests;
  if (navigation_verdict(*nav, rule).success) ++f.navigation_successes;
  f.navigation_goals += nav->number("goals", 0.0);
  f.navigation_goals_reached += nav->number("goals_reached", 0.0);
  f.navigation_relocalisations += nav->number("relocalisations_correct", 0.0);
  f.navigation_relocalisations_wrong += nav->number("relocalisations_wrong", 0.0);
  if (const JsonValue* by_phase = nav->find("relocalisations_by_phase")) {
    for (std::size_t p = 0; p < 3; ++p)
      if (const JsonValue* phase = by_phase->find(kNavigationPhases[p])) {
        f.navigation_relocalisations_by_phase[p] += phase->number("correct", 0.0);
        f.navigation_relocalisations_wrong_by_phase[p] += phase->number("wrong", 0.0);
      }
  } else {
    // A summary written before the split: its phases are unknown, as a format 2 map's.
    f.navigation_relocalisations_by_phase[0] += nav->number("relocalisations_correct", 0.0);
    f.navigation_relocalisations_wrong_by_phase[0] += nav->number("relocalisations_wrong", 0.0);
  }
}

void add(StrategyFigures& f, const EpisodeResult& r, const SuccessRule& rule) {
  if (!r.ok) {
    ++f.errors;
    return;
  }
  ++f.episodes;
  const JsonValue& s = r.summary;
  const double n = static_cast<double>(f.episodes);
  f.mean_ate_rmse_m += (s.number("ate_rmse_m", 0.0) - f.mean_ate_rmse_m) / n;
  f.mean_coverage += (s.number("coverage", 0.0) - f.mean_coverage) / n;
  f.mean_map_accuracy += (s.number("map_accuracy", 0.0) - f.mean_map_accuracy) / n;
  if (s.find("map_accuracy_aligned") != nullptr) {
    ++f.aligned_episodes;
    const double m = static_cast<double>(f.aligned_episodes);
    f.mean_map_accuracy_aligned +=
        (s.number("map_accuracy_aligned", 0.0) - f.mean_map_accuracy_aligned) / m;
    f.mean_ate_rmse_aligned_m +=
        (s.number("ate_rmse_aligned_m", 0.0) - f.mean_ate_rmse_aligned_m) / m;
    f.mean_alignment_scale += (s.number("alignment_scale", 1.0) - f.mean_alignment_scale) / m;
  }
  f.collisions += static_cast<std::size_t>(std::max(0.0, s.number("collisions", 0.0)));
  if (episode_succeeded(s, rule)) {
    ++f.successes;
    f.mean_exploration_time_s += (s.number("exploration_time_s", 0.0) - f.mean_exploration_time_s) /
                                 static_cast<double>(f.successes);
  } else {
    ++f.failures[failure_class(s, rule)];
  }
}
double phase_number(const JsonValue& summary, const char* phase, const char* field) {
  const JsonValue* phases = summary.find("phases");
  if (phases == nullptr) return 0.0;
  const JsonValue* p = phases->find(phase);
  return p == nullptr ? 0.0 : p->number(field, 0.0);
}
}  // namespace

Aggregate aggregate(const std::vector<EpisodeResult>& results, const SuccessRule& rule,
                    const NavigationRule& navigation_rule) {
  Aggregate a;
  // world|seed|drift -> the successful runs' exploration times; 0 where that run did not succeed.
  struct PairTimes {
    double fe_s = 0.0, sae_s = 0.0, sae_without_ggs_s = 0.0;
  };
  std::map<std::string, PairTimes> pair_times;
  for (const EpisodeResult& r : results) {
    if (is_navigation(r.strategy)) {
      const std::string base = r.strategy.substr(4);
      add_navigation(a.by_strategy[base], r, navigation_rule);
      add_navigation(a.by_world[r.world][base], r, navigation_rule);
      add_navigation(a.by_drift[r.drift][base], r, navigation_rule);
      if (!r.ok) a.errors.push_back(r.key() + ": " + r.message);
      continue;
    }
    if (is_relocalisation(r.strategy)) {
      const std::string base = r.strategy.substr(6);
      add_relocalisation(a.by_strategy[base], r);
      add_relocalisation(a.by_world[r.world][base], r);
      add_relocalisation(a.by_drift[r.drift][base], r);
      if (!r.ok) a.errors.push_back(r.key() + ": " + r.message);
      continue;
    }
    add(a.by_strategy[r.strategy], r, rule);
    add(a.by_world[r.world][r.strategy], r, rule);
    add(a.by_drift[r.drift][r.strategy], r, rule);
    if (!r.ok) {
      a.errors.push_back(r.key() + ": " + r.message);
      continue;
    }
    if (!episode_succeeded(r.summary, rule)) continue;
    const std::string pair = make_key(r.world, r.seed, r.drift, "");
    const double t = r.summary.number("exploration_time_s", 0.0);
    if (!(t > 0.0)) continue;  // a success always has a time; anything else is not a measurement
    if (r.strategy == "fe") {
      pair_times[pair].fe_s = t;
    } else if (r.strategy == "sae") {
      pair_times[pair].sae_s = t;
      pair_times[pair].sae_without_ggs_s = r.summary.number("exploration_time_without_ggs_s", 0.0);
      a.discovery_keyframes += phase_number(r.summary, "discovery", "keyframes");
      a.refinement_keyframes += phase_number(r.summary, "refinement", "keyframes");
      a.discovery_loop_closures += phase_number(r.summary, "discovery", "loop_closures");
      a.refinement_loop_closures += phase_number(r.summary, "refinement", "loop_closures");
    }
  }
  double fe_total = 0.0, sae_total = 0.0, discovery_total = 0.0;
  bool every_discovery_time = true;
  for (const auto& [pair, times] : pair_times) {
    if (!(times.fe_s > 0.0 && times.sae_s > 0.0)) continue;  // not both succeeded
    ++a.time_pairs;
    fe_total += times.fe_s;
    sae_total += times.sae_s;
    if (!(times.sae_without_ggs_s > 0.0)) every_discovery_time = false;
    discovery_total += times.sae_without_ggs_s;
  }
  a.time_ratio = fe_total > 0.0 ? sae_total / fe_total : 0.0;
  a.time_ratio_without_ggs =
      fe_total > 0.0 && every_discovery_time ? discovery_total / fe_total : 0.0;
  const auto fe = a.by_strategy.find("fe");
  const auto sae = a.by_strategy.find("sae");
  if (fe != a.by_strategy.end() && sae != a.by_strategy.end()) {
    if (fe->second.navigation_relocalisations > 0.0)
      a.navigation_relocalisation_ratio =
          sae->second.navigation_relocalisations / fe->second.navigation_relocalisations;
    if (fe->second.relocalisations > 0.0)
      a.relocalisation_ratio = sae->second.relocalisations / fe->second.relocalisations;
  }
  return a;
}

}  // namespace sae::tools::eval
