// Frontier exploration end to end, as a user runs it: with perfect odometry, FE must explore the
// world to coverage >= 0.97 (scored against simulator ground truth) and return home.
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "tests/support.hpp"

using namespace sae;

namespace {
double number_after(const std::string& json, const std::string& key) {
  const auto at = json.find("\"" + key + "\": ");
  if (at == std::string::npos) return -1.0;
  return std::atof(json.c_str() + at + key.size() + 4);
}

std::string explore(const std::string& world_arguments, const std::string& name) {
  const std::string out = test::temporary_dir("fe-" + name);
  const std::string command = test::tools_dir() + "/sae-sim " + world_arguments +
                              " --strategy fe --drift 0 --duration-s 3000 --quiet --out " + out +
                              " > " + out + "/log.txt 2>&1";
  const int status = std::system(command.c_str());
  REQUIRE(WIFEXITED(status));
  REQUIRE(WEXITSTATUS(status) == 0);
  std::ifstream in(out + "/summary.json");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void check_explored(const std::string& summary) {
  INFO(summary);
  CHECK(summary.find("\"success\": true") != std::string::npos);
  CHECK(summary.find("exploration complete") != std::string::npos);
  CHECK(number_after(summary, "coverage") >= 0.97);
  CHECK(number_after(summary, "map_accuracy") >= 0.95);
  CHECK(number_after(summary, "return_home_error_m") <= 0.3);
  CHECK(number_after(summary, "collisions") == 0.0);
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
