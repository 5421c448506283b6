// The test helpers themselves (support.hpp): a key missing from a summary fails the test, and a
// test whose shared dataset is absent is reported as skipped (exit 77), or fails when the data is
// required, never passes.
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <string>

#include "tests/support.hpp"

using namespace sae;

namespace {
int exit_status(const std::string& command) {
  const int status = std::system((command + " > /dev/null 2>&1").c_str());
  REQUIRE(WIFEXITED(status));
  return WEXITSTATUS(status);
}
}  // namespace

TEST_CASE("number_after: reads the number after the key") {
  const std::string json = "{\"coverage\": 0.95, \"collisions\": 0, \"offset_m\": -2.5}";
  CHECK(test::number_after(json, "coverage") == 0.95);
  CHECK(test::number_after(json, "collisions") == 0.0);
  CHECK(test::number_after(json, "offset_m") == -2.5);
}

// [!shouldfail]: Catch reports this case as passed only when an assertion in it fails.
TEST_CASE("number_after: a missing key fails the test", "[!shouldfail]") {
  test::number_after("{\"coverage\": 0.95}", "map_accuracy");
}

TEST_CASE("a test whose shared dataset is absent is skipped, or fails when the data is required") {
  // test_sim_world's shared-data case with the data pointed at an empty folder.
  const std::string empty = test::temporary_dir("no-shared-data");
  const std::string binary = test::tools_dir() + "/test_sim_world";
  const std::string dataset_case =
      " \"ROS maps of the shared dataset load with the raster their PGM header declares\"";
  const std::string env = "env -u SAE_REQUIRE_SHARED_DATA SAE_SHARED_DATA=" + empty + " ";
  CHECK(exit_status(env + binary + dataset_case) == test::kSkipReturnCode);
  CHECK(exit_status(env + "SAE_REQUIRE_SHARED_DATA=1 " + binary + dataset_case) == 1);
  // A case of the same executable that needs no dataset passes with exit 0: 77 means a skip.
  CHECK(exit_status(env + binary +
                    " \"HouseExpo: the shipped L-shaped plan rasterises to its polygon area\"") ==
        0);
}
