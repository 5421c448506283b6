// Stereo renderer: geometry against hand-computed projections, stereo disparity against
// fx * B / Z, determinism, cell heights, and texture classes seen through ORB.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "algos/perception/feature_extractor.hpp"
#include "platform/sim/sim_backend.hpp"
#include "platform/sim/stereo_renderer.hpp"
#include "tests/support.hpp"
#include "tests/test_stereo_support.hpp"

using namespace sae;

namespace {

// The default camera in a 10 m x 10 m room (5 cm cells, 10 cm walls) whose walls all have
// `textures`, rendering with run seed `seed` into a frame of its size.
struct TexturedRoom {
  hal::StereoCameraInfo camera = test::default_camera();
  sim::World room = sim::make_rectangle_room(10.0, 10.0, 0.05, 0.1);
  sim::StereoRenderer renderer;
  hal::StereoFrame frame;
  TexturedRoom(sim::TextureAssignment textures, std::uint64_t seed) {
    sim::StereoRendererOptions options;
    options.texture_assignment = textures;
    REQUIRE(renderer.init(room, camera, options, seed));
    frame.allocate(camera.intrinsics);
  }
};

std::vector<std::uint8_t> noiseless(sim::StereoRenderer& renderer, const Pose2& pose) {
  std::vector<std::uint8_t> image(320 * 240);
  REQUIRE(renderer.render_noiseless(pose, image.data()) == sim::RenderResult::rendered);
  return image;
}

// Integer disparity of the 9 x 9 block at (u, v) by exhaustive SAD over [1, 40] px.
int block_disparity(const hal::StereoFrame& frame, int u, int v) {
  int best = -1;
  long best_cost = 1L << 60;
  for (int d = 1; d <= 40; ++d) {
    long cost = 0;
    for (int dy = -4; dy <= 4; ++dy)
      for (int dx = -4; dx <= 4; ++dx)
        cost += std::abs(int(frame.left[(v + dy) * 320 + u + dx]) -
                         int(frame.right[(v + dy) * 320 + u + dx - d]));
    if (cost < best_cost) {
      best_cost = cost;
      best = d;
    }
  }
  return best;
}

double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values.empty() ? 0.0 : values[values.size() / 2];
}

}  // namespace

TEST_CASE("a wall at a known distance spans the rows of its projection") {
  const hal::StereoCameraInfo camera = test::default_camera();
  sim::StereoRendererOptions options;
  options.rays_per_column = 1;
  options.texture_assignment = sim::TextureAssignment::all_rich;
  // A: the far wall's face at x = 10 m, 5 m in front of the camera. B: the same without a wall
  // within range (the far wall 25 m away, beyond max_range_m = 15 m).
  const sim::World room_a = sim::make_rectangle_room(10.0, 10.0, 0.05, 0.1);
  const sim::World room_b = sim::make_rectangle_room(30.0, 10.0, 0.05, 0.1);
  sim::StereoRenderer a, b;
  REQUIRE(a.init(room_a, camera, options, 1));
  REQUIRE(b.init(room_b, camera, options, 1));
  const Pose2 pose{5.0, 5.0, 0.0};
  const std::vector<std::uint8_t> image_a = noiseless(a, pose), image_b = noiseless(b, pose);

  const double z = 5.0, fy = camera.intrinsics.fy_px, cy = camera.intrinsics.cy_px;
  // Rows whose centre ray meets the wall between the floor and 2.4 m.
  const int expected_top = static_cast<int>(std::ceil(cy - (2.4 - 0.25) * fy / z));  // 22
  const int expected_bottom = static_cast<int>(std::floor(cy + 0.25 * fy / z));      // 130
  CHECK(expected_top == 22);
  CHECK(expected_bottom == 130);
  std::vector<double> tops, bottoms;
  for (int column = 110; column <= 210; column += 5) {
    int top = -1, bottom = -1;
    for (int v = 0; v < 240; ++v)
      if (image_a[v * 320 + column] != image_b[v * 320 + column]) {
        if (top < 0) top = v;
        bottom = v;
      }
    tops.push_back(top);
    bottoms.push_back(bottom);
  }
  CHECK(median(tops) == Approx(expected_top).margin(1.0));
  CHECK(median(bottoms) == expected_bottom);

  double depth = 0.0, height = 0.0;
  sim::TextureClass texture = sim::TextureClass::bare;
  REQUIRE(a.first_face(pose, camera.intrinsics.cx_px, depth, height, texture));
  CHECK(depth == Approx(5.0).margin(1e-9));
  CHECK(height == Approx(2.4));
  CHECK(texture == sim::TextureClass::rich);
  // 30 degrees off the axis the depth (not the range) is still 5 m.
  const double column_30 = camera.intrinsics.cx_px - camera.intrinsics.fx_px * std::tan(kPi / 6);
  REQUIRE(a.first_face(pose, column_30, depth, height, texture));
  CHECK(depth == Approx(5.0).margin(1e-9));
}

TEST_CASE("stereo disparity of a textured wall is fx * B / Z") {
  TexturedRoom view(sim::TextureAssignment::all_rich, 3);
  const hal::StereoCameraInfo& camera = view.camera;
  sim::StereoRenderer& renderer = view.renderer;
  hal::StereoFrame& frame = view.frame;
  for (const double z : {1.0, 2.0, 3.5}) {
    REQUIRE(renderer.render({10.0 - z, 5.0, 0.0}, 1.0, frame) == sim::RenderResult::rendered);
    const double expected = camera.intrinsics.fx_px * camera.baseline_m / z;
    std::vector<double> disparities;
    for (int v = 30; v <= 110; v += 10)
      for (int u = 60; u <= 300; u += 15) disparities.push_back(block_disparity(frame, u, v));
    INFO("z = " << z << " m, expected disparity " << expected << " px");
    CHECK(std::abs(median(disparities) - expected) <= 0.6);
  }
}

TEST_CASE("rendering is deterministic for a seed and allocation-free sized") {
  const hal::StereoCameraInfo camera = test::default_camera();
  const sim::World home = test::generated_home(2);
  sim::StereoRenderer a, b, c;
  REQUIRE(a.init(home, camera, {}, 11));
  REQUIRE(b.init(home, camera, {}, 11));
  REQUIRE(c.init(home, camera, {}, 12));
  hal::StereoFrame fa, fb, fc;
  fa.allocate(camera.intrinsics);
  fb.allocate(camera.intrinsics);
  fc.allocate(camera.intrinsics);
  for (int k = 0; k < 3; ++k) {
    Pose2 pose = home.start;
    pose.yaw = wrap_angle(pose.yaw + 2.0 * k);
    REQUIRE(a.render(pose, 1.0 + 0.1 * k, fa) == sim::RenderResult::rendered);
    REQUIRE(b.render(pose, 1.0 + 0.1 * k, fb) == sim::RenderResult::rendered);
    REQUIRE(c.render(pose, 1.0 + 0.1 * k, fc) == sim::RenderResult::rendered);
    CHECK(fa.left == fb.left);
    CHECK(fa.right == fb.right);
    CHECK(fa.sequence == static_cast<std::uint32_t>(k));
    CHECK(fa.exposure == Approx(1.0 + 0.1 * k));
    CHECK(fa.left != fc.left);  // another run seed: other sensor noise
  }
  hal::StereoFrame wrong;
  CHECK(a.render(home.start, 1.0, wrong) == sim::RenderResult::wrong_frame_size);
  sim::StereoRenderer uninitialised;
  CHECK(uninitialised.render(home.start, 1.0, fa) == sim::RenderResult::not_initialised);
  CHECK(sim::StereoRenderer::bytes_required(home, camera, {}) >
        static_cast<std::size_t>(home.width) * home.height * 6);
}

TEST_CASE("exposure scales the image and sensor noise is about the configured sigma") {
  TexturedRoom view(sim::TextureAssignment::all_bare, 5);
  sim::StereoRenderer& renderer = view.renderer;
  hal::StereoFrame& frame = view.frame;
  const Pose2 pose{7.0, 5.0, 0.0};
  const std::vector<std::uint8_t> clean = noiseless(renderer, pose);
  REQUIRE(renderer.render(pose, 1.0, frame) == sim::RenderResult::rendered);
  double sum2 = 0.0;
  for (std::size_t i = 0; i < clean.size(); ++i) {
    const double e = double(frame.left[i]) - double(clean[i]);
    sum2 += e * e;
  }
  // Noise sigma 2 grey levels plus rounding of both images (+1/12 each).
  CHECK(std::sqrt(sum2 / clean.size()) == Approx(std::sqrt(4.0 + 2.0 / 12.0)).epsilon(0.05));
  double mean_1 = 0.0, mean_half = 0.0;
  for (const std::uint8_t p : frame.left) mean_1 += p;
  REQUIRE(renderer.render(pose, 0.5, frame) == sim::RenderResult::rendered);
  for (const std::uint8_t p : frame.left) mean_half += p;
  CHECK(mean_half / mean_1 == Approx(0.5).epsilon(0.02));
}

TEST_CASE("cell heights: walls are full height, free-standing and flush furniture is low") {
  const hal::StereoCameraInfo camera = test::default_camera();
  // No rooms: heights come from the opening. An interior wall 0.1 m thick at x in [5, 5.1) from
  // y = 0 to 4 m, a box flush against its +x side, a free-standing table.
  sim::World room = sim::make_rectangle_room(10.0, 6.0, 0.05, 0.1);
  sim::fill_box(room, {5.0, 0.0}, {5.1, 4.0}, 1);
  sim::fill_box(room, {5.1, 1.5}, {5.7, 2.5}, 1);
  sim::fill_box(room, {2.0, 4.0}, {3.0, 4.6}, 1);
  room.start = {8.0, 2.0, kPi};
  sim::StereoRenderer renderer;
  REQUIRE(renderer.init(room, camera, {}, 1));
  int column = 0, row = 0;
  const auto cell = [&](double x, double y) { room.cell_of({x, y}, column, row); };
  cell(5.4, 2.0);  // the flush box
  CHECK(renderer.is_furniture(column, row));
  CHECK(renderer.cell_height_m(column, row) >= 0.45);
  CHECK(renderer.cell_height_m(column, row) <= 1.0);
  cell(5.12, 2.0);  // the box's back layer against the wall
  CHECK(renderer.is_furniture(column, row));
  cell(5.02, 2.0);  // the wall behind the box keeps wall height
  CHECK_FALSE(renderer.is_furniture(column, row));
  CHECK(renderer.cell_height_m(column, row) == Approx(2.4));
  cell(5.02, 3.5);  // the same wall away from the box
  CHECK(renderer.cell_height_m(column, row) == Approx(2.4));
  cell(2.5, 4.3);  // the table
  CHECK(renderer.is_furniture(column, row));
  cell(-0.05, 3.0);  // the outer wall
  CHECK(renderer.cell_height_m(column, row) == Approx(2.4));
  cell(7.0, 3.0);
  CHECK(renderer.cell_height_m(column, row) == 0.0);
  CHECK(renderer.furniture_blobs() == 2);

  // Looking at the box from x = 8: the first face is the box, 2.3 m away; above it the ray goes
  // on to the wall behind, so the rows above the box top are wall, not ceiling.
  double depth = 0.0, height = 0.0;
  sim::TextureClass texture = sim::TextureClass::bare;
  REQUIRE(renderer.first_face(room.start, camera.intrinsics.cx_px, depth, height, texture));
  CHECK(depth == Approx(2.3).margin(1e-9));
  CHECK(height < 1.0);
  sim::World open_room = sim::make_rectangle_room(10.0, 6.0, 0.05, 0.1);
  sim::fill_box(open_room, {5.1, 1.5}, {5.7, 2.5}, 1);  // the same box without the wall
  sim::StereoRenderer open_renderer;
  REQUIRE(open_renderer.init(open_room, camera, {}, 1));
  const std::vector<std::uint8_t> with_wall = noiseless(renderer, room.start);
  const std::vector<std::uint8_t> without_wall = noiseless(open_renderer, room.start);
  // Row 40 at the centre: ceiling beyond 2.4 m without the wall (the far wall at 8 m spans rows
  // >= 59), the interior wall 2.9 m away with it.
  int differing = 0;
  for (int u = 150; u <= 170; ++u)
    differing += with_wall[40 * 320 + u] != without_wall[40 * 320 + u];
  CHECK(differing >= 15);
}

TEST_CASE("generated homes: furniture from rooms, wall classes from room kinds") {
  const hal::StereoCameraInfo camera = test::default_camera();
  const sim::World home = test::generated_home(1);
  sim::StereoRenderer renderer;
  REQUIRE(renderer.init(home, camera, {}, 1));
  CHECK(renderer.furniture_blobs() >= 5);
  std::size_t furniture_cells = 0, low = 0;
  for (int row = 0; row < home.height; ++row)
    for (int column = 0; column < home.width; ++column)
      if (renderer.is_furniture(column, row)) {
        ++furniture_cells;
        const double h = renderer.cell_height_m(column, row);
        low += h >= 0.45 && h <= 1.0;
        // Furniture lies inside a room rectangle.
        const Point2 c = home.center_of(column, row);
        bool inside = false;
        for (const sim::RoomRegion& r : home.rooms)
          inside |= c.x >= r.min.x && c.x < r.max.x && c.y >= r.min.y && c.y < r.max.y;
        CHECK(inside);
      }
  CHECK(furniture_cells > 100);
  CHECK(low == furniture_cells);
  // Hallway walls are bare, living-room walls rich: cast from a room's centre towards +x.
  for (const sim::RoomRegion& r : home.rooms) {
    if (r.kind != "hallway" && r.kind != "living_room") continue;
    const Pose2 pose{0.5 * (r.min.x + r.max.x), 0.5 * (r.min.y + r.max.y), 0.0};
    int hits = 0, expected = 0;
    for (double column = 10; column < 320; column += 20) {
      double depth = 0.0, height = 0.0;
      sim::TextureClass texture = sim::TextureClass::medium;
      if (!renderer.first_face(pose, column, depth, height, texture) || height < 2.0) continue;
      ++hits;
      expected +=
          texture == (r.kind == "hallway" ? sim::TextureClass::bare : sim::TextureClass::rich);
    }
    INFO(r.kind);
    CHECK(hits > 0);
    CHECK(expected == hits);
  }
}

TEST_CASE("texture classes give very different ORB counts") {
  const hal::StereoCameraInfo camera = test::default_camera();
  const sim::World room = sim::make_rectangle_room(10.0, 10.0, 0.05, 0.1);
  algos::FeatureExtractor extractor;
  REQUIRE(extractor.configure({}, 320, 240));
  algos::KeyframeFeatures features;
  features.reserve(500);
  const sim::TextureAssignment classes[3] = {sim::TextureAssignment::all_rich,
                                             sim::TextureAssignment::all_medium,
                                             sim::TextureAssignment::all_bare};
  double mean_score[3] = {};
  for (int c = 0; c < 3; ++c) {
    sim::StereoRendererOptions options;
    options.texture_assignment = classes[c];
    sim::StereoRenderer renderer;
    REQUIRE(renderer.init(room, camera, options, 4));
    hal::StereoFrame frame;
    frame.allocate(camera.intrinsics);
    const Pose2 poses[4] = {{8.0, 5.0, 0.0}, {7.0, 3.0, 0.3}, {3.0, 5.0, kPi}, {5.0, 7.5, 1.5}};
    for (const Pose2& pose : poses) {
      REQUIRE(renderer.render(pose, 1.0, frame) == sim::RenderResult::rendered);
      mean_score[c] += extractor.extract(frame.left.data(), 320, 240, features) / 4.0;
    }
  }
  INFO("rich " << mean_score[0] << ", medium " << mean_score[1] << ", bare " << mean_score[2]);
  CHECK(mean_score[0] >= 400);
  CHECK(mean_score[1] < 0.5 * mean_score[0]);
  CHECK(mean_score[2] < 10);
  CHECK(mean_score[0] > 20 * std::max(1.0, mean_score[2]));
  CHECK(mean_score[1] > mean_score[2]);
}

TEST_CASE("renderer options are validated and PGM frames are written") {
  sim::StereoRendererOptions options;
  CHECK(options.validate());
  options.camera_height_m = 0.5;  // above the lowest furniture: tops would be visible
  CHECK_FALSE(options.validate());
  CHECK(options.validate().message().find("furniture_min_height_m") != std::string::npos);
  options = {};
  options.rays_per_column = 0;
  CHECK_FALSE(options.validate());
  options = {};
  options.seeded_rich_probability = 0.8;
  options.seeded_medium_probability = 0.5;
  CHECK_FALSE(options.validate());

  const hal::StereoCameraInfo camera = test::default_camera();
  sim::World empty;
  sim::StereoRenderer renderer;
  CHECK_FALSE(renderer.init(empty, camera, {}, 1));
  hal::StereoCameraInfo bad = camera;
  bad.baseline_m = 0.0;
  CHECK_FALSE(renderer.init(sim::make_rectangle_room(4, 4, 0.05, 0.1), bad, {}, 1));

  options = {};
  options.pgm_directory = test::temporary_dir("stereo_render_pgm");
  REQUIRE(renderer.init(sim::make_rectangle_room(4, 4, 0.05, 0.1), camera, options, 1));
  hal::StereoFrame frame;
  frame.allocate(camera.intrinsics);
  REQUIRE(renderer.render({2.0, 2.0, 0.0}, 1.0, frame) == sim::RenderResult::rendered);
  std::FILE* file = std::fopen((options.pgm_directory + "/left_000000.pgm").c_str(), "rb");
  REQUIRE(file != nullptr);
  char magic[3] = {};
  int width = 0, height = 0, maxval = 0;
  CHECK(std::fscanf(file, "%2s %d %d %d", magic, &width, &height, &maxval) == 4);
  std::fgetc(file);
  std::vector<std::uint8_t> pixels(320 * 240);
  CHECK(std::fread(pixels.data(), 1, pixels.size(), file) == pixels.size());
  std::fclose(file);
  CHECK(std::string(magic) == "P5");
  CHECK(width == 320);
  CHECK(height == 240);
  CHECK(maxval == 255);
  CHECK(pixels == frame.left);
  CHECK_FALSE(sim::write_pgm("/nonexistent_dir/x.pgm", 320, 240, frame.left.data()));
}

TEST_CASE("maps without rooms get a seeded mix of texture classes per face segment") {
  const hal::StereoCameraInfo camera = test::default_camera();
  sim::World room = sim::make_rectangle_room(12.0, 12.0, 0.05, 0.1);
  room.rooms.clear();  // like a ROS map
  int counts[3] = {};
  for (const auto assignment :
       {sim::TextureAssignment::automatic, sim::TextureAssignment::seeded}) {
    sim::StereoRendererOptions options;
    options.texture_assignment = assignment;
    sim::StereoRenderer renderer;
    REQUIRE(renderer.init(room, camera, options, 6));
    for (int k = 0; k < 16; ++k) {
      const Pose2 pose{6.0, 6.0, k * kPi / 8};
      for (double column = 0; column < 320; column += 8) {
        double depth = 0.0, height = 0.0;
        sim::TextureClass texture = sim::TextureClass::bare;
        REQUIRE(renderer.first_face(pose, column, depth, height, texture));
        ++counts[static_cast<int>(texture)];
      }
    }
  }
  // 48 m of wall in 2 m segments, drawn 35 % rich / 35 % medium / 30 % bare.
  INFO("rich " << counts[0] << ", medium " << counts[1] << ", bare " << counts[2]);
  for (const int count : counts) CHECK(count > 100);
}

TEST_CASE("the appearance belongs to the world: the same for every run seed, another when asked") {
  const hal::StereoCameraInfo camera = test::default_camera();
  const sim::World home = test::generated_home(2);
  sim::StereoRenderer a, b, c;
  REQUIRE(a.init(home, camera, {}, 11));
  REQUIRE(b.init(home, camera, {}, 12));
  sim::StereoRendererOptions other;
  other.appearance_seed = 77;
  REQUIRE(c.init(home, camera, other, 11));
  const std::size_t pixels = static_cast<std::size_t>(camera.intrinsics.width_px) *
                             static_cast<std::size_t>(camera.intrinsics.height_px);
  std::vector<std::uint8_t> ia(pixels), ib(pixels), ic(pixels);
  bool any_difference = false;
  for (int k = 0; k < 4; ++k) {
    Pose2 pose = home.start;
    pose.yaw = wrap_angle(pose.yaw + 1.5 * k);
    REQUIRE(a.render_noiseless(pose, ia.data()) == sim::RenderResult::rendered);
    REQUIRE(b.render_noiseless(pose, ib.data()) == sim::RenderResult::rendered);
    REQUIRE(c.render_noiseless(pose, ic.data()) == sim::RenderResult::rendered);
    CHECK(ia == ib);
    any_difference = any_difference || ia != ic;
  }
  CHECK(any_difference);
  CHECK(sim::world_appearance_seed(home) != 0);
}
