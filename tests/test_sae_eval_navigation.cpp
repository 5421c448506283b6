// sae-eval's navigation figures (issue 15): "nav-<strategy>" results (sae-sim --strategy navigate
// on an exploration's saved map) are summed per strategy apart from the explorations, with their
// successes (>= 90 % of goals reached and home within 0.5 m, as sae-sim judges them).
#include <catch2/catch.hpp>

#include "tools/common/json_reader.hpp"
#include "tools/sae-eval/episodes.hpp"

using namespace sae;
using namespace sae::tools;
using namespace sae::tools::eval;

TEST_CASE("the aggregate sums navigations on saved maps per strategy, apart from explorations") {
  auto record = [](const std::string& strategy, const std::string& summary) {
    EpisodeResult r;
    REQUIRE(parse_result_line(
        result_line({{"a", "", 1}, 1, 1.0, strategy, "", 0}, true, "", 1.0, summary), "t", r));
    return r;
  };
  const std::string ok =
      R"({"success": true, "return_home_error_m": 0.1, "coverage": 0.95, "map_accuracy": 0.95,
          "exploration_time_s": 100, "ate_rmse_m": 0.2})";
  std::vector<EpisodeResult> results = {
      record("fe", ok), record("sae", ok),
      record("nav-sae", R"({"navigation": {"goals": 50, "goals_reached": 47, "success": true,
                            "home_reached": true, "return_home_error_m": 0.1,
                            "relocalisations_correct": 120, "relocalisations_wrong": 1,
                            "relocalisations_by_phase": {
                              "none": {"correct": 0, "wrong": 0},
                              "discovery": {"correct": 80, "wrong": 1},
                              "refinement": {"correct": 40, "wrong": 0}}}})"),

      record("nav-fe", R"({"navigation": {"goals": 50, "goals_reached": 30, "success": false,
                           "home_reached": true, "return_home_error_m": 0.1,
                           "relocalisations_correct": 60, "relocalisations_wrong": 0}})")};
  const Aggregate a = aggregate(results, SuccessRule{});
  const StrategyFigures& fe = a.by_strategy.at("fe");
  const StrategyFigures& sae = a.by_strategy.at("sae");
  CHECK(a.by_strategy.count("nav-fe") == 0);
  CHECK(fe.episodes == 1);  // the navigation is not an exploration
  CHECK(sae.episodes == 1);
  CHECK(sae.navigation_tests == 1);
  CHECK(sae.navigation_successes == 1);
  CHECK(sae.navigation_goals == 50);
  CHECK(sae.navigation_goals_reached == 47);
  CHECK(sae.navigation_relocalisations == 120);
  CHECK(sae.navigation_relocalisations_wrong == 1);
  CHECK(fe.navigation_tests == 1);
  CHECK(fe.navigation_successes == 0);
  CHECK(fe.navigation_relocalisations == 60);
  CHECK(a.navigation_relocalisation_ratio == Approx(2.0));  // 120 / 60
  CHECK(sae.navigation_success_rate() == 1.0);
  CHECK(fe.navigation_success_rate() == 0.0);
  // By the matched saved keyframe's phase (none, discovery, refinement); a summary without the
  // split (FE's here, written before it) counts its relocalisations as none.
  CHECK(sae.navigation_relocalisations_by_phase[0] == 0);
  CHECK(sae.navigation_relocalisations_by_phase[1] == 80);
  CHECK(sae.navigation_relocalisations_by_phase[2] == 40);
  CHECK(sae.navigation_relocalisations_wrong_by_phase[1] == 1);
  CHECK(fe.navigation_relocalisations_by_phase[1] == 0);
  CHECK(fe.navigation_relocalisations_by_phase[0] == 60);
  EpisodeResult other;
  REQUIRE(parse_result_line(
      result_line({{"b", "", 1}, 1, 1.0, "nav-sae", "", 0}, true, "", 1.0,
                  R"({"navigation": {"goals": 4, "goals_reached": 4, "home_reached": true,
                      "return_home_error_m": 0.1, "relocalisations_correct": 10,
                      "relocalisations_by_phase": {"discovery": {"correct": 3, "wrong": 0},
                                                   "refinement": {"correct": 7, "wrong": 2}}}})"),
      "t", other));
  results.push_back(other);
  const Aggregate both = aggregate(results, SuccessRule{});
  CHECK(both.by_strategy.at("sae").navigation_relocalisations_by_phase[1] == 83);
  CHECK(both.by_strategy.at("sae").navigation_relocalisations_by_phase[2] == 47);
  CHECK(both.by_strategy.at("sae").navigation_relocalisations_wrong_by_phase[2] == 2);
  CHECK(both.by_world.at("b").at("sae").navigation_relocalisations_by_phase[2] == 7);
  CHECK(is_map_test("nav-sae"));
  CHECK(is_map_test("reloc-fe"));
  CHECK_FALSE(is_map_test("sae"));
  const Episode e = navigation_of({{"a", "", 1}, 3, 0.5, "sae", "", 0}, "m.saemap", 50);
  CHECK(e.strategy == "nav-sae");
  CHECK(e.navigate_poses == 50);
  CHECK(e.load_map == "m.saemap");
  CHECK(e.key() != Episode{{"a", "", 1}, 3, 0.5, "sae", "", 0}.key());
}

TEST_CASE("a navigation succeeds with >= 90 % of its goals and home within 0.5 m, errors fail") {
  const NavigationRule rule;
  const auto verdict = [&](const std::string& figures) {
    JsonValue v;
    REQUIRE(parse_json(figures, v, "t"));
    return navigation_verdict(v, rule);
  };
  // 45 of 50 is 0.90 exactly: reached; 44 is 0.88.
  CHECK(verdict(R"({"goals": 50, "goals_reached": 45, "home_reached": true,
                    "return_home_error_m": 0.5})")
            .success);
  const tools::SuccessVerdict few = verdict(
      R"({"goals": 50, "goals_reached": 44, "home_reached": true, "return_home_error_m": 0.1})");
  CHECK_FALSE(few.success);
  CHECK(few.failure_reason == "goals_reached_fraction 0.8800 < 0.90");
  const tools::SuccessVerdict far = verdict(
      R"({"goals": 50, "goals_reached": 50, "home_reached": false, "return_home_error_m": 0.51})");
  CHECK(far.failure_reason == "home not reached; return_home_error_m 0.5100 > 0.50");
  CHECK(verdict(R"({"goals": 0, "goals_reached": 0, "home_reached": true,
                    "return_home_error_m": 0.0})")
            .success);  // no goals: all of them reached
  CHECK_FALSE(verdict(R"({"goals_reached": 3, "home_reached": true})").success);
  CHECK_FALSE(verdict(R"({"goals": 5, "goals_reached": 6, "home_reached": true,
                          "return_home_error_m": 0.0})")
                  .success);
  CHECK_FALSE(verdict(R"({"goals": 5, "goals_reached": 5, "home_reached": true})").success);

  // A navigation that crashed counts as a failed one.
  EpisodeResult crashed;
  REQUIRE(parse_result_line(
      result_line({{"a", "", 1}, 1, 1.0, "nav-sae", "", 0}, false, "crashed", 1.0, ""), "t",
      crashed));
  EpisodeResult reached;
  REQUIRE(parse_result_line(
      result_line({{"b", "", 1}, 1, 1.0, "nav-sae", "", 0}, true, "", 1.0,
                  R"({"navigation": {"goals": 2, "goals_reached": 2, "home_reached": true,
                      "return_home_error_m": 0.2}})"),
      "t", reached));
  const Aggregate a = aggregate({crashed, reached}, SuccessRule{}, rule);
  const StrategyFigures& sae = a.by_strategy.at("sae");
  CHECK(sae.navigation_tests == 1);
  CHECK(sae.navigation_errors == 1);
  CHECK(sae.navigation_success_rate() == 0.5);
  CHECK(a.navigation_relocalisation_ratio == 0.0);  // no FE
  CHECK(a.errors.size() == 1);
}
