// SAE end to end, as a user runs it: on the default world with perfect odometry, the mission
// creates lighthouses, revisits them (LH-ALC), runs GGS clockwise and then anticlockwise, makes
// the final return home and ends Done; the map is scored against simulator ground truth.
#include <catch2/catch.hpp>

#include "engine/visual_frontend.hpp"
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
  // Real time (counted, not timed): no tick's visual work passes its per-tick budget
  // (visual.work_units_per_tick), however many keyframes a lighthouse spin makes.
  CHECK(test::number_at(summary, {"tick_stage_work_units", "visual", "max"}) <=
        static_cast<double>(engine::VisualOptions{}.work_units_per_tick));
  CHECK(test::number_at(summary, {"visual", "skipped_busy"}) == 0);
  // GGS adds keyframes and loop closures after discovery (the paper's Table I).
  CHECK(number_after(summary, "exploration_time_s") >
        number_after(summary, "exploration_time_without_ggs_s"));
}
