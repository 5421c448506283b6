// SAE end to end, as a user runs it: on the default world with perfect odometry, the mission
// creates lighthouses, revisits them (LH-ALC), runs GGS clockwise and then anticlockwise, makes
// the final return home and ends Done; the map is scored against simulator ground truth.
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
}  // namespace

TEST_CASE(
    "SAE explores the default world with lighthouses, ALC and GGS both ways, and returns home") {
  const std::string out = test::temporary_dir("sae-default");
  const std::string command = test::tools_dir() +
                              "/sae-sim --strategy sae --drift 0 --duration-s 7000 --quiet --out " +
                              out + " > " + out + "/log.txt 2>&1";
  const int status = std::system(command.c_str());
  REQUIRE(WIFEXITED(status));
  REQUIRE(WEXITSTATUS(status) == 0);
  std::ifstream in(out + "/summary.json");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string summary = ss.str();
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
  // GGS adds keyframes and loop closures after discovery (the paper's Table I).
  CHECK(number_after(summary, "exploration_time_s") >
        number_after(summary, "exploration_time_without_ggs_s"));
}
