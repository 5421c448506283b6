// Procedural home generator: area bounds, reachability of every room, determinism, variety.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "platform/sim/world.hpp"

using sae::sim::World;

namespace {

// Independent reachability: 8-connected flood fill over cells whose exact distance to the nearest
// obstacle square admits the robot's footprint (brute-force distance, not the generator's
// clearance raster).
std::vector<std::uint8_t> reachable(const World& world, double radius_m) {
  std::vector<std::uint8_t> admits(world.occupied.size(), 0);
  for (int r = 0; r < world.height; ++r)
    for (int c = 0; c < world.width; ++c)
      if (!world.occupied[world.index(c, r)])
        admits[world.index(c, r)] =
            world.distance_to_obstacle_m(world.center_of(c, r), radius_m + 0.01) >= radius_m ? 1
                                                                                             : 0;
  std::vector<std::uint8_t> seen(world.occupied.size(), 0);
  int sc = 0, sr = 0;
  world.cell_of(world.start.position(), sc, sr);
  std::vector<std::size_t> stack{world.index(sc, sr)};
  if (!admits[stack[0]]) return seen;
  seen[stack[0]] = 1;
  while (!stack.empty()) {
    const std::size_t i = stack.back();
    stack.pop_back();
    const int c = static_cast<int>(i % world.width), r = static_cast<int>(i / world.width);
    for (int dr = -1; dr <= 1; ++dr)
      for (int dc = -1; dc <= 1; ++dc) {
        if (!world.in_bounds(c + dc, r + dr)) continue;
        const std::size_t j = world.index(c + dc, r + dr);
        if (seen[j] || !admits[j]) continue;
        seen[j] = 1;
        stack.push_back(j);
      }
  }
  return seen;
}

}  // namespace

TEST_CASE("generated homes: 20 seeds within area bounds, every room reachable, start clear") {
  const sae::sim::HomeGeneratorOptions options;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    INFO("seed " << seed);
    World world;
    const auto status = sae::sim::generate_home(seed, options, world);
    REQUIRE(status.is_ok());
    REQUIRE(world.validate().is_ok());
    const double area = world.free_area_m2();
    CHECK(area >= options.min_area_m2);
    CHECK(area <= options.max_area_m2);
    // Required room kinds.
    int living = 0, kitchen = 0, bedroom = 0, bathroom = 0, hallway = 0;
    for (const auto& room : world.rooms) {
      living += room.kind == "living_room";
      kitchen += room.kind == "kitchen";
      bedroom += room.kind == "bedroom";
      bathroom += room.kind == "bathroom";
      hallway += room.kind == "hallway";
    }
    CHECK(living == 1);
    CHECK(kitchen == 1);
    CHECK(bedroom >= 1);
    CHECK(bathroom == 1);
    CHECK(hallway == 1);
    // Start inside the living room with at least the promised clearance.
    const auto& lr = world.rooms[0];
    REQUIRE(lr.kind == "living_room");
    CHECK(world.start.x > lr.min.x);
    CHECK(world.start.x < lr.max.x);
    CHECK(world.start.y > lr.min.y);
    CHECK(world.start.y < lr.max.y);
    CHECK(world.distance_to_obstacle_m(world.start.position(), 1.0) >= options.start_clearance_m);
    // Every room: most of its floor is reachable by the robot's footprint from the start.
    const auto seen = reachable(world, options.robot_radius_m);
    for (const auto& room : world.rooms) {
      std::size_t admitted = 0, reached = 0;
      for (int r = 0; r < world.height; ++r)
        for (int c = 0; c < world.width; ++c) {
          const auto p = world.center_of(c, r);
          if (p.x < room.min.x || p.x > room.max.x || p.y < room.min.y || p.y > room.max.y)
            continue;
          if (world.occupied[world.index(c, r)]) continue;
          if (world.distance_to_obstacle_m(p, options.robot_radius_m + 0.01) <
              options.robot_radius_m)
            continue;
          ++admitted;
          reached += seen[world.index(c, r)];
        }
      INFO(room.kind);
      CHECK(reached > 0);
      CHECK(reached >= admitted * 95 / 100);
    }
  }
}

TEST_CASE("generated homes: walls about 0.1 m, doors 0.8-0.9 m") {
  World world;
  REQUIRE(sae::sim::generate_home(3, {}, world).is_ok());
  // Scan the hallway's lower wall (the row of cells just below the hallway): free runs along it
  // are door openings.
  const sae::sim::RoomRegion* hall = nullptr;
  for (const auto& room : world.rooms)
    if (room.kind == "hallway") hall = &room;
  REQUIRE(hall != nullptr);
  int c = 0, r = 0;
  world.cell_of({hall->min.x + 0.01, hall->min.y - 0.025}, c, r);
  int run = 0, doors = 0;
  for (int column = c; column < world.width; ++column) {
    if (!world.occupied[world.index(column, r)]) {
      ++run;
    } else if (run > 0) {
      const double width_m = run * world.resolution_m;
      CHECK(width_m >= 0.8 - 1e-9);
      CHECK(width_m <= 0.9 + 1e-9);
      ++doors;
      run = 0;
    }
  }
  CHECK(doors == 2);  // living room and kitchen
  // Wall thickness: cells from the hallway's lower edge down to the living room's top.
  int thickness = 0;
  world.cell_of({hall->min.x + 0.3, hall->min.y - 0.025}, c, r);
  while (world.occupied[world.index(c, r - thickness)]) ++thickness;
  CHECK(thickness * world.resolution_m == Approx(0.1).margin(0.051));
}

TEST_CASE("generated homes: deterministic per seed, different across seeds") {
  World a, b, c;
  REQUIRE(sae::sim::generate_home(42, {}, a).is_ok());
  REQUIRE(sae::sim::generate_home(42, {}, b).is_ok());
  REQUIRE(sae::sim::generate_home(43, {}, c).is_ok());
  CHECK(a.occupied == b.occupied);
  CHECK(a.width == b.width);
  CHECK(a.start.x == b.start.x);
  CHECK(a.start.yaw == b.start.yaw);
  CHECK((a.occupied != c.occupied || a.width != c.width));
  // The product default world.
  World d;
  REQUIRE(sae::sim::load_world("generated:1", d).is_ok());
  World e;
  REQUIRE(sae::sim::generate_home(1, {}, e).is_ok());
  CHECK(d.occupied == e.occupied);
  CHECK(d.name == "home-1");
}

TEST_CASE("generator options: validation names the field; narrow bounds still hold") {
  sae::sim::HomeGeneratorOptions bad;
  bad.min_area_m2 = 300;
  bad.max_area_m2 = 100;
  bad.door_min_width_m = 0.3;
  const auto status = bad.validate();
  REQUIRE_FALSE(status.is_ok());
  CHECK(status.message().find("max_area_m2") != std::string::npos);
  CHECK(status.message().find("door_min_width_m") != std::string::npos);
  World world;
  CHECK_FALSE(sae::sim::generate_home(1, bad, world).is_ok());

  sae::sim::HomeGeneratorOptions small;
  small.min_area_m2 = 90;
  small.max_area_m2 = 110;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    REQUIRE(sae::sim::generate_home(seed, small, world).is_ok());
    CHECK(world.free_area_m2() >= 90.0);
    CHECK(world.free_area_m2() <= 110.0);
  }
}

TEST_CASE("generated homes: options that ask for more cells than a world may have are refused") {
  // Legal one by one, absurd together: 900-1000 m^2 of floor at 0.01 m with a 5 m band outside
  // is about 80 m x 14 m of house, a 9000 x 2400 raster (21 M cells, over the 16 M cap): refused
  // before the raster is allocated, naming the size and the cap.
  sae::sim::HomeGeneratorOptions options;
  options.min_area_m2 = 900.0;
  options.max_area_m2 = 1000.0;
  options.resolution_m = 0.01;
  options.outside_margin_m = 5.0;
  REQUIRE(options.validate().is_ok());
  World world;
  const auto status = sae::sim::generate_home(1, options, world);
  REQUIRE_FALSE(status.is_ok());
  INFO(status.message());
  CHECK(status.message().find("generate_home(seed 1): a ") == 0);
  CHECK(status.message().find(" raster is more than the 16000000 cells a world may have "
                              "(resolution_m 0.010000, max_area_m2 1000.000000)") !=
        std::string::npos);
  CHECK(world.occupied.empty());  // nothing was written into the output
  // The same house at the default 0.05 m is 0.9 M cells: made.
  options.resolution_m = 0.05;
  CHECK(sae::sim::generate_home(1, options, world).is_ok());
}
