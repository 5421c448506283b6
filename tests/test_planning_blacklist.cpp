#include <catch2/catch.hpp>
#include <cmath>

#include "algos/mapping/occupancy_grid.hpp"
#include "algos/planning/blacklist.hpp"

using namespace sae;
using namespace sae::algos;

namespace {
OccupancyGrid make_grid() {
  OccupancyOptions o;
  o.resolution_m = 0.05;
  OccupancyGrid g;
  REQUIRE(g.reserve(o, 200, 200, Point2{0.0, 0.0}));
  for (int y = 0; y < 100; ++y)
    for (int x = 0; x < 200; ++x) g.set_log_odds({x, y}, -2.0f);
  return g;
}
}  // namespace

TEST_CASE("blacklist: an entry covers its radius and expires when the map around it changes") {
  OccupancyGrid g = make_grid();
  Blacklist b;
  REQUIRE(b.reserve(BlacklistOptions{}));
  REQUIRE(b.add(g, {5.0, 5.0}, 0.5, 10.0) == BlacklistAddResult::added);
  CHECK(b.contains({5.0, 5.4}));
  CHECK_FALSE(b.contains({5.0, 5.6}));
  CHECK(b.entry(0).time_added_s == 10.0);
  // Signature square: half-size 0.5 + 0.5 m around (5, 5): cells 80..120 on both axes, 41 x 41;
  // rows y < 100 are known: 41 x 20 = 820 known cells.
  CHECK(b.entry(0).signature.known_cells == 820);

  CHECK(b.expire(g, 20.0) == 0);  // nothing changed
  // A log-odds change that keeps every state: still the same map.
  g.set_log_odds({100, 90}, -3.0f);
  CHECK(b.expire(g, 20.0) == 0);
  // A change far away: kept.
  g.set_log_odds({10, 150}, 2.0f);
  CHECK(b.expire(g, 20.0) == 0);
  // A cell revealed inside the square: expired.
  g.set_log_odds({110, 115}, -2.0f);
  CHECK(b.expire(g, 20.0) == 1);
  CHECK(b.size() == 0);
  CHECK_FALSE(b.contains({5.0, 5.0}));
}

TEST_CASE("blacklist: a state flip with the same known count still expires (checksum)") {
  OccupancyGrid g = make_grid();
  Blacklist b;
  REQUIRE(b.reserve(BlacklistOptions{}));
  REQUIRE(b.add(g, {5.0, 4.0}, 0.3, 0.0) == BlacklistAddResult::added);
  g.set_log_odds({100, 80}, 2.0f);  // free -> occupied: known count unchanged
  CHECK(b.signature(g, {5.0, 4.0}, 0.3).known_cells == b.entry(0).signature.known_cells);
  CHECK(b.expire(g, 1.0) == 1);
}

TEST_CASE("blacklist: capacity, age limit and bad input") {
  OccupancyGrid g = make_grid();
  BlacklistOptions o;
  o.max_entries = 2;
  o.max_age_s = 30.0;
  Blacklist b;
  REQUIRE(b.reserve(o));
  CHECK(b.add(g, {1.0, 1.0}, 0.5, 0.0) == BlacklistAddResult::added);
  CHECK(b.add(g, {3.0, 1.0}, 0.5, 20.0) == BlacklistAddResult::added);
  CHECK(b.add(g, {6.0, 1.0}, 0.5, 20.0) == BlacklistAddResult::full);
  CHECK(b.add(g, {6.0, 1.0}, -0.5, 20.0) == BlacklistAddResult::invalid);
  CHECK(b.add(g, {std::nan(""), 1.0}, 0.5, 20.0) == BlacklistAddResult::invalid);
  CHECK(b.expire(g, 30.0) == 0);
  CHECK(b.expire(g, 30.5) == 1);  // the first is older than 30 s
  REQUIRE(b.size() == 1);
  CHECK(b.entry(0).position.x == 3.0);
  o.max_entries = 0;
  CHECK_FALSE(o.validate());
}
