// Navigation on a saved map end to end (issue 15): sae-sim explores a small world with FE and
// saves the map, then drives the world's first four fixed poses on it with --strategy navigate
// (guided relocalisation of every keyframe, corrections applied to the pose) and comes home.
// About 25 s of wall time in the release build.
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "algos/map_file/loaded_map.hpp"
#include "engine/engine_options.hpp"
#include "engine/loaded_map_capacities.hpp"
#include "tests/support.hpp"
#include "tests/turtlebot_map.hpp"

using namespace sae;

namespace {
using Result = test::ToolRun;

Result run(const std::string& arguments) { return test::run_built_tool("sae-sim", arguments); }

std::string read(const std::string& path) { return test::read_file(path); }
}  // namespace

TEST_CASE("sae-sim --strategy navigate needs a saved map and says so") {
  const Result r = run("--strategy navigate --quiet");
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("--strategy navigate needs --load-map") != std::string::npos);
  const Result bad = run("--strategy navigate --navigate-poses x --quiet");
  CHECK(bad.exit_code == 2);
  CHECK(bad.output.find("--navigate-poses needs a pose count") != std::string::npos);
}

TEST_CASE("sae-sim navigates the world's fixed poses on a saved map and returns home") {
  if (!test::shared_data_available(test::kTurtlebotWorld)) return;
  const std::string world = test::turtlebot_world_argument();
  const std::string dir = test::temporary_dir("navigate");
  test::explore_and_save_turtlebot_map(dir);
  // Every keyframe of an FE map was taken in discovery (format 3 records the phase).
  {
    const std::string bytes = read(dir + "/map.saemap");
    const auto* data = reinterpret_cast<const std::uint8_t*>(bytes.data());
    algos::map_file::LoadedMap map;
    REQUIRE(map.reserve(algos::map_file::fitted_capacities(
        engine::loaded_map_capacities(engine::EngineOptions{}), data, bytes.size())));
    const Status loaded = algos::map_file::load_map(dir + "/map.saemap", map);
    INFO(loaded.message());
    REQUIRE(loaded);
    REQUIRE(map.keyframes().size() > 10);
    for (const algos::map_file::MapKeyframe& k : map.keyframes())
      CHECK(k.phase == static_cast<std::uint8_t>(algos::KeyframePhase::discovery));
  }
  const std::string out = dir + "/navigate";
  const Result r = run(world + " --strategy navigate --load-map " + dir +
                       "/map.saemap --navigate-poses 4 --quiet --out " + out);
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const std::string summary = read(out + "/summary.json");
  INFO(summary);
  CHECK(test::number_at(summary, {"navigation", "goals"}) == 4);
  // Measured: all 4 within 0.15-0.19 m of the true goal, 17 relocalisations, 0 wrong.
  CHECK(test::number_at(summary, {"navigation", "goals_reached"}) >= 3);
  CHECK(test::number_at(summary, {"navigation", "relocalisations_correct"}) > 0);
  CHECK(test::number_at(summary, {"navigation", "relocalisations_wrong"}) == 0);
  // By the saved keyframe's phase: an FE map's are all discovery.
  CHECK(test::number_at(summary,
                        {"navigation", "relocalisations_by_phase", "discovery", "correct"}) ==
        test::number_at(summary, {"navigation", "relocalisations_correct"}));
  CHECK(test::number_at(summary,
                        {"navigation", "relocalisations_by_phase", "refinement", "correct"}) == 0);
  CHECK(test::number_at(summary, {"navigation", "relocalisations_by_phase", "none", "correct"}) ==
        0);
  CHECK(test::number_at(summary, {"navigation", "relocalisation_corrections_applied"}) ==
        test::number_at(summary, {"navigation", "relocalisations"}));
  CHECK(test::number_at(summary, {"navigation", "collisions"}) == 0);
  CHECK(test::number_at(summary, {"navigation", "return_home_error_m"}) < 0.5);
  CHECK(summary.find("\"home_reached\": true") != std::string::npos);
  CHECK(summary.find("\"final_state\": \"done\"") != std::string::npos);
  CHECK(std::filesystem::exists(out + "/relocalisation_heatmap.png"));
  CHECK(std::filesystem::file_size(out + "/relocalisation_heatmap.png") > 100);
}
