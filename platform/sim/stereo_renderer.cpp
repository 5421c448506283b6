// The simulated stereo camera's images: the world's wall and furniture heights, the texture class
// of each wall face, a ray cast per image column, and each eye's image with noise and
// auto-exposure. Just over 600 lines: one renderer, whose parts all work on its reserved layers.
#include "platform/sim/stereo_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>

#include "platform/sim/world_ray.hpp"

namespace sae::sim {

namespace {

constexpr std::uint8_t kNotFurniture = 255;
constexpr std::size_t kNoiseTableSize = 16384;  // 14-bit indices, four per 64-bit draw
constexpr double kFloorAlbedo = 0.32;
constexpr double kCeilingAlbedo = 0.78;

TextureClass class_of_room(const std::string& kind, bool& known) {
  known = true;
  if (kind == "living_room") return TextureClass::rich;
  if (kind == "kitchen" || kind == "bedroom") return TextureClass::medium;
  if (kind == "hallway" || kind == "bathroom") return TextureClass::bare;
  known = false;
  return TextureClass::bare;
}

}  // namespace

Status StereoRendererOptions::validate() const {
  ValidationReport report("StereoRenderer");
  report.require_range("camera_height_m", camera_height_m, 0.01, 2.0, "m");
  report.require_range("wall_height_m", wall_height_m, 0.1, 10.0, "m");
  report.require(camera_height_m < wall_height_m, "camera_height_m must be below wall_height_m");
  report.require_range("furniture_min_height_m", furniture_min_height_m, 0.01, 10.0, "m");
  report.require_range("furniture_max_height_m", furniture_max_height_m, 0.01, 10.0, "m");
  report.require(
      furniture_min_height_m <= furniture_max_height_m && furniture_max_height_m <= wall_height_m,
      "need furniture_min_height_m <= furniture_max_height_m <= wall_height_m");
  // Tops of furniture are not drawn: the camera must look at them from below.
  report.require(camera_height_m < furniture_min_height_m,
                 "camera_height_m must be below furniture_min_height_m (tops are not drawn)");
  report.require_range("opening_size_m", opening_size_m, 0.0, 5.0, "m");
  report.require_positive("furniture_max_extent_m", furniture_max_extent_m, "m");
  report.require_positive("furniture_max_area_m2", furniture_max_area_m2, "m^2");
  report.require_range("max_wall_thickness_m", max_wall_thickness_m, 0.0, 2.0, "m");
  report.require_range("max_range_m", max_range_m, 0.1, 1000.0, "m");
  report.require(rays_per_column >= 1 && rays_per_column <= 16,
                 "rays_per_column must be in [1, 16]");
  report.require(max_layers_per_ray >= 1 && max_layers_per_ray <= 64,
                 "max_layers_per_ray must be in [1, 64]");
  report.require_range("noise_sigma_dn", noise_sigma_dn, 0.0, 100.0, "grey levels");
  report.require_positive("attenuation_length_m", attenuation_length_m, "m");
  report.require_range("fog_albedo", fog_albedo, 0.0, 1.0, "");
  report.require_range("seeded_rich_probability", seeded_rich_probability, 0.0, 1.0, "");
  report.require_range("seeded_medium_probability", seeded_medium_probability, 0.0, 1.0, "");
  report.require(seeded_rich_probability + seeded_medium_probability <= 1.0,
                 "seeded_rich_probability + seeded_medium_probability must be <= 1");
  report.require_positive("face_segment_m", face_segment_m, "m");
  report.require_range("furniture_rich_probability", furniture_rich_probability, 0.0, 1.0, "");
  report.require_range("texture_period_x_m", texture_period_x_m, 0.0, 1e6, "m");
  return report.status();
}

std::size_t StereoRenderer::bytes_required(const World& world, const hal::StereoCameraInfo& camera,
                                           const StereoRendererOptions& options) {
  const std::size_t cells = static_cast<std::size_t>(std::max(0, world.width)) *
                            static_cast<std::size_t>(std::max(0, world.height));
  const std::size_t pixels = static_cast<std::size_t>(std::max(0, camera.intrinsics.width_px)) *
                             static_cast<std::size_t>(std::max(0, camera.intrinsics.height_px));
  return cells * (sizeof(std::uint8_t) + sizeof(float) + sizeof(std::uint8_t)) +
         kNoiseTableSize * sizeof(float) + pixels * sizeof(float) +
         static_cast<std::size_t>(std::max(0, camera.intrinsics.height_px)) * sizeof(float) +
         static_cast<std::size_t>(std::max(1, options.max_layers_per_ray)) * sizeof(Layer) +
         world.rooms.size() * sizeof(RoomClass);
}

std::uint64_t world_appearance_seed(const World& world) {
  std::uint64_t h = hash_combine(static_cast<std::uint64_t>(world.width),
                                 static_cast<std::uint64_t>(world.height));
  for (std::size_t i = 0; i < world.occupied.size(); i += 64) {
    std::uint64_t word = 0;
    for (std::size_t b = 0; b < 64 && i + b < world.occupied.size(); ++b)
      word |= static_cast<std::uint64_t>(world.occupied[i + b] != 0) << b;
    h = hash_combine(h, word);
  }
  return h;
}

Status StereoRenderer::init(const World& world, const hal::StereoCameraInfo& camera,
                            const StereoRendererOptions& options, std::uint64_t seed) {
  initialised_ = false;
  if (Status s = options.validate(); !s) return s;
  const hal::CameraIntrinsics& k = camera.intrinsics;
  if (k.width_px < 1 || k.height_px < 1 || k.width_px > 8192 || k.height_px > 8192)
    return Status::error("StereoRenderer: camera size must be in [1, 8192] px");
  if (!(k.fx_px > 0.0) || !(k.fy_px > 0.0) || !std::isfinite(k.fx_px) || !std::isfinite(k.fy_px) ||
      !std::isfinite(k.cx_px) || !std::isfinite(k.cy_px))
    return Status::error("StereoRenderer: camera focal lengths must be finite and > 0 px");
  if (!(camera.baseline_m > 0.0) || !std::isfinite(camera.baseline_m))
    return Status::error("StereoRenderer: baseline_m must be finite and > 0");
  if (world.width < 1 || world.height < 1 || !(world.resolution_m > 0.0) ||
      world.occupied.size() !=
          static_cast<std::size_t>(world.width) * static_cast<std::size_t>(world.height))
    return Status::error("StereoRenderer: world raster is empty or its size does not match");
  options_ = options;
  camera_ = camera;
  // Appearance (furniture heights and classes, texture classes and patterns) belongs to the world,
  // so every run in the same home sees the same walls; only the sensor noise follows the run seed.
  seed_ = options.appearance_seed != 0 ? options.appearance_seed : world_appearance_seed(world);
  world_ = World{};
  world_.name = world.name;
  world_.resolution_m = world.resolution_m;
  world_.width = world.width;
  world_.height = world.height;
  world_.origin = world.origin;
  world_.occupied = world.occupied;
  world_.start = world.start;
  world_.rooms = world.rooms;

  room_classes_.clear();
  for (const RoomRegion& room : world.rooms) {
    bool known = false;
    const TextureClass c = class_of_room(room.kind, known);
    if (known) room_classes_.push_back({room.min, room.max, c});
  }
  derive_heights(seed_);

  Random table_random(derive_seed(seed, 2));
  noise_table_.assign(kNoiseTableSize, 0.0f);
  for (float& v : noise_table_) v = static_cast<float>(table_random.normal());
  noise_random_.reseed(derive_seed(seed, 3));

  // Floor and ceiling: smooth shades that fade with their distance along the optical axis.
  floor_albedo_.assign(static_cast<std::size_t>(k.height_px), 0.0f);
  const double fog = options_.fog_albedo;
  for (int v = 0; v < k.height_px; ++v) {
    const double dv = static_cast<double>(v) - k.cy_px;
    double albedo = fog;
    if (dv > 1e-9) {
      const double z = options_.camera_height_m * k.fy_px / dv;
      albedo = fog + (kFloorAlbedo - fog) * std::exp(-z / options_.attenuation_length_m);
    } else if (dv < -1e-9) {
      const double z = (options_.wall_height_m - options_.camera_height_m) * k.fy_px / -dv;
      albedo = fog + (kCeilingAlbedo - fog) * std::exp(-z / options_.attenuation_length_m);
    }
    floor_albedo_[static_cast<std::size_t>(v)] = static_cast<float>(albedo);
  }
  accumulator_.assign(k.pixel_count(), 0.0f);
  layers_.assign(static_cast<std::size_t>(options_.max_layers_per_ray), Layer{});
  sequence_ = 0;
  initialised_ = true;
  return Status::ok();
}

void StereoRenderer::derive_heights(std::uint64_t seed) {
  const int w = world_.width, h = world_.height;
  const std::size_t cells = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  const double res = world_.resolution_m;
  height_m_.assign(cells, 0.0f);
  furniture_class_.assign(cells, kNotFurniture);
  for (std::size_t i = 0; i < cells; ++i)
    if (world_.occupied[i] != 0) height_m_[i] = static_cast<float>(options_.wall_height_m);

  // Candidate furniture cells: a square opening keeps obstacles at least opening_size_m thick
  // (cells beyond the raster count as obstacles). In generated homes the rooms are interior
  // rectangles, so only thick obstacles inside one are candidates (that separates furniture from
  // the outer walls and margin it may touch).
  std::vector<std::uint8_t> candidate(cells, 0);
  {
    const int radius = std::max(
        0, static_cast<int>(std::floor((options_.opening_size_m / res - 1.0) * 0.5 + 1e-9)));
    const int pw = w + 2 * radius + 1, ph = h + 2 * radius + 1;
    std::vector<std::uint32_t> integral(static_cast<std::size_t>(pw) * static_cast<std::size_t>(ph),
                                        0);
    const auto occupied_padded = [&](int column, int row) {
      return world_.occupied_cell(column, row) ? 1u : 0u;
    };
    // integral(x, y) = obstacles in padded cells [0, x) x [0, y), padded cell (x, y) = raster
    // cell (x - radius, y - radius).
    const auto at = [&](int x, int y) -> std::uint32_t& {
      return integral[static_cast<std::size_t>(y) * static_cast<std::size_t>(pw) +
                      static_cast<std::size_t>(x)];
    };
    for (int y = 1; y < ph; ++y)
      for (int x = 1; x < pw; ++x)
        at(x, y) = at(x - 1, y) + at(x, y - 1) - at(x - 1, y - 1) +
                   occupied_padded(x - 1 - radius, y - 1 - radius);
    const std::uint32_t full = static_cast<std::uint32_t>((2 * radius + 1) * (2 * radius + 1));
    // Square around raster cell (c, r) = padded [c, c + 2r + 1) x [r, r + 2r + 1).
    std::vector<std::uint8_t> core(cells, 0);
    for (int row = 0; row < h; ++row)
      for (int column = 0; column < w; ++column) {
        const int x0 = column, y0 = row, x1 = column + 2 * radius + 1, y1 = row + 2 * radius + 1;
        const std::uint32_t count = at(x1, y1) - at(x0, y1) - at(x1, y0) + at(x0, y0);
        core[world_.index(column, row)] = count == full ? 1 : 0;
      }
    // Dilate the core by the same square (brute force over the square: init only).
    for (int row = 0; row < h; ++row)
      for (int column = 0; column < w; ++column) {
        if (!core[world_.index(column, row)]) continue;
        for (int dy = -radius; dy <= radius; ++dy)
          for (int dx = -radius; dx <= radius; ++dx)
            if (world_.in_bounds(column + dx, row + dy))
              candidate[world_.index(column + dx, row + dy)] = 1;
      }
    if (!world_.rooms.empty())
      for (int row = 0; row < h; ++row)
        for (int column = 0; column < w; ++column) {
          const Point2 c = world_.center_of(column, row);
          bool inside = false;
          for (const RoomRegion& room : world_.rooms)
            inside |=
                c.x >= room.min.x && c.x < room.max.x && c.y >= room.min.y && c.y < room.max.y;
          if (!inside) candidate[world_.index(column, row)] = 0;
        }
  }

  // 4-connected blobs of candidates; small blobs away from the raster border are furniture.
  std::vector<std::int32_t> blob_of(cells, -1);
  std::vector<int> blob_bbox;  // per blob: min column, min row, max column, max row
  std::vector<std::size_t> queue;
  queue.reserve(cells);
  Random furniture_random(derive_seed(seed, 1));
  furniture_blobs_ = 0;
  std::int32_t blobs = 0;
  for (std::size_t start = 0; start < cells; ++start) {
    if (!candidate[start] || blob_of[start] >= 0) continue;
    queue.clear();
    queue.push_back(start);
    blob_of[start] = blobs;
    int min_c = w, min_r = h, max_c = -1, max_r = -1;
    for (std::size_t head = 0; head < queue.size(); ++head) {
      const std::size_t i = queue[head];
      const int column = static_cast<int>(i % static_cast<std::size_t>(w));
      const int row = static_cast<int>(i / static_cast<std::size_t>(w));
      min_c = std::min(min_c, column);
      max_c = std::max(max_c, column);
      min_r = std::min(min_r, row);
      max_r = std::max(max_r, row);
      const int nc[4] = {column + 1, column - 1, column, column};
      const int nr[4] = {row, row, row + 1, row - 1};
      for (int n = 0; n < 4; ++n) {
        if (!world_.in_bounds(nc[n], nr[n])) continue;
        const std::size_t j = world_.index(nc[n], nr[n]);
        if (candidate[j] && blob_of[j] < 0) {
          blob_of[j] = blobs;
          queue.push_back(j);
        }
      }
    }
    const bool touches_border = min_c == 0 || min_r == 0 || max_c == w - 1 || max_r == h - 1;
    const double extent_m = std::max(max_c - min_c + 1, max_r - min_r + 1) * res;
    const double area_m2 = static_cast<double>(queue.size()) * res * res;
    const bool furniture = !touches_border && extent_m <= options_.furniture_max_extent_m &&
                           area_m2 <= options_.furniture_max_area_m2;
    // Both draws are made for every blob so that one option does not shift the other's stream.
    const double height =
        furniture_random.uniform(options_.furniture_min_height_m, options_.furniture_max_height_m);
    const bool rich = furniture_random.bernoulli(options_.furniture_rich_probability);
    if (furniture) {
      ++furniture_blobs_;
      const std::uint8_t cls =
          static_cast<std::uint8_t>(rich ? TextureClass::rich : TextureClass::medium);
      for (const std::size_t i : queue) {
        height_m_[i] = static_cast<float>(height);
        furniture_class_[i] = cls;
      }
    }
    blob_bbox.push_back(min_c);
    blob_bbox.push_back(min_r);
    blob_bbox.push_back(max_c);
    blob_bbox.push_back(max_r);
    ++blobs;
  }
  mark_walls_behind_furniture(blob_of, blob_bbox);
}

// The opening merges a thin wall with the furniture flush against it. A furniture cell is put back
// to wall height when free space lies within max_wall_thickness_m of it on one side (it is the
// back layer of the blob) and its row or column runs through obstacles out of the blob's bounding
// box into a wall cell (the wall continues beyond the furniture). Without this the camera would
// look over the furniture through the wall into the next room.
void StereoRenderer::mark_walls_behind_furniture(const std::vector<std::int32_t>& blob_of,
                                                 const std::vector<int>& blob_bbox) {
  const int w = world_.width, h = world_.height;
  const int thickness =
      static_cast<int>(std::ceil(options_.max_wall_thickness_m / world_.resolution_m));
  const int dc[4] = {1, -1, 0, 0};
  const int dr[4] = {0, 0, 1, -1};
  std::vector<std::size_t> to_wall;
  for (int row = 0; row < h; ++row)
    for (int column = 0; column < w; ++column) {
      const std::size_t i = world_.index(column, row);
      const std::int32_t blob = blob_of[i];
      if (blob < 0 || furniture_class_[i] == kNotFurniture) continue;
      const int* box = &blob_bbox[static_cast<std::size_t>(blob) * 4];
      // Free space within `thickness` + 1 steps along d, through obstacles only.
      const auto thin_towards = [&](int c0, int r0, int d) {
        for (int s = 1; s <= thickness + 1; ++s)
          if (!world_.occupied_cell(c0 + dc[d] * s, r0 + dr[d] * s)) return true;
        return false;
      };
      bool back_layer = false;
      for (int d = 0; d < 4 && !back_layer; ++d) {
        if (!thin_towards(column, row, d)) continue;
        // Walk perpendicular to d out of the blob's box; the wall must go on there for at least
        // kContinuation cells that are thin towards d too (a perpendicular wall at a corner of
        // the furniture is thinner than that along the walk).
        constexpr int kContinuation = 3;
        for (int p = 0; p < 2 && !back_layer; ++p) {
          const int pc = dr[d] != 0 ? (p == 0 ? 1 : -1) : 0;
          const int pr = dc[d] != 0 ? (p == 0 ? 1 : -1) : 0;
          int c = column, r = row;
          int continued = 0;
          while (true) {
            c += pc;
            r += pr;
            if (!world_.in_bounds(c, r) || !world_.occupied_cell(c, r)) break;
            const bool outside = c < box[0] || r < box[1] || c > box[2] || r > box[3];
            if (!outside) continue;
            if (furniture_class_[world_.index(c, r)] != kNotFurniture || !thin_towards(c, r, d))
              break;
            if (++continued >= kContinuation) {
              back_layer = true;
              break;
            }
          }
        }
      }
      if (back_layer) to_wall.push_back(i);
    }
  for (const std::size_t i : to_wall) {
    height_m_[i] = static_cast<float>(options_.wall_height_m);
    furniture_class_[i] = kNotFurniture;
  }
}

double StereoRenderer::cell_height_m(int column, int row) const {
  if (!world_.in_bounds(column, row)) return options_.wall_height_m;
  return height_m_[world_.index(column, row)];
}

bool StereoRenderer::is_furniture(int column, int row) const {
  return world_.in_bounds(column, row) &&
         furniture_class_[world_.index(column, row)] != kNotFurniture;
}

namespace {
// The class of every face, walls and furniture alike, under an all_* assignment; none under
// automatic and seeded.
std::optional<TextureClass> assigned_to_all(TextureAssignment assignment) {
  switch (assignment) {
    case TextureAssignment::all_rich:
      return TextureClass::rich;
    case TextureAssignment::all_medium:
      return TextureClass::medium;
    case TextureAssignment::all_bare:
      return TextureClass::bare;
    case TextureAssignment::automatic:
    case TextureAssignment::seeded:
      break;
  }
  return std::nullopt;
}
}  // namespace

TextureClass StereoRenderer::wall_class(const Point2& front, std::uint64_t face_key,
                                        double along_m) const {
  if (const std::optional<TextureClass> all = assigned_to_all(options_.texture_assignment))
    return *all;
  if (options_.texture_assignment == TextureAssignment::automatic)
    for (const RoomClass& room : room_classes_)
      if (front.x >= room.min.x && front.x < room.max.x && front.y >= room.min.y &&
          front.y < room.max.y)
        return room.texture_class;
  const std::int64_t segment =
      static_cast<std::int64_t>(std::floor(along_m / options_.face_segment_m));
  const double u =
      hash_unit(hash_combine(hash_combine(face_key, static_cast<std::uint64_t>(segment)), seed_));
  if (u < options_.seeded_rich_probability) return TextureClass::rich;
  if (u < options_.seeded_rich_probability + options_.seeded_medium_probability)
    return TextureClass::medium;
  return TextureClass::bare;
}

int StereoRenderer::cast(const Point2& from, double dir_x, double dir_y, Layer* layers) const {
  // The direction's component along the optical axis is 1, so the ray parameter times the
  // resolution is the depth z of the hit.
  const double res = world_.resolution_m;
  WorldRay ray(world_, from, dir_x, dir_y);
  if (world_.occupied_cell(ray.column(), ray.row())) return 0;
  const int step_x = ray.step_x(), step_y = ray.step_y();
  const double max_t = options_.max_range_m / res;
  const double period = options_.texture_period_x_m;
  const auto wrap_x = [&](double x) {
    return period > 0.0 ? x - period * std::floor(x / period) : x;
  };
  int count = 0;
  float top_m = 0.0f;
  while (count < options_.max_layers_per_ray) {
    const double t = ray.step();
    if (t > max_t) break;
    const int column = ray.column(), row = ray.row();
    const bool inside = world_.in_bounds(column, row);
    const std::size_t cell = inside ? world_.index(column, row) : 0;
    const float height = inside ? height_m_[cell] : static_cast<float>(options_.wall_height_m);
    if (height <= top_m) continue;
    Layer& layer = layers[count++];
    const double depth = t * res;
    const double hit_x = from.x + dir_x * depth, hit_y = from.y + dir_y * depth;
    std::uint64_t key = 0;
    Point2 front;
    if (ray.crossed_x()) {
      const double line_x = world_.origin.x + res * (step_x > 0 ? column : column + 1);
      key = hash_combine(hash_combine(1, static_cast<std::uint64_t>(step_x > 0 ? 1 : 2)),
                         static_cast<std::uint64_t>(std::llround(wrap_x(line_x) / res)));
      layer.along_m = static_cast<float>(hit_y);
      layer.shade = 1.0f;
      front = {line_x - step_x * 0.25 * res, hit_y};
    } else {
      const double line_y = world_.origin.y + res * (step_y > 0 ? row : row + 1);
      key = hash_combine(hash_combine(2, static_cast<std::uint64_t>(step_y > 0 ? 1 : 2)),
                         static_cast<std::uint64_t>(std::llround(line_y / res)));
      layer.along_m = static_cast<float>(wrap_x(hit_x));
      layer.shade = 0.82f;
      front = {hit_x, line_y - step_y * 0.25 * res};
    }
    layer.depth_m = static_cast<float>(depth);
    layer.height_m = height;
    const std::uint8_t furniture = inside ? furniture_class_[cell] : kNotFurniture;
    if (furniture != kNotFurniture) {
      key = hash_combine(key, 99);
      layer.texture_class = assigned_to_all(options_.texture_assignment)
                                .value_or(static_cast<TextureClass>(furniture));
    } else {
      layer.texture_class = wall_class(front, key, layer.along_m);
    }
    layer.face_key = hash_combine(key, seed_);
    top_m = height;
    if (height >= static_cast<float>(options_.wall_height_m)) break;
  }
  return count;
}

void StereoRenderer::render_image(const Pose2& camera_pose, float* accumulator) const {
  const hal::CameraIntrinsics& k = camera_.intrinsics;
  const int width = k.width_px, height = k.height_px;
  const int rays = options_.rays_per_column;
  const float weight = 1.0f / static_cast<float>(rays);
  const double c = std::cos(camera_pose.yaw), s = std::sin(camera_pose.yaw);
  const double fog = options_.fog_albedo;
  const double cam_h = options_.camera_height_m;
  std::fill(accumulator, accumulator + static_cast<std::size_t>(width) * height, 0.0f);
  Layer* layers = layers_.data();
  for (int column = 0; column < width; ++column) {
    for (int ray = 0; ray < rays; ++ray) {
      const double u = column - 0.5 + (ray + 0.5) / rays;
      const double left = -(u - k.cx_px) / k.fx_px;  // camera y (left) per metre of depth
      const double dir_x = c - s * left, dir_y = s + c * left;
      const int count = cast(camera_pose.position(), dir_x, dir_y, layers);
      // Painter's order: background, then faces from far to near.
      int covered_top = height, covered_bottom = -1;  // rows already painted by nearer faces
      // Walk near to far and paint only rows no nearer face covers: nearer faces are lower, so
      // the covered rows form one interval that grows upwards.
      for (int i = 0; i < count; ++i) {
        const Layer& layer = layers[i];
        const double z = layer.depth_m;
        if (z <= 1e-6) continue;
        const double top_f = k.cy_px - (layer.height_m - cam_h) * k.fy_px / z;
        const double bottom_f = k.cy_px + cam_h * k.fy_px / z;
        int top = static_cast<int>(std::ceil(top_f));
        int bottom = static_cast<int>(std::floor(bottom_f));
        top = std::max(top, 0);
        bottom = std::min(bottom, height - 1);
        if (covered_bottom >= covered_top) bottom = std::min(bottom, covered_top - 1);
        const double contrast = std::exp(-z / options_.attenuation_length_m);
        TextureSampler sampler(layer.texture_class, layer.face_key, layer.along_m);
        for (int v = top; v <= bottom; ++v) {
          const double h = cam_h + (k.cy_px - v) * z / k.fy_px;
          const double albedo = sampler.albedo(h) * layer.shade;
          const double value = fog + (albedo - fog) * contrast;
          accumulator[static_cast<std::size_t>(v) * width + column] +=
              weight * static_cast<float>(value);
        }
        if (top <= bottom) {
          if (covered_bottom < covered_top) covered_bottom = bottom;
          covered_top = std::min(covered_top, top);
        }
        (void)covered_bottom;
      }
      // Background rows: below the lowest face bottom (floor) and above the highest face top.
      const int first_bottom = count > 0 && covered_bottom >= covered_top ? covered_bottom : -1;
      for (int v = 0; v < height; ++v) {
        const bool face = first_bottom >= 0 && v >= covered_top && v <= first_bottom;
        if (!face)
          accumulator[static_cast<std::size_t>(v) * width + column] +=
              weight * floor_albedo_[static_cast<std::size_t>(v)];
      }
    }
  }
}

RenderResult StereoRenderer::render(const Pose2& left_camera_pose, double exposure,
                                    hal::StereoFrame& frame) {
  if (!initialised_) return RenderResult::not_initialised;
  const hal::CameraIntrinsics& k = camera_.intrinsics;
  const std::size_t pixels = k.pixel_count();
  if (frame.width_px != k.width_px || frame.height_px != k.height_px ||
      frame.left.size() != pixels || frame.right.size() != pixels)
    return RenderResult::wrong_frame_size;
  if (!(exposure > 0.0) || !std::isfinite(exposure)) exposure = 1.0;
  const double c = std::cos(left_camera_pose.yaw), s = std::sin(left_camera_pose.yaw);
  const Pose2 right_pose{left_camera_pose.x + s * camera_.baseline_m,
                         left_camera_pose.y - c * camera_.baseline_m, left_camera_pose.yaw};
  const float gain = static_cast<float>(255.0 * exposure);
  const float sigma = static_cast<float>(options_.noise_sigma_dn);
  for (int eye = 0; eye < 2; ++eye) {
    render_image(eye == 0 ? left_camera_pose : right_pose, accumulator_.data());
    std::uint8_t* out = eye == 0 ? frame.left.data() : frame.right.data();
    std::uint64_t bits = 0;
    for (std::size_t i = 0; i < pixels; ++i) {
      if ((i & 3) == 0) bits = noise_random_.next_u64();
      const float noise = noise_table_[static_cast<std::size_t>(bits & (kNoiseTableSize - 1))];
      bits >>= 16;
      const float value = accumulator_[i] * gain + sigma * noise;
      out[i] = static_cast<std::uint8_t>(std::lround(std::min(255.0f, std::max(0.0f, value))));
    }
  }
  frame.exposure = exposure;
  frame.sequence = sequence_++;
  if (!options_.pgm_directory.empty()) (void)write_frames(frame);
  return RenderResult::rendered;
}

RenderResult StereoRenderer::render_noiseless(const Pose2& camera_pose, std::uint8_t* image) {
  if (!initialised_) return RenderResult::not_initialised;
  render_image(camera_pose, accumulator_.data());
  const std::size_t pixels = camera_.intrinsics.pixel_count();
  for (std::size_t i = 0; i < pixels; ++i)
    image[i] = static_cast<std::uint8_t>(
        std::lround(std::min(255.0f, std::max(0.0f, accumulator_[i] * 255.0f))));
  return RenderResult::rendered;
}

bool StereoRenderer::first_face(const Pose2& camera_pose, double column_px, double& depth_m,
                                double& height_m, TextureClass& texture_class) const {
  if (!initialised_) return false;
  const hal::CameraIntrinsics& k = camera_.intrinsics;
  const double c = std::cos(camera_pose.yaw), s = std::sin(camera_pose.yaw);
  const double left = -(column_px - k.cx_px) / k.fx_px;
  const int count = cast(camera_pose.position(), c - s * left, s + c * left, layers_.data());
  if (count == 0) return false;
  depth_m = layers_[0].depth_m;
  height_m = layers_[0].height_m;
  texture_class = layers_[0].texture_class;
  return true;
}

Status StereoRenderer::write_frames(const hal::StereoFrame& frame) const {
  char path[1024];
  for (int eye = 0; eye < 2; ++eye) {
    std::snprintf(path, sizeof path, "%s/%s_%06u.pgm", options_.pgm_directory.c_str(),
                  eye == 0 ? "left" : "right", static_cast<unsigned>(frame.sequence));
    Status s = write_pgm(path, frame.width_px, frame.height_px,
                         eye == 0 ? frame.left.data() : frame.right.data());
    if (!s) return s;
  }
  return Status::ok();
}

Status write_pgm(const char* path, int width_px, int height_px, const std::uint8_t* pixels) {
  if (width_px < 1 || height_px < 1 || pixels == nullptr)
    return Status::error(std::string("write_pgm: ") + path + ": empty image");
  std::FILE* file = std::fopen(path, "wb");
  if (!file) return Status::error(std::string("write_pgm: cannot open ") + path + " for writing");
  std::fprintf(file, "P5\n%d %d\n255\n", width_px, height_px);
  const std::size_t bytes =
      static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px);
  const bool written = std::fwrite(pixels, 1, bytes, file) == bytes;
  const bool closed = std::fclose(file) == 0;
  if (!written || !closed) return Status::error(std::string("write_pgm: cannot write ") + path);
  return Status::ok();
}

}  // namespace sae::sim
