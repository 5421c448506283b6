#include "tools/common/outputs.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <opencv2/imgproc.hpp>

#include "tools/common/png.hpp"

namespace sae::tools {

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
  // The engine is still resident here: the panels' copies would add to the run's peak memory.
  left.image.release();
  right.image.release();
  cv::line(both, {kPanelPixels, 0}, {kPanelPixels, kPanelPixels - 1}, cv::Scalar(60, 60, 60), 2);
  cv::putText(both, "believed map + trajectory", {10, 24}, cv::FONT_HERSHEY_SIMPLEX, 0.7,
              cv::Scalar(40, 40, 40), 2);
  cv::putText(both, "ground truth + true trajectory (map frame)", {kPanelPixels + 10, 24},
              cv::FONT_HERSHEY_SIMPLEX, 0.7, cv::Scalar(40, 40, 40), 2);
  cv::cvtColor(both, both, cv::COLOR_BGR2RGB);
  return write_png_rgb(path, both.data, both.cols, both.rows);
}

}  // namespace sae::tools
