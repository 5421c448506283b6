// The HouseExpo world loader: a JSON floor plan (its "verts" polygon, optional "id", "room_num"
// and "bbox") rasterised by an even-odd scanline fill. The JSON is read by the project's one
// reader (platform/files/json_reader.hpp); errors name the file, line and column of the value.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "hal/support/input_file.hpp"
#include "platform/files/json_reader.hpp"
#include "platform/sim/world.hpp"
#include "platform/sim/world_loader_support.hpp"

namespace sae::sim {
namespace {

using files::JsonValue;
using loader_detail::choose_start_by_clearance;
using loader_detail::kMaxTextBytes;

std::string where(const std::string& source, const JsonValue& v) {
  return source + ":" + std::to_string(v.line()) + ":" + std::to_string(v.column());
}

}  // namespace

Status parse_houseexpo(const std::string& text, const std::string& source_name, double resolution_m,
                       World& out) {
  if (!(resolution_m >= 0.001 && resolution_m <= 1.0))
    return Status::error(source_name + ": resolution_m " + std::to_string(resolution_m) +
                         " outside [0.001, 1] m");
  JsonValue root;
  files::JsonReadOptions options;
  options.refuse_duplicate_keys = true;  // a repeated "verts" would hide which one was meant
  const Status status = files::parse_json(text, root, source_name, options);
  if (!status) return status;
  if (!root.is_object())
    return Status::error(where(source_name, root) + ": top level must be an object");
  const JsonValue* verts = root.find("verts");
  if (verts == nullptr) return Status::error(source_name + ": missing key \"verts\"");
  if (!verts->is_array())
    return Status::error(where(source_name, *verts) + ": \"verts\" must be an array");
  if (verts->items().size() < 3)
    return Status::error(where(source_name, *verts) + ": \"verts\" needs at least 3 vertices");
  std::vector<Point2> polygon;
  for (const auto& v : verts->items()) {
    if (!v.is_array() || v.items().size() != 2 || !v.items()[0].is_number() ||
        !v.items()[1].is_number())
      return Status::error(where(source_name, v) + ": vertex must be [x, y] numbers in metres");
    const double x = v.items()[0].as_number(), y = v.items()[1].as_number();
    if (std::abs(x) > 1000.0 || std::abs(y) > 1000.0)
      return Status::error(where(source_name, v) + ": vertex beyond 1000 m");
    polygon.push_back({x, y});
  }
  std::string id = "houseexpo";
  if (const JsonValue* id_value = root.find("id")) {
    if (!id_value->is_string())
      return Status::error(where(source_name, *id_value) + ": \"id\" must be a string");
    id = id_value->as_string();
  }
  if (const JsonValue* room_num = root.find("room_num")) {
    if (!room_num->is_number() || room_num->as_number() < 0)
      return Status::error(where(source_name, *room_num) + ": \"room_num\" must be a number >= 0");
  }
  if (const JsonValue* bbox = root.find("bbox")) {
    const JsonValue* lo = bbox->find("min");  // nullptr when bbox is not an object
    const JsonValue* hi = bbox->find("max");
    const auto is_pair = [](const JsonValue* p) {
      return p != nullptr && p->is_array() && p->items().size() == 2 && p->items()[0].is_number() &&
             p->items()[1].is_number();
    };
    if (!is_pair(lo) || !is_pair(hi))
      return Status::error(where(source_name, *bbox) +
                           ": \"bbox\" must be {\"min\": [x, y], \"max\": [x, y]}");
  }

  double min_x = polygon[0].x, max_x = min_x, min_y = polygon[0].y, max_y = min_y;
  for (const auto& p : polygon) {
    min_x = std::min(min_x, p.x);
    max_x = std::max(max_x, p.x);
    min_y = std::min(min_y, p.y);
    max_y = std::max(max_y, p.y);
  }
  if (max_x - min_x < 4 * resolution_m || max_y - min_y < 4 * resolution_m)
    return Status::error(where(source_name, *verts) +
                         ": polygon is degenerate (smaller than 4 cells)");
  const double margin = 0.5;
  const double cells = std::ceil((max_x - min_x + 2 * margin) / resolution_m) *
                       std::ceil((max_y - min_y + 2 * margin) / resolution_m);
  if (cells > static_cast<double>(kMaxWorldCells))
    return Status::error(where(source_name, *verts) + ": the floor plan spans " +
                         std::to_string(max_x - min_x) + " m x " + std::to_string(max_y - min_y) +
                         " m, " + std::to_string(static_cast<std::uint64_t>(cells)) + " cells at " +
                         std::to_string(resolution_m) + " m: more than the " +
                         std::to_string(kMaxWorldCells) + " cells a world may have");
  World world;
  world.name = id;
  world.resolution_m = resolution_m;
  world.origin = {min_x - margin, min_y - margin};
  world.width = static_cast<int>(std::ceil((max_x - min_x + 2 * margin) / resolution_m));
  world.height = static_cast<int>(std::ceil((max_y - min_y + 2 * margin) / resolution_m));
  world.occupied.assign(static_cast<std::size_t>(world.width) * world.height, 1);
  // Even-odd scanline fill at cell centres.
  std::vector<double> crossings;
  for (int row = 0; row < world.height; ++row) {
    const double y = world.origin.y + (row + 0.5) * resolution_m;
    crossings.clear();
    for (std::size_t i = 0; i < polygon.size(); ++i) {
      const Point2& a = polygon[i];
      const Point2& b = polygon[(i + 1) % polygon.size()];
      if ((a.y <= y && b.y > y) || (b.y <= y && a.y > y))
        crossings.push_back(a.x + (y - a.y) * (b.x - a.x) / (b.y - a.y));
    }
    std::sort(crossings.begin(), crossings.end());
    for (std::size_t i = 0; i + 1 < crossings.size(); i += 2) {
      const int c0 =
          static_cast<int>(std::ceil((crossings[i] - world.origin.x) / resolution_m - 0.5));
      const int c1 =
          static_cast<int>(std::floor((crossings[i + 1] - world.origin.x) / resolution_m - 0.5));
      for (int column = std::max(0, c0); column <= std::min(world.width - 1, c1); ++column)
        world.occupied[world.index(column, row)] = 0;
    }
  }
  world.compute_clearance();
  if (!choose_start_by_clearance(world))
    return Status::error(source_name + ": floor plan has no free cell at " +
                         std::to_string(resolution_m) + " m");
  out = std::move(world);
  return Status::ok();
}

Status load_houseexpo(const std::string& json_path, double resolution_m, World& out) {
  std::string text;
  const Status read = read_input_file(json_path, kMaxTextBytes, text);
  if (!read) return read;
  return parse_houseexpo(text, json_path, resolution_m, out);
}

}  // namespace sae::sim
