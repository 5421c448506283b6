// The odometry calibration end to end: sae-sim explores the default world at drift 1, seed 1
// (the simulator draws a mean wheel scale of +1.58 % for that seed), and the engine's estimate in
// summary.json must match the simulator's true value, which the tool reads from the simulator.
// 1500 s of simulated time (about 230 m driven, a minute on 2 cores): on this world the estimate
// reaches 0.3 % only after about 140 m (at 80 m it was still +0.56 %).
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/support.hpp"

using namespace sae;

namespace {
std::string read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The number after "key": inside the odometry_calibration object.
double number(const std::string& json, const std::string& key) {
  const std::size_t object = json.find("\"odometry_calibration\"");
  REQUIRE(object != std::string::npos);
  const std::size_t at = json.find("\"" + key + "\": ", object);
  REQUIRE(at != std::string::npos);
  return std::strtod(json.c_str() + at + key.size() + 4, nullptr);
}
}  // namespace

TEST_CASE("the wheel scale estimated from the depth scans matches the simulator's within 0.3 %") {
  const std::string out = test::temporary_dir("calibration-default");
  const std::string command = test::tools_dir() + "/sae-sim --seed 1 --drift 1 --duration-s 1500 " +
                              "--quiet --out " + out + " > " + out + "/log.txt 2>&1";
  const int status = std::system(command.c_str());
  REQUIRE(WIFEXITED(status));
  REQUIRE(WEXITSTATUS(status) == 0);
  const std::string summary = read(out + "/summary.json");
  const double true_left = number(summary, "true_wheel_scale_left");
  const double true_right = number(summary, "true_wheel_scale_right");
  const double left = number(summary, "wheel_scale_left");
  const double right = number(summary, "wheel_scale_right");
  INFO(summary.substr(summary.find("\"odometry_calibration\""), 1400));
  // The seed's draw, worked out from the simulator's calibration stream: +1.58 % on the mean.
  CHECK(0.5 * (true_left + true_right) == Approx(1.0158).margin(0.0005));
  const double error = 0.5 * (left + right) / (0.5 * (true_left + true_right)) - 1.0;
  CHECK(std::fabs(error) <= 0.003);
  CHECK(number(summary, "wheel_scale_error") == Approx(error).margin(1e-9));
  CHECK(number(summary, "updates") >= 50);
  // Converged, and so applied to the dead reckoning.
  const double converged_at = number(summary, "distance_m_at_first_converged");
  CHECK(converged_at > 0.0);
  CHECK(number(summary, "applied_wheel_scale_left") != 1.0);
}
