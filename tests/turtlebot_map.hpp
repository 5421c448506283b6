#pragma once
// The saved map the navigation and relocalisation CLI tests start from: sae-sim exploring the
// shared turtlebot3 world with FE (no drift, 600 s) and saving its map.
#include <catch2/catch.hpp>
#include <string>

#include "tests/support.hpp"

namespace sae::test {

// The shared dataset's turtlebot3 world, as a path under shared_data_dir().
inline const char* const kTurtlebotWorld = "maps/ros/turtlebot3_world/map.yaml";

// sae-sim's --world argument for it.
inline std::string turtlebot_world_argument() {
  return "--world " + shared_data_dir() + "/" + kTurtlebotWorld;
}

// Explores the world with FE and saves the map to `dir`/map.saemap (the run's output in
// `dir`/explore); the run must succeed (Catch REQUIRE, its output shown).
inline void explore_and_save_turtlebot_map(const std::string& dir) {
  const ToolRun r = run_built_tool(
      "sae-sim", turtlebot_world_argument() + " --strategy fe --drift 0 --duration-s 600 --quiet " +
                     "--save-map " + dir + "/map.saemap --out " + dir + "/explore");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
}

}  // namespace sae::test
