// sae-eval: the episode list and shards, the results file (resume, cut-off lines), the paper's
// success rule and failure classes on hand-made summaries, the aggregate against hand-computed
// figures, and the program itself driving a stand-in simulator that succeeds, fails, crashes and
// hangs, so every path is exercised in seconds.
#include <sys/stat.h>
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "tests/support.hpp"
#include "tools/common/exit_codes.hpp"
#include "tools/common/json_reader.hpp"
#include "tools/common/version.hpp"
#include "tools/sae-eval/episodes.hpp"

using namespace sae;
using namespace sae::tools;
using namespace sae::tools::eval;

namespace {
JsonValue parse(const std::string& text) {
  JsonValue v;
  const Status s = parse_json(text, v, "test");
  INFO(s.message());
  REQUIRE(s);
  return v;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::size_t count_lines(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::size_t n = 0;
  while (std::getline(in, line))
    if (!line.empty()) ++n;
  return n;
}

int run(const std::string& command) {
  const int status = std::system(command.c_str());
  REQUIRE(WIFEXITED(status));
  return WEXITSTATUS(status);
}

// Writes `dir`/fake-sim.sh, a stand-in for sae-sim: each start appends a line "run" to
// `dir`/calls.txt and writes `summary` as the run's summary.json; `saves_map`: a --save-map path
// gets the text "map". Returns the script's path.
std::string write_counting_fake_sim(const std::string& dir, const std::string& summary,
                                    bool saves_map) {
  const std::string fake = dir + "/fake-sim.sh";
  const std::string variables = saves_map ? "out=.; save=" : "out=.";
  const std::string cases =
      saves_map ? "--out) out=$2; shift;; --save-map) save=$2; shift;;" : "--out) out=$2; shift;;";
  const std::string save = saves_map ? "if [ -n \"$save\" ]; then echo map > \"$save\"; fi\n" : "";
  test::write_file(fake, "#!/bin/sh\n" + variables + "\nwhile [ $# -gt 0 ]; do\n  case \"$1\" in " +
                             cases + " esac; shift\ndone\necho run >> " + dir +
                             "/calls.txt\nprintf '" + summary + "' > \"$out/summary.json\"\n" +
                             save);
  REQUIRE(::chmod(fake.c_str(), 0755) == 0);
  return fake;
}

}  // namespace

TEST_CASE("the JSON reader reads what sae-sim writes and names the place of an error") {
  const JsonValue v =
      parse(R"({"a": 1.5, "b": [true, false, null], "c": {"d": "x\"y\u00e9"}, "e": -2e3})");
  CHECK(v.number("a", 0) == 1.5);
  CHECK(v.find("b")->items().size() == 3);
  CHECK(v.find("c")->string("d", "") == "x\"y\xc3\xa9");
  CHECK(v.number("e", 0) == -2000.0);
  CHECK(v.number("missing", 7.0) == 7.0);

  JsonValue bad;
  Status s = parse_json("{\"a\": 1,\n \"b\": tru}", bad, "f.json");
  REQUIRE_FALSE(s);
  CHECK(s.message().find("f.json") != std::string::npos);
  CHECK(s.message().find("f.json:2:") != std::string::npos);  // file:line:column
  CHECK_FALSE(parse_json("{\"a\": 1", bad, "cut"));
  CHECK_FALSE(parse_json("[1, 2] 3", bad, "trailing"));
  CHECK_FALSE(parse_json("1e999", bad, "overflow"));
  // Nesting is bounded: a hostile file cannot exhaust the stack.
  CHECK_FALSE(parse_json(std::string(100000, '['), bad, "deep"));
  CHECK(parse_json(std::string(60, '[') + std::string(60, ']'), bad, "shallow"));
}

TEST_CASE("episodes: worlds x seeds x drifts x strategies, and shards partition them") {
  const std::vector<WorldSpec> worlds = {{"a", "a.yaml", 0}, {"generated-1", "", 1}};
  const auto all = make_episodes(worlds, 3, {0.0, 1.0}, {"fe", "sae"});
  REQUIRE(all.size() == 2 * 3 * 2 * 2);
  CHECK(all[0].key() == "a|1|0|fe");
  CHECK(all[1].key() == "a|1|0|sae");
  CHECK(all[2].key() == "a|1|1|fe");
  CHECK(all.back().key() == "generated-1|3|1|sae");
  std::set<std::string> seen;
  for (std::size_t i = 0; i < 5; ++i)
    for (const Episode& e : shard(all, i, 5)) CHECK(seen.insert(e.key()).second);
  CHECK(seen.size() == all.size());
  // A world x seed x drift stays in one shard with both strategies: 12 such runs over 5 shards,
  // runs 0, 5, 10 in shard 0 (a|1|0, a|3|1, generated-1|3|0), worked out from the nesting order.
  const auto first = shard(all, 0, 5);
  REQUIRE(first.size() == 6);
  const char* expected[] = {"a|1|0|fe",  "a|1|0|sae",          "a|3|1|fe",
                            "a|3|1|sae", "generated-1|3|0|fe", "generated-1|3|0|sae"};
  for (std::size_t k = 0; k < 6; ++k) CHECK(first[k].key() == expected[k]);
}

TEST_CASE("worlds: maps are found, images without a map_server YAML are listed as not run") {
  namespace fs = std::filesystem;
  const std::string dir = test::temporary_dir("eval-worlds");
  fs::create_directories(dir + "/ros/house");
  fs::create_directories(dir + "/stage");
  std::ofstream(dir + "/ros/house/map.yaml") << "image: map.pgm\n";
  std::ofstream(dir + "/ros/house/map.pgm") << "P5\n";
  std::ofstream(dir + "/stage/cave.png") << "";
  std::ofstream(dir + "/stage/notes.txt") << "";
  std::ofstream(dir + "/lone.pgm") << "";
  std::vector<WorldSpec> worlds;
  std::vector<std::string> skipped;
  REQUIRE(find_worlds(dir, worlds, skipped));
  REQUIRE(worlds.size() == 1);
  CHECK(worlds[0].name == "house");
  REQUIRE(skipped.size() == 2);  // sorted by path; the PGM beside map.yaml is that map's image
  CHECK(skipped[0].rfind(dir + "/lone.pgm: not run:", 0) == 0);
  CHECK(skipped[1].rfind(dir + "/stage/cave.png: not run:", 0) == 0);
  CHECK(skipped[1].find("no map_server *.yaml") != std::string::npos);

  // A folder with only images: no world, an error naming the folder, and the images still listed.
  std::vector<WorldSpec> none;
  std::vector<std::string> stage_skipped;
  const Status s = find_worlds(dir + "/stage", none, stage_skipped);
  CHECK_FALSE(s);
  CHECK(s.message().find(dir + "/stage: no map") == 0);
  CHECK(none.empty());
  CHECK(stage_skipped.size() == 1);
}

TEST_CASE("results.jsonl: records round-trip, a cut-off line is skipped, the latest wins") {
  const Episode e{{"w", "w.yaml", 0}, 2, 0.5, "sae", "", 0};
  const std::string line = result_line(e, true, "", 1.25, "{\n  \"success\": true\n}");
  CHECK(line.find('\n') == std::string::npos);
  EpisodeResult r;
  REQUIRE(parse_result_line(line, "x", r));
  CHECK(r.key() == "w|2|0.5|sae");
  CHECK(r.ok);
  CHECK(r.summary.boolean("success", false));

  const std::string dir = test::temporary_dir("eval-results");
  const std::string path = dir + "/results.jsonl";
  {
    std::ofstream out(path);
    out << result_line(e, false, "crashed", 1.0, "") << "\n";
    out << result_line(e, true, "", 2.0, "{\"success\": false}") << "\n";
    out << "{\"world\": \"w\", \"seed\": 3, \"dri";  // interrupted mid-write
  }
  std::vector<EpisodeResult> results;
  std::vector<std::string> warnings;
  REQUIRE(read_results(path, results, warnings));
  REQUIRE(results.size() == 1);
  CHECK(results[0].ok);  // the later record of the same episode
  REQUIRE(warnings.size() == 1);
  CHECK(warnings[0].find("line 3") != std::string::npos);
  // A missing file is an empty set, not an error.
  REQUIRE(read_results(dir + "/none.jsonl", results, warnings));
  CHECK(results.empty());
}

TEST_CASE("judge_success: every unmet condition is named with its figure; NaN never passes") {
  const tools::SuccessRule rule;
  tools::RunOutcome run;
  run.mission_completed = true;
  run.return_home_error_m = 0.5;  // the thresholds themselves pass
  run.coverage = 0.90;
  run.map_accuracy = 0.90;
  tools::SuccessVerdict v = tools::judge_success(run, rule);
  CHECK(v.success);
  CHECK(v.failure_reason.empty());
  run.mission_completed = false;
  run.return_home_error_m = 0.75;
  run.coverage = 0.5;
  run.map_accuracy = std::nan("");
  v = tools::judge_success(run, rule);
  CHECK_FALSE(v.success);
  CHECK(v.failure_reason ==
        "mission not completed; return_home_error_m 0.7500 > 0.50; coverage 0.5000 < 0.90; "
        "map_accuracy nan < 0.90");
}

TEST_CASE("the paper's success rule and the failure classes") {
  const SuccessRule rule;
  const std::string good =
      R"({"success": true, "return_home_error_m": 0.2, "coverage": 0.95, "map_accuracy": 0.97,
          "collisions": 0, "termination": "exploration complete", "ate_rmse_m": 0.05})";
  CHECK(episode_succeeded(parse(good), rule));
  // Each condition on its own makes a failure: the return home, the coverage, the map accuracy,
  // the run's own verdict.
  const char* failing[] = {
      R"({"success": true, "return_home_error_m": 0.6, "coverage": 0.95, "map_accuracy": 0.97})",
      R"({"success": true, "return_home_error_m": 0.2, "coverage": 0.89, "map_accuracy": 0.97})",
      R"({"success": true, "return_home_error_m": 0.2, "coverage": 0.95, "map_accuracy": 0.85})",
      R"({"success": false, "return_home_error_m": 0.2, "coverage": 0.95, "map_accuracy": 0.97})"};
  for (const char* summary : failing) {
    INFO(summary);
    CHECK_FALSE(episode_succeeded(parse(summary), rule));
  }

  // Summaries from sae-sim since it applies the rule itself: "success" is the verdict and
  // "mission_completed" the mission's own end, which is what the rule reads.
  const std::string inaccurate =
      R"({"success": false, "mission_completed": true, "return_home_error_m": 0.2,
          "coverage": 0.95, "map_accuracy": 0.85, "map_accuracy_aligned": 0.99})";
  const tools::SuccessVerdict v = episode_verdict(parse(inaccurate), rule);
  CHECK_FALSE(v.success);
  CHECK(v.failure_reason == "map_accuracy 0.8500 < 0.90");
  CHECK(episode_verdict(parse(R"({"success": true, "mission_completed": true,
      "return_home_error_m": 0.2, "coverage": 0.95, "map_accuracy": 0.97})"),
                        rule)
            .success);

  // The two capacity outcomes the code produces: FE's search capacity on the way home (its
  // termination, fsm/missions/fe_mission.cpp), and keyframes refused by a full store (a count
  // only).
  CHECK(failure_class(parse(R"({"termination": "exploration complete: no reachable frontier; )"
                            R"(return home failed: search capacity reached", "collisions": 2})"),
                      rule) == "capacity");
  CHECK(failure_class(parse(R"({"termination": "time limit during exploration; time limit", )"
                            R"("keyframes_refused_capacity": 265, "collisions": 2})"),
                      rule) == "capacity");
  CHECK(failure_class(parse(R"({"termination": "time limit", "collisions": 1})"), rule) ==
        "collision");
  CHECK(failure_class(parse(R"({"termination": "time limit", "online_pose_rmse_m": 0.8})"), rule) ==
        "drift-blocked");
  CHECK(failure_class(parse(R"({"termination": "done", "map_accuracy": 0.6})"), rule) ==
        "drift-blocked");
  CHECK(failure_class(parse(R"({"termination": "time limit during exploration; time limit"})"),
                      rule) == "timeout");
  CHECK(failure_class(parse(R"({"termination": "return home failed"})"), rule) == "stuck");
}

TEST_CASE("a run that really reaches the keyframe capacity is classed capacity") {
  // sae-sim with room for 4 keyframes, 30 s of FE (about 1 s of CPU): the store fills in the first
  // seconds and the run ends by its time limit.
  const std::string summary_text = test::run_sae_sim_summary(
      "--strategy fe --duration-s 30 --set keyframe.capacity=4", "eval-capacity");
  const JsonValue summary = parse(summary_text);
  CHECK(summary.string("termination", "") == "time limit during exploration; time limit");
  CHECK(test::number_after(summary_text, "keyframes") == 4);
  CHECK(test::number_after(summary_text, "keyframes_refused_capacity") > 0);
  CHECK_FALSE(episode_succeeded(summary, SuccessRule{}));
  CHECK(failure_class(summary, SuccessRule{}) == "capacity");
}

TEST_CASE("the aggregate: success rates, failure classes, the time ratio and Table I sums") {
  auto record = [](const std::string& world, int seed, const std::string& strategy,
                   const std::string& summary) {
    EpisodeResult r;
    REQUIRE(parse_result_line(
        result_line({{world, "", 1}, static_cast<std::uint64_t>(seed), 1.0, strategy, "", 0}, true,
                    "", 1.0, summary),
        "t", r));
    return r;
  };
  const std::string ok_fe =
      R"({"success": true, "return_home_error_m": 0.1, "coverage": 0.95, "map_accuracy": 0.95,
          "exploration_time_s": 100, "ate_rmse_m": 0.2})";
  const std::string ok_sae =
      R"({"success": true, "return_home_error_m": 0.1, "coverage": 0.95, "map_accuracy": 0.95,
          "exploration_time_s": 150, "exploration_time_without_ggs_s": 120, "ate_rmse_m": 0.1,
          "phases": {"discovery": {"keyframes": 200, "loop_closures": 6},
                     "refinement": {"keyframes": 100, "loop_closures": 4}}})";
  const std::string timeout =
      R"({"success": false, "termination": "time limit", "ate_rmse_m": 0.1})";
  std::vector<EpisodeResult> results = {record("a", 1, "fe", ok_fe), record("a", 1, "sae", ok_sae),
                                        record("a", 2, "fe", timeout),
                                        record("a", 2, "sae", ok_sae)};
  EpisodeResult error;
  error.world = "b";
  error.seed = 1;
  error.drift = 1.0;
  error.strategy = "fe";
  error.message = "crashed with signal 11";
  results.push_back(error);
  results.push_back(record("a", 1, "reloc-sae",
                           R"({"relocalisation_test": {"poses": 50, "correct": 31, "wrong": 2}})"));
  results.push_back(record("a", 1, "reloc-fe",
                           R"({"relocalisation_test": {"poses": 50, "correct": 12, "wrong": 0}})"));
  const Aggregate a = aggregate(results, SuccessRule{});
  const StrategyFigures& fe = a.by_strategy.at("fe");
  const StrategyFigures& sae = a.by_strategy.at("sae");
  CHECK(fe.episodes == 2);  // the relocalisation tests are not explorations
  CHECK(fe.relocalisations == 12);
  CHECK(sae.relocalisations == 31);
  CHECK(sae.relocalisations_wrong == 2);
  CHECK(sae.relocalisation_poses == 50);
  CHECK(fe.errors == 1);
  CHECK(fe.successes == 1);
  CHECK(fe.success_rate() == Approx(1.0 / 3.0));  // an error is a failure
  CHECK(fe.failures.at("timeout") == 1);
  CHECK(sae.success_rate() == 1.0);
  CHECK(fe.mean_ate_rmse_m == Approx(0.15));
  // Only world a seed 1 has both strategies succeeding: 150 / 100.
  CHECK(a.time_pairs == 1);
  CHECK(a.time_ratio == Approx(1.5));
  CHECK(a.time_ratio_without_ggs == Approx(1.2));  // 120 / 100
  CHECK(a.discovery_keyframes == 400);
  CHECK(a.refinement_loop_closures == 8);
  REQUIRE(a.errors.size() == 1);
  CHECK(a.errors[0].find("b|1|1|fe: crashed") == 0);
}

TEST_CASE("sae-eval runs, records every outcome, resumes, shards and merges") {
  const std::string dir = test::temporary_dir("eval-cli");
  // A stand-in for sae-sim: seed 1 succeeds, 2 fails to load its world, 3 crashes, 4 hangs;
  // every start is counted in calls.txt.
  const std::string fake = dir + "/fake-sim.sh";
  {
    std::ofstream out(fake);
    out << "#!/bin/sh\n"
           "seed=0; out=.; save=; load=\n"
           "while [ $# -gt 0 ]; do\n"
           "  case \"$1\" in --seed) seed=$2; shift;; --out) out=$2; shift;;\n"
           "    --save-map) save=$2; shift;; --load-map) load=$2; shift;; esac; shift\n"
           "done\n"
           "echo \"$seed\" >> "
        << dir
        << "/calls.txt\n"
           "if [ -n \"$load\" ]; then\n"
           "  printf '{\"relocalisation_test\": {\"poses\": 50, \"correct\": 20, \"wrong\": 1}}'"
           " > \"$out/summary.json\"; exit 0\n"
           "fi\n"
           "case $seed in\n"
           "  1) printf '{\"success\": true, \"return_home_error_m\": 0.1, \"coverage\": 0.95, "
           "\"map_accuracy\": 0.99, \"exploration_time_s\": 50}' > \"$out/summary.json\"\n"
           "     touch \"$save\";;\n"
           "  2) echo 'sae-sim: world.yaml: cannot open' >&2; exit 1;;\n"
           "  3) kill -SEGV $$;;\n"
           "  4) sleep 30;;\n"
           "esac\n";
  }
  REQUIRE(::chmod(fake.c_str(), 0755) == 0);
  // The set-down relocalisation test (not the default), so that the map test of this stand-in
  // is one relocalisation_test.
  const std::string eval = test::tools_dir() + "/sae-eval --sim " + fake +
                           " --strategies fe --seeds 4 --episode-timeout-s 1 -j 2"
                           " --relocalisation-poses 50 --navigation-poses 0";
  const std::string out = dir + "/run";
  CHECK(run(eval + " --out " + out + " > " + dir + "/log.txt 2>&1") ==
        tools::kExitFailed);  // errors recorded
  INFO(read_text(dir + "/log.txt"));
  // Four explorations, then the relocalisation test of the one that saved a map.
  CHECK(count_lines(out + "/results.jsonl") == 5);
  CHECK(count_lines(dir + "/calls.txt") == 5);
  CHECK(read_text(dir + "/calls.txt").find("1001") != std::string::npos);  // its own run seed
  const std::string results = read_text(out + "/results.jsonl");
  CHECK(results.find("cannot open") != std::string::npos);
  CHECK(results.find("crashed with signal 11") != std::string::npos);
  CHECK(results.find("hung: killed") != std::string::npos);
  const std::string summary = read_text(out + "/summary.json");
  CHECK(test::number_after(summary, "success_rate") == Approx(0.25));
  CHECK(test::number_after(summary, "relocalisations") == 20);
  CHECK(test::number_after(summary, "relocalisations_wrong") == 1);
  CHECK(std::filesystem::exists(out + "/report.md"));
  CHECK(std::filesystem::exists(out + "/success_by_world.png"));

  // A rerun finds every episode recorded and starts nothing; --retry-errors reruns the three.
  CHECK(run(eval + " --out " + out + " > /dev/null 2>&1") == tools::kExitFailed);
  CHECK(count_lines(dir + "/calls.txt") == 5);
  CHECK(run(eval + " --retry-errors --out " + out + " > /dev/null 2>&1") == tools::kExitFailed);
  CHECK(count_lines(dir + "/calls.txt") == 8);
  CHECK(count_lines(out + "/results.jsonl") == 8);

  // Two shards cover the set between them; the merge reports the same success rate.
  CHECK(run(eval + " --shard 0/2 --out " + dir + "/s0 > /dev/null 2>&1") == tools::kExitFailed);
  CHECK(run(eval + " --shard 1/2 --out " + dir + "/s1 > /dev/null 2>&1") == tools::kExitFailed);
  CHECK(count_lines(dir + "/s0/results.jsonl") == 3);  // seeds 1 and 3, and seed 1's test
  CHECK(count_lines(dir + "/s1/results.jsonl") == 2);
  CHECK(run(test::tools_dir() + "/sae-eval --merge --out " + dir + "/merged " + dir + "/s0 " + dir +
            "/s1 > /dev/null 2>&1") == tools::kExitFailed);
  CHECK(count_lines(dir + "/merged/results.jsonl") == 5);
  CHECK(test::number_after(read_text(dir + "/merged/summary.json"), "success_rate") ==
        Approx(0.25));

  // Bad input: a missing worlds folder is refused before any episode (exit 2), so that a
  // mistyped folder never runs hours of a smaller set. The same run without it exits 0: seed 1
  // succeeds.
  CHECK(run(eval + " --generate 1 --seeds 1 --out " + dir + "/complete > /dev/null 2>&1") == 0);
  CHECK(run(eval + " --worlds " + dir + "/nowhere --generate 1 --seeds 1 --out " + dir +
            "/partial > " + dir + "/partial.txt 2>&1") == tools::kExitBadInput);
  CHECK(read_text(dir + "/partial.txt").find("nowhere: no such folder") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir + "/partial/results.jsonl"));  // nothing ran
  CHECK(run(eval + " --worlds " + dir + "/nowhere --out " + dir + "/none > /dev/null 2>&1") ==
        tools::kExitBadInput);
  CHECK(run(test::tools_dir() + "/sae-eval --seeds x --out " + dir + "/bad > /dev/null 2>&1") ==
        tools::kExitBadInput);
}

TEST_CASE(
    "by default sae-eval drives 50 poses on every saved map, and reports it beside the rule") {
  const std::string dir = test::temporary_dir("eval-navigation");
  // A stand-in for sae-sim that writes its arguments, one run a line, to calls.txt. Explorations
  // succeed; navigations reach 46 of 50 goals (0.92 >= 0.90) and come home 0.2 m off on SAE's
  // maps, 40 of 50 on FE's (0.80 < 0.90), relocalising 60 times on SAE's and 24 on FE's.
  const std::string fake = dir + "/fake-sim.sh";
  test::write_file(
      fake, "#!/bin/sh\necho \"$*\" >> " + dir + "/calls.txt\n" + R"(out=.; save=; strategy=; load=
while [ $# -gt 0 ]; do
  case "$1" in --out) out=$2; shift;; --save-map) save=$2; shift;;
    --strategy) strategy=$2; shift;; --load-map) load=$2; shift;; esac; shift
done
if [ "$strategy" = navigate ]; then
  case $load in *_sae/*) g=46 r=60;; *) g=40 r=24;; esac
  printf '{"navigation": {"goals": 50, "goals_reached": %s, "home_reached": true,
    "return_home_error_m": 0.2, "success": false, "relocalisations_correct": %s,
    "relocalisations_wrong": 1}}' $g $r > "$out/summary.json"
  exit 0
fi
printf '{"success": true, "return_home_error_m": 0.1, "coverage": 0.95, "map_accuracy": 0.99,
  "exploration_time_s": 50}' > "$out/summary.json"
touch "$save"
)");
  REQUIRE(::chmod(fake.c_str(), 0755) == 0);
  const test::ToolRun r = test::run_tool(test::tools_dir() + "/sae-eval --sim " + fake +
                                         " --duration-s 100 -j 1 --out " + dir + "/run");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  std::vector<std::string> calls;
  {
    std::ifstream in(dir + "/calls.txt");
    for (std::string line; std::getline(in, line);) calls.push_back(line);
  }
  // Two explorations that save their maps, then a navigation of 50 poses on each: no set-down.
  REQUIRE(calls.size() == 4);
  for (std::size_t k = 0; k < 2; ++k) {
    CHECK(calls[k].find("--save-map") != std::string::npos);
    CHECK(calls[k].find("--duration-s 100 ") != std::string::npos);
  }
  for (std::size_t k = 2; k < 4; ++k) {
    INFO(calls[k]);
    CHECK(calls[k].find("--strategy navigate --load-map") != std::string::npos);
    CHECK(calls[k].find("--navigate-poses 50") != std::string::npos);
    CHECK(calls[k].find("--duration-s 6300 ") != std::string::npos);  // 300 s + 120 s a pose
    CHECK(calls[k].find("--relocalise-poses") == std::string::npos);
  }
  CHECK(read_text(dir + "/run/results.jsonl").find("navigation_poses=50") != std::string::npos);
  // Judged from the figures, not the stand-in's "success": false.
  const JsonValue summary = parse(read_text(dir + "/run/summary.json"));
  const JsonValue& strategies = *summary.find("strategies");
  CHECK(strategies.find("sae")->number("navigation_success_rate", -1) == 1.0);
  CHECK(strategies.find("fe")->number("navigation_success_rate", -1) == 0.0);
  CHECK(strategies.find("sae")->number("navigation_relocalisations", -1) == 60);
  CHECK(summary.number("navigation_relocalisation_ratio", -1) == Approx(2.5));  // 60 / 24
  CHECK(summary.find("navigation_rule")->number("min_goal_fraction", -1) == Approx(0.9));
  const std::string report = read_text(dir + "/run/report.md");
  CHECK(report.find("| navigation success |") != std::string::npos);
  CHECK(report.find("| sae | 1 | 1.000 | 1.000 (1 of 1) |") != std::string::npos);
  CHECK(report.find("| fe | 1 | 1.000 | 0.000 (0 of 1) |") != std::string::npos);
  CHECK(report.find("along the route: **2.50**") != std::string::npos);
  CHECK(report.find("set down") == std::string::npos);  // no set-down test ran
  CHECK(r.output.find("navigation success 1.000 (1 of 1)") != std::string::npos);
}

TEST_CASE("sae-eval refuses before any episode what would make its figures wrong (exit 2)") {
  const std::string dir = test::temporary_dir("eval-refuse");
  // A stand-in for sae-sim whose every episode succeeds; each start is a line of calls.txt.
  const std::string fake = write_counting_fake_sim(
      dir,
      "{\"success\": true, \"return_home_error_m\": 0.1, \"coverage\": 0.95, \"map_accuracy\": "
      "0.99, \"exploration_time_s\": 50}",
      false);
  const std::string eval = test::tools_dir() + "/sae-eval --sim " + fake +
                           " --strategies fe --relocalisation-poses 0 --navigation-poses 0 ";
  const auto calls = [&] { return count_lines(dir + "/calls.txt"); };
  const auto refused = [&](const std::string& arguments, const std::string& message) {
    const std::size_t before = calls();
    const test::ToolRun r = test::run_tool(arguments);
    INFO(arguments << "\n" << r.output);
    CHECK(r.exit_code == tools::kExitBadInput);
    CHECK(r.output.find(message) != std::string::npos);
    CHECK(calls() == before);  // no episode started
  };
  REQUIRE(test::run_tool(eval + "--duration-s 100 --out " + dir + "/a").exit_code == 0);
  REQUIRE(calls() == 1);
  const std::string line = read_text(dir + "/a/results.jsonl");
  CHECK(line.find("\"build\": \"" + tools::version_text() + "\"") != std::string::npos);
  CHECK(line.find("\"settings\": \"duration_s=100; relocalisation_poses=0; navigation_poses=0; "
                  "set=\"") != std::string::npos);

  // Resume: another time limit, another --set, another build.
  refused(eval + "--duration-s 200 --out " + dir + "/a",
          dir +
              "/a/results.jsonl line 1: episode generated-1|1|1|fe was run with settings "
              "'duration_s=100; relocalisation_poses=0; navigation_poses=0; set=', this run's are "
              "'duration_s=200;");
  refused(eval + "--duration-s 100 --navigation-poses 5 --out " + dir + "/a",
          "this run's are 'duration_s=100; relocalisation_poses=0; navigation_poses=5; set='");
  refused(eval + "--duration-s 100 --set motion.lookahead_m=0.5 --out " + dir + "/a",
          "set=motion.lookahead_m=0.5'");
  std::filesystem::create_directories(dir + "/b");
  std::string other_build = line;
  other_build.replace(other_build.find(tools::version_text()), tools::version_text().size(),
                      "0.0.1 (another)");
  test::write_file(dir + "/b/results.jsonl", other_build);
  refused(eval + "--duration-s 100 --out " + dir + "/b",
          "b/results.jsonl line 1: episode generated-1|1|1|fe was run by build '0.0.1 (another)'");

  // Merge: shards with other settings, and a shard that is not there, are refused with nothing
  // written; shards of one run merge.
  REQUIRE(test::run_tool(eval + "--duration-s 200 --out " + dir + "/c").exit_code == 0);
  const std::string merge = test::tools_dir() + "/sae-eval --merge --out " + dir + "/merged ";
  refused(merge + dir + "/a " + dir + "/c", dir + "/c/results.jsonl line 1: episode");
  CHECK_FALSE(std::filesystem::exists(dir + "/merged/results.jsonl"));
  refused(merge + dir + "/a " + dir + "/nowhere",
          "--merge: " + dir + "/nowhere/results.jsonl: cannot open: no such file");
  REQUIRE(test::run_tool(eval + "--duration-s 100 --generate 2 --shard 1/2 --out " + dir + "/d")
              .exit_code == 0);
  // A shard of the same settings made by another build (b holds a's line with another build,
  // d's episode is generated-2): refused, whichever comes first, with nothing written.
  refused(merge + dir + "/d " + dir + "/b",
          dir +
              "/b/results.jsonl line 1: episode generated-1|1|1|fe was run by build '0.0.1 "
              "(another)', this run is build '" +
              tools::version_text() + "'");
  refused(merge + dir + "/b " + dir + "/d",
          "was run by build '" + tools::version_text() + "', this run is build '0.0.1 (another)'");
  CHECK_FALSE(std::filesystem::exists(dir + "/merged/results.jsonl"));
  CHECK(test::run_tool(merge + dir + "/a " + dir + "/d").exit_code == 0);
  CHECK(count_lines(dir + "/merged/results.jsonl") == 2);

  // Settings and maps that every episode would fail on, hours later.
  refused(eval + "--set engine.warp_drive=1 --out " + dir + "/e",
          "--set engine.warp_drive=1: unknown setting 'engine.warp_drive'");
  refused(eval + "--set map.resolution_m=-1 --out " + dir + "/e",
          "--set map.resolution_m=-1: occupancy grid options invalid: resolution_m = -1 m");
  std::filesystem::create_directories(dir + "/worlds/flat");
  test::write_file(dir + "/worlds/flat/map.yaml", "image: map.pgm\nresolution: fast\n");
  refused(eval + "--worlds " + dir + "/worlds --out " + dir + "/e",
          "--worlds: world flat: " + dir + "/worlds/flat/map.yaml:2: key 'resolution'");
  refused(test::tools_dir() + "/sae-eval --sim " + dir + " --out " + dir + "/e",
          dir + ": not an executable sae-sim");  // a folder is "executable" to access(2)

  // Legal but absurd sets, named with the value and the limit: a count of homes or seeds over
  // the cap, and a product of counts over the episode cap (this one would otherwise start
  // 200 000 episodes, months of this machine).
  refused(eval + "--generate 100001 --out " + dir + "/e",
          "--generate 100001: more than the 100000 homes a set may have");
  refused(eval + "--generate 1e3 --out " + dir + "/e",
          "--generate '1e3': not a count of homes (a whole number)");
  refused(eval + "--seeds 100001 --out " + dir + "/e",
          "--seeds 100001: more than the 100000 run seeds a set may have");
  refused(eval + "--generate 1000 --seeds 200 --out " + dir + "/e",
          "the set is 200000 episodes (1000 worlds x 200 seeds x 1 drift levels x 1 strategies), "
          "more than the 100000 a set may have");
  CHECK_FALSE(std::filesystem::exists(dir + "/e/results.jsonl"));
  test::write_file(dir + "/a-file", "x");
  const test::ToolRun r = test::run_tool(eval + "--out " + dir + "/a-file");
  CHECK(r.exit_code == tools::kExitRunError);
  CHECK(r.output.find("--out " + dir + "/a-file: not a folder") != std::string::npos);
}

TEST_CASE(
    "sae-eval --config: checked before any episode, passed on, its contents part of the run") {
  const std::string dir = test::temporary_dir("eval-config");
  // A stand-in for sae-sim that records its arguments and succeeds.
  const std::string fake = dir + "/fake-sim.sh";
  test::write_file(fake,
                   "#!/bin/sh\necho \"$@\" >> " + dir +
                       "/calls.txt\nout=.\nwhile [ $# -gt 0 ]; do\n"
                       "  case \"$1\" in --out) out=$2; shift;; esac; shift\ndone\n"
                       "printf '{\"success\": true, \"return_home_error_m\": 0.1, \"coverage\": "
                       "0.95, \"map_accuracy\": 0.99, \"exploration_time_s\": 50}' > "
                       "\"$out/summary.json\"\n");
  REQUIRE(::chmod(fake.c_str(), 0755) == 0);
  const std::string config = dir + "/halls.conf";
  test::write_file(config, "# a hall\nmap.width_m = 72\nsae.max_discovery_s = 10800\n");
  const std::string eval = test::tools_dir() + "/sae-eval --sim " + fake +
                           " --strategies fe --relocalisation-poses 0 --navigation-poses 0 " +
                           "--duration-s 100 --config " + config + " ";
  REQUIRE(test::run_tool(eval + "--out " + dir + "/a").exit_code == 0);
  const std::string calls = read_text(dir + "/calls.txt");
  CHECK(calls.find("--config " + config) != std::string::npos);
  const std::string line = read_text(dir + "/a/results.jsonl");
  CHECK(line.find("set=config#") != std::string::npos);
  // The same file resumes; a changed one is refused (its figures would mix two configurations).
  CHECK(test::run_tool(eval + "--out " + dir + "/a").exit_code == 0);
  test::write_file(config, "map.width_m = 64\n");
  const test::ToolRun changed = test::run_tool(eval + "--out " + dir + "/a");
  CHECK(changed.exit_code == tools::kExitBadInput);
  CHECK(changed.output.find("was run with settings") != std::string::npos);
  // A bad file is refused before any episode, naming the file and line.
  test::write_file(config, "map.width_m = 72\nmap.width_m: wide\n");
  const test::ToolRun bad = test::run_tool(eval + "--out " + dir + "/b");
  INFO(bad.output);
  CHECK(bad.exit_code == tools::kExitBadInput);
  CHECK(bad.output.find(config + ":2") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir + "/b/results.jsonl"));
  const test::ToolRun missing = test::run_tool(eval.substr(0, eval.find("--config")) + "--config " +
                                               dir + "/absent.conf --out " + dir + "/b");
  CHECK(missing.exit_code == tools::kExitBadInput);
  CHECK(missing.output.find(dir + "/absent.conf") != std::string::npos);
}

TEST_CASE("sae-eval resume refuses results whose world file or saved map changed since (exit 2)") {
  const std::string dir = test::temporary_dir("eval-inputs");
  // A stand-in for sae-sim: an exploration succeeds and saves a map, a relocalisation test
  // succeeds; each start is a line of calls.txt.
  const std::string fake = write_counting_fake_sim(
      dir,
      "{\"success\": true, \"return_home_error_m\": 0.1, \"coverage\": 0.95, \"map_accuracy\": "
      "0.99, \"exploration_time_s\": 50, \"relocalisation_test\": {\"poses\": 2, \"correct\": "
      "2, \"wrong\": 0}}",
      true);
  // A 20 x 20 room: walls round a free interior.
  std::string raster = "P5 20 20 255\n";
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 20; ++x) raster += (x == 0 || y == 0 || x == 19 || y == 19) ? '\0' : '\xfe';
  std::filesystem::create_directories(dir + "/worlds/room");
  const std::string yaml =
      "image: map.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\n"
      "free_thresh: 0.196\n";
  test::write_file(dir + "/worlds/room/map.yaml", yaml);
  test::write_file(dir + "/worlds/room/map.pgm", raster);
  const std::string eval =
      test::tools_dir() + "/sae-eval --sim " + fake + " --worlds " + dir +
      "/worlds --strategies fe --relocalisation-poses 2 --navigation-poses 0 --out " + dir + "/a";
  const auto calls = [&] { return count_lines(dir + "/calls.txt"); };
  const test::ToolRun first = test::run_tool(eval);
  INFO(first.output);
  REQUIRE(first.exit_code == 0);
  REQUIRE(calls() == 2);  // the exploration and its relocalisation test
  const std::string results = read_text(dir + "/a/results.jsonl");
  CHECK(results.find("\"world_file\": \"" + dir + "/worlds/room/map.yaml\", \"world_hash\": \"") !=
        std::string::npos);
  CHECK(results.find("\"map_file\": \"" + dir + "/a/episodes/room_1_1_fe/map.saemap\"") !=
        std::string::npos);
  // Unchanged inputs: the resume finds both recorded and runs nothing.
  CHECK(test::run_tool(eval).exit_code == 0);
  CHECK(calls() == 2);

  // The saved map rewritten: the relocalisation test's record is refused, naming the map.
  const std::string map = dir + "/a/episodes/room_1_1_fe/map.saemap";
  test::write_file(map, "another map\n");
  test::ToolRun r = test::run_tool(eval);
  INFO(r.output);
  CHECK(r.exit_code == tools::kExitBadInput);
  CHECK(r.output.find(dir +
                      "/a/results.jsonl line 2: episode room|1|1|reloc-fe ran on the saved "
                      "map " +
                      map + " (hash ") != std::string::npos);
  CHECK(r.output.find("which has changed since (hash now ") != std::string::npos);
  CHECK(calls() == 2);
  test::write_file(map, "map\n");
  REQUIRE(test::run_tool(eval).exit_code == 0);  // restored: accepted again

  // The world's raster changed (one wall cell freed): every record of it is refused.
  raster[std::string("P5 20 20 255\n").size() + 5] = '\xfe';
  test::write_file(dir + "/worlds/room/map.pgm", raster);
  r = test::run_tool(eval);
  INFO(r.output);
  CHECK(r.exit_code == tools::kExitBadInput);
  CHECK(r.output.find(dir + "/a/results.jsonl line 1: episode room|1|1|fe ran on the world file " +
                      dir + "/worlds/room/map.yaml (hash ") != std::string::npos);
  CHECK(calls() == 2);
  // The raster restored it is accepted; then the resolution changed in the YAML alone (the same
  // cells, another world) is refused the same way.
  raster[std::string("P5 20 20 255\n").size() + 5] = '\0';
  test::write_file(dir + "/worlds/room/map.pgm", raster);
  REQUIRE(test::run_tool(eval).exit_code == 0);
  std::string coarse = yaml;
  coarse.replace(coarse.find("0.1"), 3, "0.2");
  test::write_file(dir + "/worlds/room/map.yaml", coarse);
  r = test::run_tool(eval);
  CHECK(r.exit_code == tools::kExitBadInput);
  CHECK(r.output.find("ran on the world file") != std::string::npos);
  CHECK(calls() == 2);
  // A second set made on the changed world cannot be merged with the first.
  const std::string other = eval.substr(0, eval.rfind("--out ")) + "--out " + dir + "/b";
  REQUIRE(test::run_tool(other).exit_code == 0);
  r = test::run_tool(test::tools_dir() + "/sae-eval --merge --out " + dir + "/merged " + dir +
                     "/a " + dir + "/b");
  INFO(r.output);
  CHECK(r.exit_code == tools::kExitBadInput);
  CHECK(r.output.find(dir + "/b/results.jsonl line 1: episode room|1|1|fe ran on the world file " +
                      dir + "/worlds/room/map.yaml with hash ") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir + "/merged/results.jsonl"));
}
