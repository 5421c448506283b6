// Frontier exploration end to end, as a user runs it: with perfect odometry, FE must explore the
// world to coverage >= 0.97 (scored against simulator ground truth) and return home.
#include <catch2/catch.hpp>

#include "tests/support.hpp"

using namespace sae;

namespace {
using test::number_after;

std::string explore(const std::string& world_arguments, const std::string& name) {
  return test::run_sae_sim_summary(world_arguments + " --strategy fe --drift 0 --duration-s 3000",
                                   "fe-" + name);
}

void check_explored(const std::string& summary) {
  INFO(summary);
  CHECK(summary.find("\"success\": true") != std::string::npos);
  CHECK(summary.find("exploration complete") != std::string::npos);
  CHECK(number_after(summary, "coverage") >= 0.97);
  CHECK(number_after(summary, "map_accuracy") >= 0.95);
  CHECK(number_after(summary, "return_home_error_m") <= 0.3);
  CHECK(number_after(summary, "collisions") == 0.0);
  test::check_tick_budgets(summary);
}
}  // namespace

TEST_CASE("FE explores the default world with perfect odometry and returns home") {
  check_explored(explore("", "default"));
}

TEST_CASE("FE explores the AWS small house with perfect odometry and returns home") {
  if (!test::shared_data_available("maps/ros/aws_small_house/map.yaml")) return;
  check_explored(
      explore("--world " + test::shared_data_dir() + "/maps/ros/aws_small_house/map.yaml", "aws"));
}

TEST_CASE("FE explores turtlebot3_world among its pillars with perfect odometry, without contact") {
  // The pillars' far sides stay unseen until the robot is beside them: this world caught the arc
  // that brushed an unobserved pillar corner and the no-return beams that erased a pillar face
  // seen nearer than the depth sensor's minimum range.
  if (!test::shared_data_available("maps/ros/turtlebot3_world/map.yaml")) return;
  check_explored(
      explore("--world " + test::shared_data_dir() + "/maps/ros/turtlebot3_world/map.yaml", "tb3"));
}
