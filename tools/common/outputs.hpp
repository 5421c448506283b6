#pragma once
// Files a run writes: ROS map_server map, TUM trajectories, the map picture, and a small JSON
// writer for summaries (keys in insertion order, so output is byte-stable).
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "algos/mapping/occupancy_grid.hpp"
#include "engine/tick_statistics.hpp"
#include "hal/clock.hpp"
#include "hal/core/pose2.hpp"
#include "hal/core/status.hpp"
#include "platform/sim/world.hpp"

namespace sae::tools {

// map.pgm (P5: 254 free, 0 occupied, 205 unknown, row 0 at the top) and map.yaml beside it.
Status write_ros_map(const algos::OccupancyGrid& grid, const std::string& pgm_path,
                     const std::string& yaml_path);

// TUM trajectory format: "timestamp tx ty tz qx qy qz qw" per line.
Status write_tum(const std::string& path, const std::vector<hal::TimeNs>& stamps,
                 const std::vector<Pose2>& poses);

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

class JsonWriter {
 public:
  JsonWriter& begin_object(const char* key = nullptr);
  JsonWriter& end_object();
  JsonWriter& begin_array(const char* key = nullptr);
  JsonWriter& end_array();
  JsonWriter& value(const char* key, double v);
  JsonWriter& value(const char* key, std::uint64_t v);
  JsonWriter& value(const char* key, std::int64_t v);
  JsonWriter& value(const char* key, int v) { return value(key, static_cast<std::int64_t>(v)); }
  JsonWriter& value(const char* key, bool v);
  JsonWriter& value(const char* key, const std::string& v);
  JsonWriter& value(const char* key, const char* v) { return value(key, std::string(v)); }
  const std::string& text() const { return text_; }
  Status write(const std::string& path) const;

 private:
  void key(const char* k);
  std::string text_;
  std::vector<bool> first_;
};

std::string json_escape(const std::string& s);

// The engine's tick figures into `json`: tick_compute_ms (the engine's own work, HAL reads
// excluded), hal_read_ms, tick_work_units (median / p99 / max each), and per stage
// tick_stage_ms and tick_stage_work_units.
void write_tick_statistics(JsonWriter& json, const engine::TickStatistics& statistics);

}  // namespace sae::tools
