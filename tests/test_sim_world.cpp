// World loading (ROS map_server, HouseExpo JSON), the ground-truth distance transform and the
// load errors (each must name what is wrong and where).
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "hal/support/random.hpp"
#include "platform/sim/world.hpp"
#include "tests/support.hpp"

using sae::Point2;
using sae::sim::World;

namespace {

void write_file(const std::string& path, const std::string& content) {
  std::ofstream out(path, std::ios::binary);
  out << content;
}

bool contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

// A 6 x 4 P5 image, value per pixel given top row first.
std::string small_pgm_p5(const unsigned char (&pixels)[4][6]) {
  std::string s = "P5\n# written by test_sim_world\n6 4\n255\n";
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 6; ++c) s += static_cast<char>(pixels[r][c]);
  return s;
}

// A 6 x 4 P5 image, every pixel free (254).
std::string free_pgm_p5() {
  unsigned char pixels[4][6];
  std::memset(pixels, 254, sizeof pixels);
  return small_pgm_p5(pixels);
}

const char* kGoodYaml =
    "image: tiny.pgm\n"
    "resolution: 0.5\n"
    "origin: [1.0, -2.0, 0.0]\n"
    "negate: 0\n"
    "occupied_thresh: 0.65\n"
    "free_thresh: 0.196\n";

}  // namespace

TEST_CASE("distance transform equals brute force on a random raster") {
  World world;
  world.resolution_m = 0.1;
  world.width = 23;
  world.height = 17;
  world.occupied.assign(static_cast<std::size_t>(world.width * world.height), 0);
  sae::Random random(7);
  for (auto& v : world.occupied) v = random.bernoulli(0.05) ? 1 : 0;
  world.compute_clearance();
  for (int r = 0; r < world.height; ++r) {
    for (int c = 0; c < world.width; ++c) {
      // Brute force, the outside ring (column -1 / width, row -1 / height) counts as obstacle.
      double best = 1e9;
      for (int rr = -1; rr <= world.height; ++rr)
        for (int cc = -1; cc <= world.width; ++cc)
          if (world.occupied_cell(cc, rr)) best = std::min(best, std::hypot(cc - c, rr - r) * 0.1);
      REQUIRE(world.clearance_m[world.index(c, r)] == Approx(best).margin(1e-5));
    }
  }
}

TEST_CASE("distance_to_obstacle_m measures to the obstacle cell's edge") {
  World world = sae::sim::make_rectangle_room(2.0, 1.0, 0.05, 0.1);
  // Interior [0, 2) x [0, 1): the nearest wall to (0.3, 0.5) is the left wall's face at x = 0.
  CHECK(world.distance_to_obstacle_m({0.3, 0.5}, 1.0) == Approx(0.3).margin(1e-9));
  CHECK(world.distance_to_obstacle_m({1.0, 0.5}, 0.2) == Approx(0.2));  // nothing within 0.2
  CHECK(world.free_area_m2() == Approx(2.0).margin(1e-9));
  CHECK_FALSE(world.occupied_at({0.01, 0.01}));
  CHECK(world.occupied_at({-0.01, 0.5}));
  CHECK(world.occupied_at({5.0, 5.0}));  // beyond the raster
}

TEST_CASE("ROS map: a hand-written P5 map loads flipped, thresholded, unknown = obstacle") {
  const std::string dir = sae::test::temporary_dir("sim-world-ros");
  // Top row: free, free, unknown(205), occupied(0), free, free.
  const unsigned char pixels[4][6] = {{254, 254, 205, 0, 254, 254},
                                      {254, 254, 254, 254, 254, 254},
                                      {254, 254, 254, 254, 254, 254},
                                      {0, 254, 254, 254, 254, 254}};
  write_file(dir + "/tiny.pgm", small_pgm_p5(pixels));
  write_file(dir + "/tiny.yaml", kGoodYaml);
  World world;
  const auto status = sae::sim::load_ros_map(dir + "/tiny.yaml", world);
  REQUIRE(status.is_ok());
  CHECK(world.width == 6);
  CHECK(world.height == 4);
  CHECK(world.resolution_m == 0.5);
  CHECK(world.origin.x == 1.0);
  CHECK(world.origin.y == -2.0);
  // PGM row 0 (top) is world row 3.
  CHECK(world.occupied[world.index(2, 3)] == 1);  // unknown
  CHECK(world.occupied[world.index(3, 3)] == 1);  // occupied
  CHECK(world.occupied[world.index(0, 0)] == 1);  // bottom-left occupied pixel
  CHECK(world.occupied[world.index(1, 0)] == 0);
  CHECK(world.free_cells() == 21u);
  // The lower-left pixel's outer corner is the origin: (1.1, -1.9) lies in cell (0,0).
  CHECK(world.occupied_at({1.1, -1.9}));
  CHECK_FALSE(world.occupied_at({1.6, -1.9}));
  CHECK_FALSE(world.occupied_at(world.start.position()));

  // The same map as ASCII P2 with comments gives the same raster.
  std::string p2 = "P2\n# comment\n6 4 # trailing comment\n255\n";
  for (const auto& row : pixels) {
    for (const auto v : row) p2 += std::to_string(v) + " ";
    p2 += "\n";
  }
  write_file(dir + "/tiny.pgm", p2);
  World ascii;
  REQUIRE(sae::sim::load_ros_map(dir + "/tiny.yaml", ascii).is_ok());
  CHECK(ascii.occupied == world.occupied);

  // negate: 1 inverts the reading: 254 becomes occupied, 0 free.
  write_file(dir + "/tiny.pgm", small_pgm_p5(pixels));
  write_file(dir + "/neg.yaml", std::string(kGoodYaml).replace(
                                    std::string(kGoodYaml).find("negate: 0"), 9, "negate: 1"));
  World negated;
  REQUIRE(sae::sim::load_ros_map(dir + "/neg.yaml", negated).is_ok());
  CHECK(negated.occupied[world.index(3, 3)] == 0);
  CHECK(negated.occupied[world.index(1, 0)] == 1);
}

TEST_CASE("ROS map errors name the file and the line, byte or field") {
  const std::string dir = sae::test::temporary_dir("sim-world-ros-errors");
  write_file(dir + "/tiny.pgm", free_pgm_p5());
  World world;
  const auto load = [&](const std::string& yaml) {
    write_file(dir + "/m.yaml", yaml);
    return sae::sim::load_ros_map(dir + "/m.yaml", world).message();
  };

  std::string message = sae::sim::load_ros_map(dir + "/absent.yaml", world).message();
  CHECK(contains(message, "absent.yaml"));
  CHECK(contains(message, "cannot open"));

  // Each map file and the parts its error message must name.
  const std::vector<std::pair<std::string, std::vector<std::string>>> bad_yaml = {
      {"image: tiny.pgm\norigin: [0, 0, 0]\n", {"m.yaml", "missing key 'resolution'"}},
      {"image: tiny.pgm\nresolution: 0.05\n", {"missing key 'origin'"}},
      {"image: tiny.pgm\nresolution: 0.0x5\norigin: [0, 0, 0]\n",
       {"m.yaml:2", "malformed number '0.0x5'"}},
      {"image: tiny.pgm\nresolution: -0.05\norigin: [0, 0, 0]\n", {"m.yaml:2", "resolution"}},
      {"image: tiny.pgm\nresolution: 5000\norigin: [0, 0, 0]\n", {"m.yaml:2"}},
      {"# header\nimage: tiny.pgm\nresolution: 0.05\norigin: [0, zero, 0]\n",
       {"m.yaml:4", "origin value 1"}},
      {"image: tiny.pgm\nresolution: 0.05\norigin: [0, 0]\n", {"origin needs 3 values"}},
      {"image: tiny.pgm\nresolution: 0.05\nnot a key value line\norigin: [0, 0, 0]\n",
       {"m.yaml:3"}},
      {"image: missing.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n", {"m.yaml:1", "missing.pgm"}},
      {"image: tiny.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nmode: fancy\n", {"m.yaml:4", "mode"}},
  };
  for (const auto& [yaml, expected] : bad_yaml) {
    INFO(yaml);
    message = load(yaml);
    for (const std::string& part : expected) CHECK(contains(message, part));
  }

  // Each image behind a good map file and the parts its error message must name. The last three
  // claim rasters within the world cell cap (3000 x 3000) with no pixels behind them, refused
  // before the raster is allocated (fuzz_world_loaders: 800 MB for a 20-byte file), and one
  // beyond the cap (16 M cells) whatever the file holds.
  const std::vector<std::pair<std::string, std::vector<std::string>>> bad_pgm = {
      {"P6\n6 4\n255\n", {"bad.pgm: byte 0", "bad magic"}},
      {std::string("P5\n6 4\n255\n") + std::string(10, '\xfe'),
       {"bad.pgm", "truncated data", "needs 24 bytes"}},
      {"P5\n6 four\n255\n", {"byte 5", "height"}},
      {"P5\n6 4\n", {"missing maxval"}},
      {"P2\n2 2\n255\n1 2 3\n", {"pixel 3 of 4 missing"}},
      {"P5\n3000 3000\n255\n\x01\x02", {"needs 9000000 bytes"}},
      {"P2\n3000 3000\n255\n1 2 3\n", {"9000000 ASCII pixels cannot fit"}},
      {"P5\n14000 14000\n255\n\x01\x02", {"14000 x 14000 pixels is more than the 16000000 cells"}},
  };
  for (const auto& [pgm, expected] : bad_pgm) {
    INFO(pgm.substr(0, 24));
    write_file(dir + "/bad.pgm", pgm);
    message = load("image: bad.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n");
    for (const std::string& part : expected) CHECK(contains(message, part));
  }
}

TEST_CASE("ROS maps of the shared dataset load with the raster their PGM header declares") {
  if (!sae::test::shared_data_available("maps/ros")) return;
  const std::string root = sae::test::shared_data_dir() + "/maps/ros";
  int loaded = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(root)) {
    if (entry.path().extension() != ".yaml") continue;
    INFO(entry.path().string());
    World world;
    const auto status = sae::sim::load_ros_map(entry.path().string(), world);
    REQUIRE(status.is_ok());
    // Independent check: re-read the PGM header and count free pixels by the map_server rule.
    std::ifstream yaml(entry.path());
    std::string line, image;
    double free_thresh = 0.196;
    while (std::getline(yaml, line)) {
      if (line.rfind("image:", 0) == 0) image = line.substr(line.find(':') + 1);
      if (line.rfind("free_thresh:", 0) == 0)
        free_thresh = std::stod(line.substr(line.find(':') + 1));
    }
    image.erase(0, image.find_first_not_of(' '));
    std::ifstream pgm(entry.path().parent_path() / image, std::ios::binary);
    std::string magic;
    int width = 0, height = 0, max_value = 0;
    pgm >> magic;
    auto skip_comments = [&] {
      pgm >> std::ws;
      while (pgm.peek() == '#') {
        std::getline(pgm, line);
        pgm >> std::ws;
      }
    };
    skip_comments();
    pgm >> width;
    skip_comments();
    pgm >> height;
    skip_comments();
    pgm >> max_value;
    pgm.get();
    REQUIRE(magic == "P5");
    CHECK(world.width == width);
    CHECK(world.height == height);
    std::size_t free_pixels = 0;
    for (int i = 0; i < width * height; ++i) {
      const int v = pgm.get();
      if ((255.0 - v) / 255.0 < free_thresh) ++free_pixels;
    }
    CHECK(world.free_cells() == free_pixels);
    CHECK(world.free_cells() > 100u);
    CHECK_FALSE(world.occupied_at(world.start.position()));
    ++loaded;
  }
  CHECK(loaded >= 1);
}

TEST_CASE("HouseExpo: the shipped L-shaped plan rasterises to its polygon area") {
  World world;
  const std::string path = sae::test::source_dir() + "/worlds/houseexpo_l_shape.json";
  REQUIRE(sae::sim::load_houseexpo(path, 0.05, world).is_ok());
  CHECK(world.name == "sae_l_shape_01");
  // Shoelace area of the polygon: 8*3 + 4*3 = 36 m^2; the vertices are cell-aligned.
  CHECK(world.free_area_m2() == Approx(36.0).margin(1e-6));
  CHECK_FALSE(world.occupied_at({1.0, 1.0}));
  CHECK_FALSE(world.occupied_at({2.0, 5.0}));
  CHECK(world.occupied_at({6.0, 5.0}));  // the notch of the L
  CHECK(world.occupied_at({-0.2, 1.0}));
  CHECK_FALSE(world.occupied_at(world.start.position()));
  // load_world dispatches by extension.
  World same;
  REQUIRE(sae::sim::load_world(path, same).is_ok());
  CHECK(same.occupied == world.occupied);
}

TEST_CASE("HouseExpo JSON errors name line and column") {
  World world;
  const auto parse = [&](const std::string& text) {
    return sae::sim::parse_houseexpo(text, "plan.json", 0.05, world).message();
  };
  CHECK(contains(parse("{\n  \"verts\": [[0, 0], [1, 0],, [1, 1]]\n}"), "plan.json:2:"));
  CHECK(contains(parse("{\"verts\": [[0, 0], [4, 0], [4, 4]]\n"), "plan.json:2:1"));
  CHECK(contains(parse("{\"verts\": [[0, 0], [4, 0], [4, 4]]} x"), "trailing"));
  CHECK(contains(parse("{\"verts\": [[0, 0], [4, 0], [4, 4]], \"id\": 3}"),
                 "\"id\" must be a string"));
  CHECK(contains(parse("{\"verts\": [[0, 0], [4, 0], [4, 4.]]}"), "digit expected"));
  CHECK(contains(parse("{\"verts\": [[0, 0], [4, 0], [01, 4]]}"), "plan.json:1:"));
  CHECK(contains(parse("{\"room_num\": 1}"), "missing key \"verts\""));
  const std::string two = parse("{\"verts\": [[0, 0], [4, 0]]}");
  CHECK(contains(two, "plan.json:1:11"));
  CHECK(contains(two, "at least 3"));
  CHECK(contains(parse("{\"verts\": [[0, 0], [4, 0], [4, \"a\"]]}"), "plan.json:1:28"));
  CHECK(contains(parse("{\"verts\": [[0,0],[4,0],[4,4]], \"verts\": []}"), "duplicate key"));
  CHECK(contains(parse("{\"verts\": [[0,0],[4,0],[4,4]], \"bbox\": {\"min\": [0]}}"), "bbox"));
  CHECK(contains(parse("{\"verts\": \"abc"), "unterminated string"));
  CHECK(contains(parse("{\"verts\": \"a\nbc\"}"), "plan.json:1:13: control character"));
  CHECK(contains(sae::sim::load_houseexpo("/nonexistent/plan.json", 0.05, world).message(),
                 "/nonexistent/plan.json: cannot open"));
  CHECK(contains(sae::sim::load_world("plan.txt", world).message(), "unknown world type"));
  CHECK(
      contains(sae::sim::load_world("generated:12x", world).message(), "generated:<decimal seed>"));
  // A valid triangle loads.
  REQUIRE(sae::sim::parse_houseexpo("{\"verts\": [[0, 0], [4, 0], [0, 4]]}", "t.json", 0.05, world)
              .is_ok());
  CHECK(world.free_area_m2() == Approx(8.0).margin(0.25));
}
