// Ray-cast depth sensor of the simulation backend against hand-built worlds with known distances.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "platform/sim/sim_backend.hpp"

using sae::Pose2;
using sae::hal::kNsPerSecond;
using sae::sim::SimBackend;
using sae::sim::SimOptions;
using sae::sim::World;

namespace {
constexpr double kDeg = sae::kPi / 180.0;

// Ray angle of column c relative to the optical axis (left positive), from the intrinsics.
double column_angle(const sae::hal::DepthSensorInfo& info, int c) {
  return -std::atan((c - info.intrinsics.cx_px) / info.intrinsics.fx_px);
}
}  // namespace

TEST_CASE("depth: a wall square to the axis reads the same depth z in every column") {
  SimBackend sim;
  REQUIRE(sim.init(sae::sim::make_rectangle_room(4.0, 4.0, 0.05, 0.1), SimOptions{}, 1).is_ok());
  const auto info = sim.hal().depth.info();
  CHECK(info.intrinsics.width_px == 160);
  CHECK(info.intrinsics.height_px == 8);
  CHECK(info.intrinsics.fx_px == Approx(80.0 / std::tan(30.0 * kDeg)));
  CHECK(info.min_range_m == 0.2);
  CHECK(info.max_range_m == 4.0);
  CHECK(info.frame_rate_hz == 10.0);
  // The outermost pixel centres lie half a pixel inside the 60 deg FoV.
  CHECK(column_angle(info, 0) == Approx(std::atan(79.5 / info.intrinsics.fx_px)));
  CHECK(column_angle(info, 0) < 30.0 * kDeg);
  CHECK(column_angle(info, 0) > 29.5 * kDeg);
  std::vector<float> z(160);
  sim.render_noiseless({2.0, 2.0, 0.0}, z.data());  // wall face x = 4: depth 2 m everywhere
  for (int c = 0; c < 160; ++c) CHECK(z[c] == Approx(2.0).margin(1e-6));
  sim.render_noiseless({3.0, 2.0, sae::kPi}, z.data());  // facing -x, wall face x = 0: 3 m
  for (int c = 0; c < 160; ++c) CHECK(z[c] == Approx(3.0).margin(1e-6));
}

TEST_CASE("depth: a corner seen at 45 degrees matches the hand formula per column") {
  SimBackend sim;
  REQUIRE(sim.init(sae::sim::make_rectangle_room(4.0, 4.0, 0.05, 0.1), SimOptions{}, 1).is_ok());
  const auto info = sim.hal().depth.info();
  std::vector<float> z(160);
  // From (1.5, 1.5) facing 45 deg: the walls x = 4 and y = 4 are each 2.5 m away; the corner is
  // 3.54 m along the axis (inside the 4 m range).
  sim.render_noiseless({1.5, 1.5, 45.0 * kDeg}, z.data());
  for (int c = 0; c < 160; ++c) {
    const double relative = column_angle(info, c);
    const double world_angle = 45.0 * kDeg + relative;
    // Below 45 deg the ray meets x = 4 at range 2.5 / cos(a); above, y = 4 at 2.5 / sin(a).
    const double range =
        world_angle < 45.0 * kDeg ? 2.5 / std::cos(world_angle) : 2.5 / std::sin(world_angle);
    INFO("column " << c);
    CHECK(z[c] == Approx(range * std::cos(relative)).margin(1e-5));
  }
}

TEST_CASE("depth: field-of-view edges") {
  SimBackend sim;
  World world =
      sae::sim::make_rectangle_room(20.0, 20.0, 0.05, 0.1);  // walls 10 m away: out of range
  // Pillar 0.2 m square centred 2 m away at +29 deg (inside the left edge) and one at -36 deg
  // (outside the right edge even with its corners: half-width atan(0.141 / 1.9) = 4.3 deg).
  const auto pillar = [&](double bearing_deg) {
    const double x = 10.0 + 2.0 * std::cos(bearing_deg * kDeg),
                 y = 10.0 + 2.0 * std::sin(bearing_deg * kDeg);
    sae::sim::fill_box(world, {x - 0.1, y - 0.1}, {x + 0.1, y + 0.1}, 1);
  };
  pillar(29.0);
  pillar(-36.0);
  REQUIRE(sim.init(world, SimOptions{}, 1).is_ok());
  const auto info = sim.hal().depth.info();
  std::vector<float> z(160);
  sim.render_noiseless({10.0, 10.0, 0.0}, z.data());
  int seen = 0;
  for (int c = 0; c < 160; ++c) {
    const double a = column_angle(info, c) / kDeg;
    if (z[c] > 0.0f) {
      ++seen;
      CHECK(a > 24.5);  // only the left pillar: 29 deg - 4.3 deg
      CHECK(z[c] > 1.5f);
      CHECK(z[c] < 1.9f);
    }
  }
  CHECK(z[0] > 0.0f);  // the leftmost column sees the left pillar
  CHECK(z[159] == 0.0f);
  CHECK(seen >= 10);
}

TEST_CASE("depth: range limits (0.2 to 4.0 m along the axis)") {
  SimBackend sim;
  REQUIRE(sim.init(sae::sim::make_rectangle_room(9.0, 9.0, 0.05, 0.1), SimOptions{}, 1).is_ok());
  std::vector<float> z(160);
  sim.render_noiseless({4.5, 4.5, 0.0}, z.data());  // wall at 4.5 m
  for (int c = 0; c < 160; ++c) CHECK(z[c] == 0.0f);
  sim.render_noiseless({5.1, 4.5, 0.0}, z.data());  // wall at 3.9 m
  for (int c = 0; c < 160; ++c) CHECK(z[c] == Approx(3.9).margin(1e-5));
  sim.render_noiseless({8.85, 4.5, 0.0}, z.data());  // wall at 0.15 m: too close
  for (int c = 0; c < 160; ++c) CHECK(z[c] == 0.0f);
  sim.render_noiseless({8.75, 4.5, 0.0}, z.data());  // 0.25 m
  for (int c = 0; c < 160; ++c) CHECK(z[c] == Approx(0.25).margin(1e-5));
}

TEST_CASE("depth: dropouts at grazing incidence beyond 75 degrees from the normal") {
  SimBackend sim;
  // A 1 m wide corridor; looking down it, the side walls are met at 90 deg - |a| from their normal.
  World world = sae::sim::make_rectangle_room(20.0, 1.0, 0.05, 0.1);
  world.start = {2.0, 0.5, 0.0};
  REQUIRE(sim.init(world, SimOptions{}, 1).is_ok());
  const auto info = sim.hal().depth.info();
  std::vector<float> z(160);
  sim.render_noiseless({2.0, 0.5, 0.0}, z.data());
  int grazing = 0, valid = 0;
  for (int c = 0; c < 160; ++c) {
    const double a = std::abs(column_angle(info, c));
    INFO("column " << c << " angle " << a / kDeg);
    if (a > 15.05 * kDeg) {
      CHECK(z[c] == Approx(0.5 / std::tan(a)).margin(1e-5));  // z = 0.5 m / tan(a)
      ++valid;
    } else if (a > 7.2 * kDeg && a < 14.95 * kDeg) {
      CHECK(z[c] == 0.0f);  // in range (z < 4 m) but grazing
      ++grazing;
    }
  }
  CHECK(grazing > 20);
  CHECK(valid > 60);
}

TEST_CASE("depth: noise grows with range, random dropouts, per-pixel noise, 10 Hz frames") {
  SimBackend sim;
  REQUIRE(sim.init(sae::sim::make_rectangle_room(4.0, 4.0, 0.05, 0.1), SimOptions{}, 9).is_ok());
  auto hal = sim.hal();
  sae::hal::DepthFrame frame;
  frame.allocate(hal.depth.info().intrinsics);
  double sum = 0, sum_sq = 0;
  std::size_t valid = 0, dropped = 0, row_differs = 0;
  std::uint32_t last_sequence = 0;
  for (int tick = 1; tick <= 200; ++tick) {
    hal.clock.sleep_until_ns(tick * kNsPerSecond / 10);
    REQUIRE(hal.depth.read(frame) == sae::hal::ReadResult::new_data);
    CHECK(hal.depth.read(frame) == sae::hal::ReadResult::no_new_data);
    CHECK(frame.stamp_ns == tick * kNsPerSecond / 10);
    CHECK(frame.sequence > last_sequence);
    last_sequence = frame.sequence;
    for (int c = 0; c < 160; ++c) {
      if (frame.at(0, c) != frame.at(1, c)) ++row_differs;
      for (int r = 0; r < 8; ++r) {
        const double d = frame.at(r, c);
        if (d == 0.0) {
          ++dropped;
          continue;
        }
        const double e = d - 2.0;  // the wall is 2 m away along the axis in every column
        sum += e;
        sum_sq += e * e;
        ++valid;
      }
    }
  }
  const double n = static_cast<double>(valid);
  const double mean = sum / n, sigma = std::sqrt(sum_sq / n - mean * mean);
  // sigma(z = 2) = 0.005 + 0.01 * 4 = 0.045 m; 255k samples -> the estimate is within 1 %.
  CHECK(sigma == Approx(0.045).epsilon(0.03));
  CHECK(std::abs(mean) < 0.001);
  // Dropout 0.5 % of 256000 pixels = 1280 +- 36.
  CHECK(dropped > 1100u);
  CHECK(dropped < 1460u);
  CHECK(row_differs > 160u * 190u);
  // Nearer: z = 1 m -> sigma 0.015 m.
  SimBackend near_sim;
  World world = sae::sim::make_rectangle_room(4.0, 4.0, 0.05, 0.1);
  world.start = {3.0, 2.0, 0.0};
  REQUIRE(near_sim.init(world, SimOptions{}, 9).is_ok());
  auto near_hal = near_sim.hal();
  sum = sum_sq = 0;
  valid = 0;
  for (int tick = 1; tick <= 50; ++tick) {
    near_hal.clock.sleep_until_ns(tick * kNsPerSecond / 10);
    REQUIRE(near_hal.depth.read(frame) == sae::hal::ReadResult::new_data);
    for (const float d : frame.depth_m) {
      if (d == 0.0f) continue;
      sum += d - 1.0;
      sum_sq += (d - 1.0) * (d - 1.0);
      ++valid;
    }
  }
  CHECK(std::sqrt(sum_sq / static_cast<double>(valid)) == Approx(0.015).epsilon(0.05));
}

TEST_CASE("depth: blackout and fault windows, mount offset, wrongly sized frame") {
  SimBackend sim;
  SimOptions options;
  options.faults.depth_blackout = {0.5, 1.0};
  options.faults.depth_fault = {2.0, 2.5};
  options.depth.mount = {0.1, 0.0, 0.0};  // 10 cm ahead of the base centre
  options.depth.random_dropout_probability = 0.0;
  REQUIRE(sim.init(sae::sim::make_rectangle_room(4.0, 4.0, 0.05, 0.1), options, 2).is_ok());
  auto hal = sim.hal();
  CHECK(hal.depth.info().mount.x == 0.1);
  sae::hal::DepthFrame frame;
  frame.allocate(hal.depth.info().intrinsics);
  for (int tick = 1; tick <= 30; ++tick) {
    hal.clock.sleep_until_ns(tick * kNsPerSecond / 10);
    const double t = tick * 0.1;
    const auto result = hal.depth.read(frame);
    INFO("t = " << t);
    if (t >= 2.0 - 1e-9 && t < 2.5 - 1e-9) {
      CHECK(result == sae::hal::ReadResult::fault);
      continue;
    }
    REQUIRE(result == sae::hal::ReadResult::new_data);
    double mean = 0;
    int zeros = 0;
    for (const float d : frame.depth_m) {
      mean += d;
      zeros += d == 0.0f;
    }
    mean /= static_cast<double>(frame.depth_m.size());
    if (t >= 0.5 - 1e-9 && t < 1.0 - 1e-9) {
      CHECK(zeros == 1280);
    } else {
      CHECK(zeros == 0);
      CHECK(mean == Approx(1.9).margin(0.01));  // 2 m minus the 0.1 m mount offset
    }
  }
  sae::hal::DepthFrame wrong;
  wrong.depth_m.resize(10);
  hal.clock.sleep_until_ns(4 * kNsPerSecond);
  CHECK(hal.depth.read(wrong) == sae::hal::ReadResult::fault);
}
