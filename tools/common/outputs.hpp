#pragma once
// The map picture of a simulated run (OpenCV drawing); the files every run writes (ROS map, TUM,
// JSON) are in run_files.hpp, included here.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "algos/mapping/occupancy_grid.hpp"
#include "hal/clock.hpp"
#include "hal/support/pose2.hpp"
#include "hal/support/status.hpp"
#include "platform/sim/world.hpp"
#include "tools/common/run_files.hpp"

namespace sae::tools {

// Overlays drawn on the believed-map panel.
struct MapOverlay {
  std::vector<Point2> frontier_cells;  // map frame
  std::vector<Pose2> viewpoints;       // arrows
  bool has_goal = false;
  Pose2 goal;
  std::vector<Point2> planned_path;
  std::vector<Point2> keyframes;
  // SAE: lighthouses (home first), their connections (index pairs), the keyframe hull and the
  // GGS route.
  std::vector<Point2> lighthouses;
  std::vector<std::pair<std::size_t, std::size_t>> lighthouse_connections;
  std::vector<Point2> hull;
  std::vector<Point2> ggs_route;
  // Occupied map cells with no true obstacle nearby (what map_accuracy counts against the map).
  std::vector<Point2> false_occupied;
  // Relocalisation test poses (map frame), drawn on both panels: green relocalised correctly,
  // orange relocalised to a wrong pose, red not relocalised.
  enum class PoseOutcome { correct, wrong, failed };
  std::vector<std::pair<Pose2, PoseOutcome>> test_poses;
};

// Two panels side by side: the believed map with the believed trajectory (left) and the true map
// with the true trajectory (right), each cropped to its content.
Status write_map_png(const std::string& path, const algos::OccupancyGrid& map,
                     const std::vector<Pose2>& believed_map, const sim::World& world,
                     const std::vector<Pose2>& true_world, const MapOverlay& overlay);

}  // namespace sae::tools
