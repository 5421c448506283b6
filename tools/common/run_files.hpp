#pragma once
// Files a run writes, simulated or on the device: ROS map_server map, TUM trajectories, and a
// small JSON writer for summaries (keys in insertion order, so output is byte-stable). Standard
// library only (no OpenCV), so the device tool shares them.
#include <cstdint>
#include <string>
#include <vector>

#include "algos/mapping/occupancy_grid.hpp"
#include "engine/tick_statistics.hpp"
#include "hal/clock.hpp"
#include "hal/support/pose2.hpp"
#include "hal/support/status.hpp"

namespace sae::tools {

// map.pgm (P5: 254 free, 0 occupied, 205 unknown, row 0 at the top) and map.yaml beside it.
Status write_ros_map(const algos::OccupancyGrid& grid, const std::string& pgm_path,
                     const std::string& yaml_path);

// TUM trajectory format: "timestamp tx ty tz qx qy qz qw" per line.
Status write_tum(const std::string& path, const std::vector<hal::TimeNs>& stamps,
                 const std::vector<Pose2>& poses);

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
  // An object or an array: '{' / '[' after its key, and its closing '}' / ']'.
  void open(const char* k, char bracket);
  void close(char bracket);
  std::string text_;
  std::vector<bool> first_;
};

std::string json_escape(const std::string& s);

// The engine's tick figures into `json`: tick_compute_ms (the engine's own work, HAL reads
// excluded), hal_read_ms, tick_work_units (median / p99 / max each), and per stage
// tick_stage_ms and tick_stage_work_units, each stage's tick_stage_work_budget and the ticks over
// it (tick_stage_budget_overruns).
void write_tick_statistics(JsonWriter& json, const engine::TickStatistics& statistics);

}  // namespace sae::tools
