// SAE end to end, as a user runs it: on the default world with perfect odometry, the mission
// creates lighthouses, revisits them (LH-ALC), runs GGS clockwise and then anticlockwise, makes
// the final return home and ends Done; the map is scored against simulator ground truth.
#include <catch2/catch.hpp>

#include "tests/support.hpp"

using namespace sae;

using test::number_after;

TEST_CASE(
    "SAE explores the default world with lighthouses, ALC and GGS both ways, and returns home") {
  const std::string summary =
      test::run_sae_sim_summary("--strategy sae --drift 0 --duration-s 7000", "sae-default");
  INFO(summary);
  CHECK(summary.find("\"success\": true") != std::string::npos);
  CHECK(summary.find("\"final_state\": \"done\"") != std::string::npos);
  CHECK(number_after(summary, "lighthouse_count") >= 2);
  CHECK(number_after(summary, "timer") + number_after(summary, "uncertainty") >= 1);
  CHECK(summary.find("ggs_clockwise -> ggs_anticlockwise") != std::string::npos);
  CHECK(summary.find("ggs_anticlockwise -> final_return_travel") != std::string::npos);
  CHECK(number_after(summary, "ggs_legs") >= 4);
  CHECK(number_after(summary, "loop_closures_false") == 0);
  CHECK(number_after(summary, "coverage") >= 0.97);
  CHECK(number_after(summary, "map_accuracy") >= 0.95);
  CHECK(number_after(summary, "return_home_error_m") <= 0.3);
  CHECK(number_after(summary, "collisions") == 0);
  // Real time (counted, not timed): no tick's work in any stage passes that stage's budget
  // (the visual pipeline's however many keyframes a lighthouse spin makes).
  test::check_tick_budgets(summary);
  CHECK(test::number_at(summary, {"visual", "skipped_busy"}) == 0);
  // GGS adds keyframes and loop closures after discovery (the paper's Table I).
  CHECK(number_after(summary, "exploration_time_s") >
        number_after(summary, "exploration_time_without_ggs_s"));
}

namespace {
// summary.json's "output_hash": "<16 hex digits>" (the hash over every tick's outputs).
std::string output_hash(const std::string& summary) {
  const std::string key = "\"output_hash\": \"";
  const auto at = summary.find(key);
  INFO(summary);
  REQUIRE(at != std::string::npos);
  return summary.substr(at + key.size(), 16);
}
}  // namespace

TEST_CASE("sae-sim gives the same output_hash in two processes, for fe and for sae") {
  // 120 s of the default world each, about 2 s of CPU per run; each run is its own process.
  const std::string fe_args = "--strategy fe --duration-s 120";
  const std::string sae_args = "--strategy sae --duration-s 120";
  const std::string fe = output_hash(test::run_sae_sim_summary(fe_args, "determinism-fe-1"));
  CHECK(output_hash(test::run_sae_sim_summary(fe_args, "determinism-fe-2")) == fe);
  const std::string sae = output_hash(test::run_sae_sim_summary(sae_args, "determinism-sae-1"));
  CHECK(output_hash(test::run_sae_sim_summary(sae_args, "determinism-sae-2")) == sae);
  // The hash does see the outputs: the two strategies drive differently.
  CHECK(fe != sae);
}

TEST_CASE("under drift, SAE's loop closures keep its trajectory error below dead reckoning's") {
  // 300 s of the default world at the default drift (--drift 1), seed 1, about 6 s of CPU per
  // run. Without loop closures the pose graph holds only odometry edges, so its estimate is dead
  // reckoning and its error grows with the distance driven; with them, every revisit of a
  // lighthouse ties the keyframes back to the ones made there earlier. Measured on 37e2c64: ATE
  // 0.064 m with closures (15 closures), 0.194 m without, FE 0.469 m.
  const std::string base = "--strategy sae --drift 1 --seed 1 --duration-s 300";
  const std::string with_closures = test::run_sae_sim_summary(base, "drift-sae");
  const std::string without_closures =
      test::run_sae_sim_summary(base + " --set visual.loop_closure_enabled=false", "drift-sae-dr");
  const std::string fe =
      test::run_sae_sim_summary("--strategy fe --drift 1 --seed 1 --duration-s 300", "drift-fe");
  INFO(with_closures);
  CHECK(number_after(with_closures, "lighthouse_count") >= 2);
  CHECK(number_after(with_closures, "loop_closures") >= 5);
  CHECK(number_after(with_closures, "loop_closures_false") == 0);
  CHECK(number_after(without_closures, "loop_closures") == 0);
  const double ate_m = number_after(with_closures, "ate_rmse_m");
  CHECK(ate_m < 0.5 * number_after(without_closures, "ate_rmse_m"));
  CHECK(ate_m < 0.5 * number_after(fe, "ate_rmse_m"));
  // Under drift the back-end optimises and rebuilds the map after every closure: still within
  // the slam, snapshot and every other stage's budget.
  test::check_tick_budgets(with_closures);
  test::check_tick_budgets(fe);
}
