#include "tools/common/outputs.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <opencv2/imgproc.hpp>

#include "tools/common/png.hpp"

namespace sae::tools {

Status write_ros_map(const algos::OccupancyGrid& grid, const std::string& pgm_path,
                     const std::string& yaml_path) {
  std::ofstream pgm(pgm_path, std::ios::binary);
  if (!pgm) return Status::error(pgm_path + ": cannot write");
  pgm << "P5\n# sae map\n" << grid.width() << " " << grid.height() << "\n255\n";
  std::vector<char> row(static_cast<std::size_t>(grid.width()));
  for (int y = grid.height() - 1; y >= 0; --y) {
    for (int x = 0; x < grid.width(); ++x) {
      const auto s = grid.state({x, y});
      row[static_cast<std::size_t>(x)] = static_cast<char>(
          s == algos::CellState::free ? 254 : (s == algos::CellState::occupied ? 0 : 205));
    }
    pgm.write(row.data(), static_cast<std::streamsize>(row.size()));
  }
  if (!pgm) return Status::error(pgm_path + ": write failed");
  std::ofstream yaml(yaml_path);
  if (!yaml) return Status::error(yaml_path + ": cannot write");
  const std::string image = pgm_path.substr(pgm_path.find_last_of('/') + 1);
  char buffer[256];
  std::snprintf(buffer, sizeof buffer,
                "image: %s\nmode: trinary\nresolution: %.6f\norigin: [%.6f, %.6f, 0.0]\nnegate: 0\n"
                "occupied_thresh: 0.65\nfree_thresh: 0.196\n",
                image.c_str(), grid.resolution_m(), grid.origin().x, grid.origin().y);
  yaml << buffer;
  return yaml ? Status::ok() : Status::error(yaml_path + ": write failed");
}

Status write_tum(const std::string& path, const std::vector<hal::TimeNs>& stamps,
                 const std::vector<Pose2>& poses) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return Status::error(path + ": cannot write");
  const std::size_t n = std::min(stamps.size(), poses.size());
  for (std::size_t i = 0; i < n; ++i) {
    const Pose2& p = poses[i];
    std::fprintf(f, "%.6f %.6f %.6f 0 0 0 %.9f %.9f\n", hal::to_seconds(stamps[i]), p.x, p.y,
                 std::sin(0.5 * p.yaw), std::cos(0.5 * p.yaw));
  }
  const bool ok = std::fclose(f) == 0;
  return ok ? Status::ok() : Status::error(path + ": write failed");
}

namespace {

// A square picture of a map-frame window; both panels share one window so they compare directly.
struct Panel {
  cv::Mat image;
  double x0 = 0, y1 = 0, scale = 1;  // pixels per metre
  cv::Point pixel(const Point2& p) const {
    return {static_cast<int>(std::lround((p.x - x0) * scale)),
            static_cast<int>(std::lround((y1 - p.y) * scale))};
  }
  Point2 point(int column, int row) const {
    return {x0 + (column + 0.5) / scale, y1 - (row + 0.5) / scale};
  }
};

constexpr int kPanelPixels = 720;

void draw_trajectory(Panel& panel, const std::vector<Pose2>& poses, const cv::Scalar& colour) {
  std::vector<cv::Point> points;
  points.reserve(poses.size());
  for (const auto& p : poses) points.push_back(panel.pixel(p.position()));
  if (points.size() >= 2) cv::polylines(panel.image, points, false, colour, 2, cv::LINE_AA);
  if (!points.empty()) cv::circle(panel.image, points.front(), 6, cv::Scalar(0, 160, 0), -1);
}

}  // namespace

Status write_map_png(const std::string& path, const algos::OccupancyGrid& map,
                     const std::vector<Pose2>& believed_map, const sim::World& world,
                     const std::vector<Pose2>& true_world, const MapOverlay& overlay) {
  // One window for both panels, in the map frame: known map cells, the believed trajectory and
  // the true free space seen through the true start pose.
  const Pose2 world_to_map = world.start.inverse();
  double min_x = 1e9, min_y = 1e9, max_x = -1e9, max_y = -1e9;
  const auto grow = [&](const Point2& p) {
    min_x = std::min(min_x, p.x), max_x = std::max(max_x, p.x);
    min_y = std::min(min_y, p.y), max_y = std::max(max_y, p.y);
  };
  for (std::size_t i = 0; i < map.cell_count(); ++i)
    if (map.state_at(i) != algos::CellState::unknown) grow(map.center_of(map.cell_of_index(i)));
  for (const auto& p : believed_map) grow(p.position());
  for (int r = 0; r < world.height; ++r)
    for (int c = 0; c < world.width; ++c)
      if (!world.occupied[world.index(c, r)]) grow(world_to_map.transform(world.center_of(c, r)));
  if (min_x > max_x) min_x = min_y = -1.0, max_x = max_y = 1.0;
  const double margin = 0.5;
  Panel left;
  left.scale =
      kPanelPixels / std::max({max_x - min_x + 2 * margin, max_y - min_y + 2 * margin, 1.0});
  left.x0 = min_x - margin;
  left.y1 = max_y + margin;
  left.image = cv::Mat(kPanelPixels, kPanelPixels, CV_8UC3, cv::Scalar(160, 160, 160));
  Panel right = left;
  right.image = cv::Mat(kPanelPixels, kPanelPixels, CV_8UC3, cv::Scalar(160, 160, 160));

  // Each pixel samples the map (left) and the true world (right) at its map-frame point.
  for (int row = 0; row < kPanelPixels; ++row)
    for (int column = 0; column < kPanelPixels; ++column) {
      const Point2 p = left.point(column, row);
      const auto s = map.state_or_unknown(map.cell_at(p));
      if (s != algos::CellState::unknown) {
        const std::uint8_t v = s == algos::CellState::free ? 255 : 0;
        left.image.at<cv::Vec3b>(row, column) = cv::Vec3b(v, v, v);
      }
      int wc, wr;
      world.cell_of(world.start.transform(p), wc, wr);
      if (world.in_bounds(wc, wr)) {
        const std::uint8_t v = world.occupied[world.index(wc, wr)] ? 0 : 255;
        right.image.at<cv::Vec3b>(row, column) = cv::Vec3b(v, v, v);
      }
    }

  for (const auto& k : overlay.keyframes)
    cv::circle(left.image, left.pixel(k), 2, cv::Scalar(0, 200, 255), -1);
  for (const auto& f : overlay.frontier_cells)
    cv::circle(left.image, left.pixel(f), 1, cv::Scalar(255, 80, 0), -1);
  for (const auto& f : overlay.false_occupied)
    cv::circle(left.image, left.pixel(f), 2, cv::Scalar(0, 0, 255), -1);
  if (overlay.planned_path.size() >= 2) {
    std::vector<cv::Point> pts;
    for (const auto& p : overlay.planned_path) pts.push_back(left.pixel(p));
    cv::polylines(left.image, pts, false, cv::Scalar(255, 0, 255), 1, cv::LINE_AA);
  }
  draw_trajectory(left, believed_map, cv::Scalar(200, 60, 0));
  for (const auto& v : overlay.viewpoints) {
    const Point2 tip{v.x + 0.4 * std::cos(v.yaw), v.y + 0.4 * std::sin(v.yaw)};
    cv::arrowedLine(left.image, left.pixel(v.position()), left.pixel(tip), cv::Scalar(0, 170, 0), 2,
                    cv::LINE_AA, 0, 0.3);
  }
  if (overlay.has_goal)
    cv::circle(left.image, left.pixel(overlay.goal.position()), 8, cv::Scalar(0, 0, 255), 2);
  if (overlay.hull.size() >= 3) {
    std::vector<cv::Point> pts;
    for (const auto& p : overlay.hull) pts.push_back(left.pixel(p));
    cv::polylines(left.image, pts, true, cv::Scalar(120, 120, 120), 1, cv::LINE_AA);
  }
  if (overlay.ggs_route.size() >= 2) {
    std::vector<cv::Point> pts;
    for (const auto& p : overlay.ggs_route) pts.push_back(left.pixel(p));
    cv::polylines(left.image, pts, false, cv::Scalar(0, 140, 255), 2, cv::LINE_AA);
  }
  for (const auto& c : overlay.lighthouse_connections)
    if (c.first < overlay.lighthouses.size() && c.second < overlay.lighthouses.size())
      cv::line(left.image, left.pixel(overlay.lighthouses[c.first]),
               left.pixel(overlay.lighthouses[c.second]), cv::Scalar(0, 200, 200), 2, cv::LINE_AA);
  for (std::size_t i = 0; i < overlay.lighthouses.size(); ++i) {
    const cv::Point at = left.pixel(overlay.lighthouses[i]);
    cv::circle(left.image, at, i == 0 ? 9 : 7, cv::Scalar(0, 215, 255), -1, cv::LINE_AA);
    cv::circle(left.image, at, i == 0 ? 9 : 7, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }

  for (const auto& [pose, outcome] : overlay.test_poses) {
    const cv::Scalar colour = outcome == MapOverlay::PoseOutcome::correct ? cv::Scalar(0, 190, 0)
                              : outcome == MapOverlay::PoseOutcome::wrong ? cv::Scalar(0, 140, 255)
                                                                          : cv::Scalar(0, 0, 230);
    const Point2 tip{pose.x + 0.35 * std::cos(pose.yaw), pose.y + 0.35 * std::sin(pose.yaw)};
    for (Panel* panel : {&left, &right}) {
      cv::circle(panel->image, panel->pixel(pose.position()), 5, colour, -1, cv::LINE_AA);
      cv::line(panel->image, panel->pixel(pose.position()), panel->pixel(tip), colour, 2,
               cv::LINE_AA);
    }
  }

  std::vector<Pose2> truth_map;
  truth_map.reserve(true_world.size());
  for (const auto& p : true_world) truth_map.push_back(world_to_map.compose(p));
  draw_trajectory(right, truth_map, cv::Scalar(0, 0, 220));

  cv::Mat both;
  cv::hconcat(left.image, right.image, both);
  cv::line(both, {kPanelPixels, 0}, {kPanelPixels, kPanelPixels - 1}, cv::Scalar(60, 60, 60), 2);
  cv::putText(both, "believed map + trajectory", {10, 24}, cv::FONT_HERSHEY_SIMPLEX, 0.7,
              cv::Scalar(40, 40, 40), 2);
  cv::putText(both, "ground truth + true trajectory (map frame)", {kPanelPixels + 10, 24},
              cv::FONT_HERSHEY_SIMPLEX, 0.7, cv::Scalar(40, 40, 40), 2);
  cv::Mat rgb;
  cv::cvtColor(both, rgb, cv::COLOR_BGR2RGB);
  return write_png_rgb(path, rgb.data, rgb.cols, rgb.rows);
}

std::string json_escape(const std::string& s) {
  std::string out;
  for (const char ch : s) {
    switch (ch) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(ch) < 0x20) {
          char buffer[8];
          std::snprintf(buffer, sizeof buffer, "\\u%04x", ch);
          out += buffer;
        } else {
          out += ch;
        }
    }
  }
  return out;
}

void JsonWriter::key(const char* k) {
  if (!first_.empty()) {
    if (!first_.back()) text_ += ",";
    first_.back() = false;
    text_ += "\n" + std::string(2 * first_.size(), ' ');
  }
  if (k) text_ += "\"" + json_escape(k) + "\": ";
}
JsonWriter& JsonWriter::begin_object(const char* k) {
  key(k);
  text_ += "{";
  first_.push_back(true);
  return *this;
}
JsonWriter& JsonWriter::end_object() {
  const bool empty = first_.back();
  first_.pop_back();
  if (!empty) text_ += "\n" + std::string(2 * first_.size(), ' ');
  text_ += "}";
  if (first_.empty()) text_ += "\n";
  return *this;
}
JsonWriter& JsonWriter::begin_array(const char* k) {
  key(k);
  text_ += "[";
  first_.push_back(true);
  return *this;
}
JsonWriter& JsonWriter::end_array() {
  const bool empty = first_.back();
  first_.pop_back();
  if (!empty) text_ += "\n" + std::string(2 * first_.size(), ' ');
  text_ += "]";
  return *this;
}
JsonWriter& JsonWriter::value(const char* k, double v) {
  key(k);
  if (!std::isfinite(v)) {
    text_ += "null";
  } else {
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "%.10g", v);
    text_ += buffer;
  }
  return *this;
}
JsonWriter& JsonWriter::value(const char* k, std::uint64_t v) {
  key(k);
  text_ += std::to_string(v);
  return *this;
}
JsonWriter& JsonWriter::value(const char* k, std::int64_t v) {
  key(k);
  text_ += std::to_string(v);
  return *this;
}
JsonWriter& JsonWriter::value(const char* k, bool v) {
  key(k);
  text_ += v ? "true" : "false";
  return *this;
}
JsonWriter& JsonWriter::value(const char* k, const std::string& v) {
  key(k);
  text_ += "\"" + json_escape(v) + "\"";
  return *this;
}
Status JsonWriter::write(const std::string& path) const {
  std::ofstream out(path);
  if (!out) return Status::error(path + ": cannot write");
  out << text_;
  return out ? Status::ok() : Status::error(path + ": write failed");
}

namespace {
void write_summary(JsonWriter& json, const char* key, const engine::HistogramSummary& s) {
  json.begin_object(key)
      .value("median", s.median)
      .value("p99", s.p99)
      .value("max", s.max)
      .end_object();
}
}  // namespace

void write_tick_statistics(JsonWriter& json, const engine::TickStatistics& statistics) {
  write_summary(json, "tick_compute_ms", statistics.compute_ms());
  write_summary(json, "hal_read_ms", statistics.hal_read_ms());
  write_summary(json, "tick_work_units", statistics.work_units());
  json.begin_object("tick_stage_ms");
  for (std::size_t i = 0; i < engine::kTickStageCount; ++i) {
    const auto stage = static_cast<engine::TickStage>(i);
    write_summary(json, engine::to_string(stage), statistics.stage_ms(stage));
  }
  json.end_object().begin_object("tick_stage_work_units");
  for (std::size_t i = 0; i < engine::kTickStageCount; ++i) {
    const auto stage = static_cast<engine::TickStage>(i);
    write_summary(json, engine::to_string(stage), statistics.stage_work_units(stage));
  }
  json.end_object();
}

}  // namespace sae::tools
