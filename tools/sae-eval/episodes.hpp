#pragma once
// The pieces of sae-eval that are pure functions of their inputs (and so unit-tested): the
// episode list, sharding, the results file, the paper's success rule, failure classes and the
// aggregate figures. Process handling and drawing live in main.cpp and report.cpp.
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "hal/support/status.hpp"
#include "tools/common/json_reader.hpp"
#include "tools/common/success_rule.hpp"

namespace sae::tools::eval {

// One world of the set: a map file, or a generated home (its seed).
struct WorldSpec {
  std::string name;  // short, unique: the map's folder name or "generated-<seed>"
  std::string path;  // map file; empty for a generated home
  std::uint64_t generate_seed = 0;
};

struct Episode {
  WorldSpec world;
  std::uint64_t seed = 1;
  double drift = 1.0;
  // fe, sae, route; "reloc-<strategy>" for a relocalisation test, "nav-<strategy>" for a
  // navigation on the saved map (sae-sim --strategy navigate).
  std::string strategy;
  // A relocalisation test: the saved map of the exploration episode, and the pose count.
  std::string load_map;
  std::size_t relocalise_poses = 0;
  std::size_t navigate_poses = 0;
  std::string key() const;  // "world|seed|drift|strategy": the resume identity
};

// The relocalisation test of an exploration episode (its map saved at `map_path`).
Episode relocalisation_of(const Episode& exploration, const std::string& map_path,
                          std::size_t poses);
bool is_relocalisation(const std::string& strategy);
// The navigation on the saved map of an exploration episode: its fixed poses driven in order.
Episode navigation_of(const Episode& exploration, const std::string& map_path, std::size_t poses);
bool is_navigation(const std::string& strategy);
// A test run on an exploration's saved map (relocalisation or navigation), not an exploration.
bool is_map_test(const std::string& strategy);

// Every world x seed x drift x strategy, in that nesting order (stable across runs, so shards of
// the same arguments partition the same list).
std::vector<Episode> make_episodes(const std::vector<WorldSpec>& worlds, std::uint64_t seeds,
                                   const std::vector<double>& drifts,
                                   const std::vector<std::string>& strategies);
// Shard `index` of `count` (0 <= index < count): every count-th world x seed x drift from index,
// with all its strategies, so that a shard's own report compares FE and SAE on the same runs (an
// episode-wise split put a world-seed's FE and SAE in different shards: no pair to compare).
std::vector<Episode> shard(const std::vector<Episode>& all, std::size_t index, std::size_t count);

// Map files under `dir` (recursively): ROS map_server *.yaml and HouseExpo *.json, sorted by path.
// A missing or unreadable folder, or one with no map, is an error naming it. Occupancy images
// (*.pgm, *.png) with no *.yaml beside them are not run, since nothing gives their metric scale
// (Stage bitmaps, the Willow Garage PGMs): each is listed in `skipped`, with its path and why.
Status find_worlds(const std::string& dir, std::vector<WorldSpec>& out,
                   std::vector<std::string>& skipped);

// What, besides an episode's key, decides its outcome: the build that ran it and the settings of
// the run (time limit, every --set, the relocalisation pose count). Each results.jsonl line
// records both; a resume or a merge refuses records whose identity is not the run's own, since an
// aggregate over other settings or builds would be silently wrong.
struct RunIdentity {
  std::string build;  // tools::version_text() of the sae-eval that ran the episodes
  // "duration_s=7200; relocalisation_poses=0; navigation_poses=50; set=k=v,k=v"
  std::string settings;
  bool operator==(const RunIdentity& other) const {
    return build == other.build && settings == other.settings;
  }
};
// The settings text of a run (RunIdentity::settings).
std::string identity_settings(double duration_s, std::size_t relocalisation_poses,
                              std::size_t navigation_poses,
                              const std::vector<std::string>& settings);

// The input files an episode ran on, each with a hash of what it held then: a world map (the
// raster hash of tools::world_hash, over the YAML's scale and origin and the image's cells) and a
// map test's saved map (file_hash of its bytes). Empty for what the episode did not read (a
// generated home, an exploration's map). Each results.jsonl line records them; a resume re-hashes
// the files and refuses records whose file has changed since, since the aggregate would mix
// results of two worlds or two maps under one name.
struct EpisodeInputs {
  std::string world_file, world_hash;
  std::string map_file, map_hash;
};
// FNV-1a of the file's bytes as 16 hex digits; empty if it cannot be read.
std::string file_hash(const std::string& path);
// Refuses (naming `where`, the episode, the file and both hashes) a record whose input hash is not
// the file's hash now; `world_hash_now` and `map_hash_now` are the current ones (empty: the file
// no longer loads). A record with no inputs (written before they were recorded) passes.
Status check_inputs(const EpisodeInputs& recorded, const std::string& world_hash_now,
                    const std::string& map_hash_now, const std::string& episode_key,
                    const std::string& where);

// One line of results.jsonl.
struct EpisodeResult {
  std::string world;
  std::uint64_t seed = 0;
  double drift = 0.0;
  std::string strategy;
  bool ok = false;      // the simulator ran and wrote a summary
  std::string message;  // why not, when !ok
  double wall_s = 0.0;
  JsonValue summary;  // sae-sim's summary.json (when ok)
  bool has_identity = false;
  RunIdentity identity;
  EpisodeInputs inputs;
  std::size_t line = 0;  // in the file it was read from (read_results)
  std::string key() const;
};

// Refuses (naming `where`, the field and both values) a record made with another identity; a
// record with none (written before identities were recorded) passes.
Status check_identity(const RunIdentity& expected, const EpisodeResult& record,
                      const std::string& where);

std::string result_line(const Episode& episode, bool ok, const std::string& message, double wall_s,
                        const std::string& summary_json, const RunIdentity* identity = nullptr,
                        const EpisodeInputs* inputs = nullptr);
Status parse_result_line(const std::string& line, const std::string& where, EpisodeResult& out);

// Reads results.jsonl. Lines that do not parse (a run cut off mid-write) are skipped and each is
// described in `warnings`; the latest line for a key wins. A missing file is an empty result.
Status read_results(const std::string& path, std::vector<EpisodeResult>& out,
                    std::vector<std::string>& warnings);

// The paper's success rule (tools/common/success_rule.hpp), the same function sae-sim writes
// "success" with.
using tools::SuccessRule;
// The rule applied to a summary's figures: mission_completed (the "success" of summaries written
// before that field existed, which meant the same), return_home_error_m, coverage and the raw
// map_accuracy.
tools::SuccessVerdict episode_verdict(const JsonValue& summary, const SuccessRule& rule);
bool episode_succeeded(const JsonValue& summary, const SuccessRule& rule);
// A navigation's success (tools/common/success_rule.hpp NavigationRule) judged from the figures of
// its summary's "navigation" object: goals, goals_reached, home_reached, return_home_error_m (a
// missing figure fails).
using tools::NavigationRule;
tools::SuccessVerdict navigation_verdict(const JsonValue& navigation, const NavigationRule& rule);
// For a failed episode: capacity, collision, drift-blocked, timeout or stuck.
std::string failure_class(const JsonValue& summary, const SuccessRule& rule);

struct StrategyFigures {
  std::size_t episodes = 0;  // with a summary
  std::size_t errors = 0;    // crashed, hung or failed to start
  std::size_t successes = 0;
  std::map<std::string, std::size_t> failures;  // by class
  double mean_exploration_time_s = 0.0;         // over successful episodes
  double mean_ate_rmse_m = 0.0;                 // over episodes with a summary
  double mean_coverage = 0.0;
  double mean_map_accuracy = 0.0;  // raw (what success reads), over episodes with a summary
  // After the best-fit similarity from the final keyframes to the true ones, over the episodes
  // whose summary has these figures (aligned_episodes; summaries before them have none).
  std::size_t aligned_episodes = 0;
  double mean_map_accuracy_aligned = 0.0;
  double mean_ate_rmse_aligned_m = 0.0;
  double mean_alignment_scale = 0.0;
  std::size_t collisions = 0;
  // Post-exploration relocalisation on this strategy's saved maps: correct relocalisations and
  // poses tried, summed over the relocalisation tests.
  double relocalisations = 0.0;
  double relocalisation_poses = 0.0;
  double relocalisations_wrong = 0.0;
  std::size_t relocalisation_tests = 0;
  // Navigation on this strategy's saved maps (summary.json "navigation"), summed over the runs; a
  // navigation succeeds with >= 90 % of its goals reached and home within 0.5 m (NavigationRule,
  // judged by navigation_verdict). An error (a crash, a hang, a refusal) counts as a failure.
  std::size_t navigation_tests = 0;  // with a summary
  std::size_t navigation_errors = 0;
  std::size_t navigation_successes = 0;
  double navigation_goals = 0.0;
  double navigation_goals_reached = 0.0;
  double navigation_relocalisations = 0.0;  // correct ones
  double navigation_relocalisations_wrong = 0.0;
  // The same split by the phase the matched saved keyframe was taken in (summary.json
  // navigation.relocalisations_by_phase; index: algos::KeyframePhase none, discovery,
  // refinement). Maps saved before phases were recorded give none, and so do the relocalisations
  // of a summary written before the split.
  double navigation_relocalisations_by_phase[3] = {0.0, 0.0, 0.0};
  double navigation_relocalisations_wrong_by_phase[3] = {0.0, 0.0, 0.0};
  double navigation_success_rate() const {
    const std::size_t runs = navigation_tests + navigation_errors;
    return runs == 0 ? 0.0 : static_cast<double>(navigation_successes) / static_cast<double>(runs);
  }
  double success_rate() const {
    return episodes + errors == 0
               ? 0.0
               : static_cast<double>(successes) / static_cast<double>(episodes + errors);
  }
};

struct Aggregate {
  std::map<std::string, StrategyFigures> by_strategy;
  // world -> strategy -> figures
  std::map<std::string, std::map<std::string, StrategyFigures>> by_world;
  // drift -> strategy -> figures
  std::map<double, std::map<std::string, StrategyFigures>> by_drift;
  // SAE time / FE time over the (world, seed, drift) pairs where both succeeded: the whole SAE
  // mission, and its discovery alone (without GGS, as the paper's 1.75x is measured). The second
  // is 0 when a pair's SAE summary has no exploration_time_without_ggs_s.
  std::size_t time_pairs = 0;
  double time_ratio = 0.0;
  double time_ratio_without_ggs = 0.0;
  // The paper's Table I: SAE keyframes and loop closures per phase, summed over successful runs.
  double discovery_keyframes = 0.0, refinement_keyframes = 0.0;
  double discovery_loop_closures = 0.0, refinement_loop_closures = 0.0;
  // SAE / FE correct relocalisations over all their saved maps: along the navigation route, and
  // in the set-down test; 0 when FE has none (or either strategy is absent).
  double navigation_relocalisation_ratio = 0.0;
  double relocalisation_ratio = 0.0;
  std::vector<std::string> errors;  // "key: message"
};

Aggregate aggregate(const std::vector<EpisodeResult>& results, const SuccessRule& rule,
                    const NavigationRule& navigation_rule = NavigationRule{});

}  // namespace sae::tools::eval
