// Differential-drive physics, drive limits, collisions, wheel odometry, IMU and faults of the
// simulation backend. Expected values are worked out by hand in the comments.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <vector>

#include "platform/sim/sim_backend.hpp"

using sae::Pose2;
using sae::hal::kNsPerSecond;
using sae::hal::TimeNs;
using sae::sim::generate_home;
using sae::sim::HomeGeneratorOptions;
using sae::sim::SimBackend;
using sae::sim::SimOptions;
using sae::sim::World;

namespace {

constexpr TimeNs kStepNs = 5'000'000;  // one physics step at 200 Hz

SimOptions instant_options() {
  SimOptions options;
  options.drift_scale = 0.0;
  options.limits.max_linear_accel_m_s2 = 1e6;  // full speed within the first 5 ms step
  options.limits.max_angular_accel_rad_s2 = 1e6;
  return options;
}

World open_room() { return sae::sim::make_rectangle_room(20.0, 20.0, 0.05, 0.1); }

// `sim` in a room of 4 m x 4 m inside, its lower-left inner corner at (0, 0) (the wall faces at
// x, y = 0 and 4), the robot starting at (2, 2) facing +x; instant_options, run seed 1.
bool init_small_room(SimBackend& sim) {
  return sim.init(sae::sim::make_rectangle_room(4.0, 4.0, 0.05, 0.1), instant_options(), 1).is_ok();
}

void drive(SimBackend& sim, double linear_m_s, double angular_rad_s, double seconds) {
  auto hal = sim.hal();
  hal.drive.command({linear_m_s, angular_rad_s});
  hal.clock.sleep_until_ns(hal.clock.now_ns() + sae::hal::from_seconds(seconds));
}

struct DeadReckoning {
  Pose2 pose;
  double left = 0, right = 0;
  // Integrates the encoder increments with the exact arc model.
  void update(const sae::hal::WheelOdometry& odometry, double wheel_base_m) {
    const double dl = odometry.left_wheel_m - left, dr = odometry.right_wheel_m - right;
    left = odometry.left_wheel_m;
    right = odometry.right_wheel_m;
    const double ds = 0.5 * (dl + dr), dth = (dr - dl) / wheel_base_m;
    if (std::abs(dth) < 1e-12) {
      pose.x += ds * std::cos(pose.yaw);
      pose.y += ds * std::sin(pose.yaw);
    } else {
      pose.x += ds / dth * (std::sin(pose.yaw + dth) - std::sin(pose.yaw));
      pose.y -= ds / dth * (std::cos(pose.yaw + dth) - std::cos(pose.yaw));
    }
    pose.yaw += dth;
  }
};

}  // namespace

TEST_CASE("kinematics: straight line, arc and turn in place match the hand-computed poses") {
  SimBackend sim;
  World world = open_room();
  REQUIRE(sim.init(world, instant_options(), 1).is_ok());
  const Pose2 s = sim.true_start_pose();
  CHECK(s.x == 10.0);
  CHECK(s.y == 10.0);
  drive(sim, 0.3, 0.0, 1.0);  // 0.3 m along +x
  CHECK(sim.true_pose().x == Approx(10.3).margin(1e-9));
  CHECK(sim.true_pose().y == Approx(10.0).margin(1e-9));
  CHECK(sim.distance_travelled_m() == Approx(0.3).margin(1e-9));

  // Arc: v = 0.2 m/s, w = 0.5 rad/s for 2 s -> radius 0.4 m, swept 1 rad:
  // dx = R sin(1) = 0.336588, dy = R (1 - cos 1) = 0.183879.
  drive(sim, 0.2, 0.5, 2.0);
  CHECK(sim.true_pose().x == Approx(10.3 + 0.4 * std::sin(1.0)).margin(1e-9));
  CHECK(sim.true_pose().y == Approx(10.0 + 0.4 * (1.0 - std::cos(1.0))).margin(1e-9));
  CHECK(sim.true_pose().yaw == Approx(1.0).margin(1e-9));
  CHECK(sim.true_speed_m_s() == Approx(0.2));
  CHECK(sim.true_yaw_rate_rad_s() == Approx(0.5));

  // Turn in place at -1 rad/s for 1.5 s: yaw 1 - 1.5 = -0.5, position unchanged.
  const Pose2 before = sim.true_pose();
  drive(sim, 0.0, -1.0, 1.5);
  CHECK(sim.true_pose().yaw == Approx(-0.5).margin(1e-9));
  CHECK(sim.true_pose().x == before.x);
  CHECK(sim.true_pose().y == before.y);
  CHECK(sim.collisions() == 0u);
}

TEST_CASE("drive limits: commands are clamped and acceleration is limited") {
  SimBackend sim;
  SimOptions options;
  options.drift_scale = 0.0;
  REQUIRE(sim.init(open_room(), options, 1).is_ok());
  auto hal = sim.hal();
  const auto limits = hal.drive.limits();
  CHECK(limits.max_linear_m_s == 0.3);
  CHECK(limits.max_angular_rad_s == 1.0);
  CHECK(limits.max_linear_accel_m_s2 == 0.5);
  CHECK(limits.max_angular_accel_rad_s2 == 2.0);
  CHECK(limits.wheel_base_m == 0.23);
  CHECK(limits.footprint_radius_m == 0.17);

  // 0.5 m/s^2: speed after 0.2 s (40 steps of 0.0025 m/s) is 0.1 m/s; distance is
  // sum_k=1..40 (0.0025 k * 0.005) = 0.0000125 * 820 = 0.01025 m.
  drive(sim, 1.0, 0.0, 0.2);
  CHECK(sim.true_speed_m_s() == Approx(0.1).margin(1e-12));
  CHECK(sim.distance_travelled_m() == Approx(0.01025).margin(1e-12));
  // Saturates at 0.3 m/s (clamped from 1.0) after 0.6 s.
  drive(sim, 1.0, 0.0, 1.0);
  CHECK(sim.true_speed_m_s() == Approx(0.3).margin(1e-12));
  // Angular: 2 rad/s^2 -> after 0.25 s, 0.5 rad/s; then clamped at 1 rad/s.
  drive(sim, 0.0, -5.0, 0.25);
  CHECK(sim.true_yaw_rate_rad_s() == Approx(-0.5).margin(1e-12));
  drive(sim, 0.0, -5.0, 1.0);
  CHECK(sim.true_yaw_rate_rad_s() == Approx(-1.0).margin(1e-12));
  // Braking is limited too: from 0 linear / -1 angular, 0.1 s later still turning at -0.8.
  drive(sim, 0.0, 0.0, 0.1);
  CHECK(sim.true_yaw_rate_rad_s() == Approx(-0.8).margin(1e-12));
  // A NaN command means stop.
  drive(sim, std::nan(""), std::nan(""), 2.0);
  CHECK(sim.true_speed_m_s() == 0.0);
  CHECK(sim.true_yaw_rate_rad_s() == 0.0);
}

TEST_CASE("collision: the robot stops at the wall, counts one contact, bumper pressed") {
  SimBackend sim;
  REQUIRE(init_small_room(sim));  // the wall ahead faces x = 4
  auto hal = sim.hal();
  drive(sim, 0.3, 0.0, 10.0);
  CHECK(sim.true_pose().x == Approx(4.0 - 0.17).margin(0.001));
  CHECK(sim.true_pose().x <= 4.0 - 0.17);
  CHECK(sim.collisions() == 1u);
  CHECK(hal.drive.bumper().pressed);
  CHECK(sim.true_speed_m_s() == 0.0);
  CHECK(sim.distance_travelled_m() == Approx(2.0 - 0.17).margin(0.001));
  // Backing off releases the bumper; driving in again counts a second contact.
  drive(sim, -0.2, 0.0, 1.0);
  CHECK_FALSE(hal.drive.bumper().pressed);
  CHECK(sim.true_pose().x == Approx(4.0 - 0.17 - 0.2).margin(0.001));
  drive(sim, 0.2, 0.0, 3.0);
  CHECK(sim.collisions() == 2u);
  CHECK(hal.drive.bumper().pressed);
  // Turning in place while touching never counts; once the wall is behind the front half the
  // bumper releases although the footprint still touches.
  drive(sim, 0.0, 1.0, 1.0);
  CHECK(sim.collisions() == 2u);
  CHECK(hal.drive.bumper().pressed);  // wall at -1 rad from the heading: still in front
  drive(sim, 0.0, 1.0, sae::kPi - 1.0);
  // 2.1416 s is 428 whole physics steps: yaw 1 + 2.14 = 3.14 rad.
  CHECK(sim.true_pose().yaw == Approx(3.14).margin(1e-9));
  CHECK(sim.in_contact());
  CHECK_FALSE(hal.drive.bumper().pressed);
  CHECK(sim.collisions() == 2u);
  drive(sim, 0.3, 0.0, 1.0);
  CHECK_FALSE(sim.in_contact());
  CHECK(sim.collisions() == 2u);
}

TEST_CASE("odometry with drift 0 equals the truth; gyro integrates to the true heading") {
  SimBackend sim;
  SimOptions options;
  options.drift_scale = 0.0;
  REQUIRE(sim.init(sae::sim::make_rectangle_room(5.0, 5.0, 0.05, 0.1), options, 3).is_ok());
  auto hal = sim.hal();
  DeadReckoning dr;
  dr.pose = sim.true_start_pose();
  double gyro_yaw = dr.pose.yaw;
  const double commands[][2] = {{0.3, 0.0}, {0.25, 0.6}, {0.1, -1.0},
                                {0.3, 0.2}, {0.0, 1.0},  {0.3, -0.3}};
  int blocked_steps = 0;
  for (int segment = 0; segment < 30; ++segment) {
    hal.drive.command({commands[segment % 6][0], commands[segment % 6][1]});
    for (int k = 0; k < 300; ++k) {  // 1.5 s per segment, read every physics step
      hal.clock.sleep_until_ns(hal.clock.now_ns() + kStepNs);
      sae::hal::WheelOdometry odometry;
      REQUIRE(hal.drive.read_odometry(odometry) == sae::hal::ReadResult::new_data);
      CHECK(hal.drive.read_odometry(odometry) == sae::hal::ReadResult::no_new_data);
      dr.update(odometry, 0.23);
      sae::hal::ImuSample samples[8];
      const std::size_t n = hal.imu.read(samples, 8);
      for (std::size_t i = 0; i < n; ++i) gyro_yaw += samples[i].gyro_rad_s[2] * 0.01;
      blocked_steps += hal.drive.bumper().pressed ? 1 : 0;
    }
    const Pose2 truth = sim.true_pose();
    REQUIRE(dr.pose.x == Approx(truth.x).margin(1e-9));
    REQUIRE(dr.pose.y == Approx(truth.y).margin(1e-9));
    REQUIRE(sae::wrap_angle(dr.pose.yaw - truth.yaw) == Approx(0.0).margin(1e-9));
    REQUIRE(sae::wrap_angle(gyro_yaw - truth.yaw) == Approx(0.0).margin(1e-9));
  }
  CHECK(sim.collisions() > 0u);  // the pattern hits walls: odometry stays exact through contacts
  CHECK(blocked_steps > 0);
}

TEST_CASE("odometry and gyro drift at drift 1 match the documented defaults") {
  // Documented (README, OdometryNoiseOptions): distance error ~1.0 % (1-sigma) of distance;
  // encoder heading error ~1.4 % per radian; gyro heading drift ~2.3 deg per minute (1-sigma).
  const int seeds = 40;
  std::vector<double> distance_error, turn_error, gyro_drift;
  for (int seed = 1; seed <= seeds; ++seed) {
    SimBackend sim;
    World world = sae::sim::make_rectangle_room(8.0, 3.0, 0.05, 0.1);
    world.start = {1.0, 1.5, 0.0};
    REQUIRE(sim.init(world, SimOptions{}, static_cast<std::uint64_t>(seed)).is_ok());
    auto hal = sim.hal();
    sae::hal::ImuSample samples[64];
    double gyro_yaw = 0.0;
    const auto run = [&](double v, double w, double seconds) {
      hal.drive.command({v, w});
      const int ticks = static_cast<int>(std::lround(seconds * 10));
      for (int k = 0; k < ticks; ++k) {
        hal.clock.sleep_until_ns(hal.clock.now_ns() + kNsPerSecond / 10);
        const std::size_t n = hal.imu.read(samples, 64);
        for (std::size_t i = 0; i < n; ++i) gyro_yaw += samples[i].gyro_rad_s[2] * 0.01;
      }
    };
    // 5 m straight: 0.6 s ramp up and down; run long enough, then stop.
    run(0.3, 0.0, 5.0 / 0.3 + 0.6);
    run(0.0, 0.0, 1.0);
    sae::hal::WheelOdometry odometry;
    REQUIRE(hal.drive.read_odometry(odometry) == sae::hal::ReadResult::new_data);
    const double true_distance = sim.distance_travelled_m();
    REQUIRE(true_distance > 4.9);
    REQUIRE(sim.collisions() == 0u);
    distance_error.push_back(
        (0.5 * (odometry.left_wheel_m + odometry.right_wheel_m) - true_distance) / true_distance);
    // Turn in place 4 pi (12.566 rad) and compare the encoder heading.
    const double yaw0 = sim.true_pose().yaw;
    const double l0 = odometry.left_wheel_m, r0 = odometry.right_wheel_m;
    const double gyro0 = gyro_yaw;
    run(0.0, 1.0, 4 * sae::kPi + 1.0);
    run(0.0, 0.0, 1.0);
    REQUIRE(hal.drive.read_odometry(odometry) == sae::hal::ReadResult::new_data);
    const double encoder_turn =
        ((odometry.right_wheel_m - r0) - (odometry.left_wheel_m - l0)) / 0.23;
    double true_turn = sim.true_pose().yaw - yaw0;
    true_turn += std::round((encoder_turn - true_turn) / (2 * sae::kPi)) * 2 * sae::kPi;
    turn_error.push_back((encoder_turn - true_turn) / true_turn);
    (void)gyro0;
    // Gyro heading drift over 60 s (including the motion above: about 36 s) standing still.
    const double elapsed_before = sae::hal::to_seconds(hal.clock.now_ns());
    run(0.0, 0.0, 60.0 - elapsed_before);
    const double true_yaw_change = sim.true_pose().yaw - sim.true_start_pose().yaw;
    gyro_drift.push_back(sae::wrap_angle(gyro_yaw - true_yaw_change) * 180.0 / sae::kPi);
  }
  const auto rms = [](const std::vector<double>& v) {
    double s = 0;
    for (const double x : v) s += x * x;
    return std::sqrt(s / static_cast<double>(v.size()));
  };
  const double distance_rms = rms(distance_error), turn_rms = rms(turn_error),
               gyro_rms = rms(gyro_drift);
  INFO("distance error rms " << distance_rms * 100 << " %, per-radian error rms " << turn_rms * 100
                             << " %, gyro drift rms " << gyro_rms << " deg/min");
  // Expected: distance sqrt(1^2 + 0.2^2/2 + slip) ~ 1.02 %; turn sqrt(1^2 + 1^2) ~ 1.4 % (wheel
  // scale and track width, 1 % each); gyro ~2.3 deg/min.
  // Bounds allow the sampling spread of 40 seeds (chi distribution, +-25 % at 2 sigma).
  CHECK(distance_rms > 0.006);
  CHECK(distance_rms < 0.016);
  CHECK(turn_rms > 0.010);
  CHECK(turn_rms < 0.019);
  CHECK(gyro_rms > 1.2);
  CHECK(gyro_rms < 4.0);
}

TEST_CASE("determinism: same seed same sensor bytes, different seed differs") {
  const auto record = [](std::uint64_t seed) {
    SimBackend sim;
    REQUIRE(
        sim.init(sae::sim::make_rectangle_room(5.0, 5.0, 0.05, 0.1), SimOptions{}, seed).is_ok());
    auto hal = sim.hal();
    std::vector<double> values;
    sae::hal::DepthFrame frame;
    frame.allocate(hal.depth.info().intrinsics);
    sae::hal::ImuSample samples[16];
    for (int tick = 0; tick < 50; ++tick) {
      hal.drive.command({0.2, tick % 10 < 5 ? 0.4 : -0.4});
      hal.clock.sleep_until_ns(hal.clock.now_ns() + kNsPerSecond / 10);
      sae::hal::WheelOdometry odometry;
      hal.drive.read_odometry(odometry);
      values.push_back(odometry.left_wheel_m);
      values.push_back(odometry.right_wheel_m);
      const std::size_t n = hal.imu.read(samples, 16);
      for (std::size_t i = 0; i < n; ++i) {
        values.push_back(samples[i].gyro_rad_s[2]);
        values.push_back(samples[i].accel_m_s2[0]);
      }
      if (hal.depth.read(frame) == sae::hal::ReadResult::new_data)
        for (const float d : frame.depth_m) values.push_back(d);
    }
    return values;
  };
  const auto a = record(11), b = record(11), c = record(12);
  REQUIRE(a.size() == b.size());
  CHECK(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
  CHECK(a != c);
}

TEST_CASE("IMU: 100 Hz samples, fixed queue drops the oldest and counts overflow") {
  SimBackend sim;
  SimOptions options;
  options.imu.queue_capacity = 64;
  REQUIRE(sim.init(open_room(), options, 5).is_ok());
  auto hal = sim.hal();
  CHECK(hal.imu.info().sample_rate_hz == 100.0);
  hal.clock.sleep_until_ns(kNsPerSecond / 10);
  sae::hal::ImuSample samples[128];
  REQUIRE(hal.imu.read(samples, 128) == 10u);  // t = 10, 20, ..., 100 ms
  CHECK(samples[0].stamp_ns == 10'000'000);
  CHECK(samples[9].stamp_ns == 100'000'000);
  CHECK(hal.imu.read(samples, 128) == 0u);
  // 1 s unread: 100 samples into a 64 queue -> 36 dropped, the newest 64 kept.
  hal.clock.sleep_until_ns(kNsPerSecond * 11 / 10);
  CHECK(sim.imu_overflow_count() == 36u);
  REQUIRE(hal.imu.read(samples, 10) == 10u);  // partial read leaves the rest queued
  CHECK(samples[0].stamp_ns == 470'000'000);
  REQUIRE(hal.imu.read(samples, 128) == 54u);
  CHECK(samples[53].stamp_ns == 1'100'000'000);
  // Standing still: accel z averages gravity.
  hal.clock.sleep_until_ns(kNsPerSecond * 2);
  const std::size_t n = hal.imu.read(samples, 128);
  double z = 0;
  for (std::size_t i = 0; i < n; ++i) z += samples[i].accel_m_s2[2];
  CHECK(z / static_cast<double>(n) == Approx(9.80665).margin(0.01));
}

TEST_CASE("faults: gyro stuck, IMU dropout, odometry fault; stereo camera info") {
  SimBackend sim;
  SimOptions options;
  options.faults.gyro_stuck = {1.0, 2.0};
  options.faults.imu_dropout = {3.0, 3.5};
  options.faults.odometry_fault = {4.0, 4.2};
  options.imu.queue_capacity = 256;
  REQUIRE(sim.init(open_room(), options, 5).is_ok());
  auto hal = sim.hal();
  hal.drive.command({0.0, 0.5});
  sae::hal::ImuSample samples[256];
  hal.clock.sleep_until_ns(kNsPerSecond * 2);
  std::size_t n = hal.imu.read(samples, 256);
  REQUIRE(n == 200u);
  // Samples at 1.00 .. 1.99 s all repeat the 0.99 s value.
  const double stuck = samples[98].gyro_rad_s[2];
  for (std::size_t i = 99; i < 199; ++i) CHECK(samples[i].gyro_rad_s[2] == stuck);
  CHECK(samples[199].gyro_rad_s[2] != stuck);
  hal.clock.sleep_until_ns(kNsPerSecond * 4);
  n = hal.imu.read(samples, 256);
  CHECK(n == 150u);  // 200 samples minus 50 in [3.0, 3.5)
  sae::hal::WheelOdometry odometry;
  hal.clock.sleep_until_ns(kNsPerSecond * 41 / 10);
  CHECK(hal.drive.read_odometry(odometry) == sae::hal::ReadResult::fault);
  hal.clock.sleep_until_ns(kNsPerSecond * 43 / 10);
  CHECK(hal.drive.read_odometry(odometry) == sae::hal::ReadResult::new_data);

  const auto info = hal.stereo.info();
  CHECK(info.intrinsics.width_px == 320);
  CHECK(info.intrinsics.height_px == 240);
  CHECK(info.baseline_m == 0.06);
  CHECK(info.frame_rate_hz == 10.0);
  // fx = 160 / tan(35 deg) = 228.5 px
  CHECK(info.intrinsics.fx_px == Approx(160.0 / std::tan(35.0 * sae::kPi / 180.0)));
}

TEST_CASE(
    "stereo camera: a new pair per capture period, exposure within its range, faults, "
    "deterministic for a seed") {
  World world;
  REQUIRE(generate_home(1, HomeGeneratorOptions{}, world));
  SimOptions options;
  options.faults.stereo_fault = {2.0, 2.5};
  const auto capture = [&](std::uint64_t seed, double at_s, sae::hal::StereoFrame& frame) {
    SimBackend sim;
    REQUIRE(sim.init(world, options, seed));
    sae::hal::Hal hal = sim.hal();
    frame.allocate(hal.stereo.info().intrinsics);
    hal.clock.sleep_until_ns(sae::hal::from_seconds(at_s));
    return hal.stereo.read(frame);
  };
  SimBackend sim;
  REQUIRE(sim.init(world, options, 5));
  sae::hal::Hal hal = sim.hal();
  sae::hal::StereoFrame frame;
  frame.allocate(hal.stereo.info().intrinsics);
  hal.clock.sleep_until_ns(kNsPerSecond * 13 / 10);
  REQUIRE(hal.stereo.read(frame) == sae::hal::ReadResult::new_data);
  CHECK(frame.stamp_ns == kNsPerSecond * 13 / 10);
  CHECK(frame.exposure >= 0.75);
  CHECK(frame.exposure <= 1.25);
  CHECK(frame.left != frame.right);  // the right camera sits 6 cm to the right
  // The next capture is 0.1 s later (10 Hz): nothing new before it.
  CHECK(hal.stereo.read(frame) == sae::hal::ReadResult::no_new_data);
  hal.clock.sleep_until_ns(kNsPerSecond * 135 / 100);
  CHECK(hal.stereo.read(frame) == sae::hal::ReadResult::no_new_data);
  hal.clock.sleep_until_ns(kNsPerSecond * 14 / 10);
  CHECK(hal.stereo.read(frame) == sae::hal::ReadResult::new_data);
  CHECK(sim.stereo_frames_rendered() == 2);
  hal.clock.sleep_until_ns(kNsPerSecond * 22 / 10);
  CHECK(hal.stereo.read(frame) == sae::hal::ReadResult::fault);
  // A frame not allocated to the camera size is refused (a driver error, not a crash).
  sae::hal::StereoFrame wrong;
  hal.clock.sleep_until_ns(kNsPerSecond * 3);
  CHECK(hal.stereo.read(wrong) == sae::hal::ReadResult::fault);

  sae::hal::StereoFrame a, b, c;
  REQUIRE(capture(7, 1.0, a) == sae::hal::ReadResult::new_data);
  REQUIRE(capture(7, 1.0, b) == sae::hal::ReadResult::new_data);
  REQUIRE(capture(8, 1.0, c) == sae::hal::ReadResult::new_data);
  CHECK(a.left == b.left);
  CHECK(a.right == b.right);
  CHECK(a.left != c.left);  // another seed: other sensor noise and exposure

  options.stereo.enabled = false;
  sae::hal::StereoFrame off;
  CHECK(capture(7, 1.0, off) == sae::hal::ReadResult::no_new_data);
}

TEST_CASE("init and options: bad values are reported by name") {
  SimOptions options;
  options.robot.footprint_radius_m = -1.0;
  options.depth.max_range_m = 0.1;
  options.imu.queue_capacity = 0;
  const auto status = options.validate();
  REQUIRE_FALSE(status.is_ok());
  CHECK(status.message().find("robot.footprint_radius_m") != std::string::npos);
  CHECK(status.message().find("depth.max_range_m") != std::string::npos);
  CHECK(status.message().find("imu.queue_capacity") != std::string::npos);
  SimBackend sim;
  CHECK_FALSE(sim.init(open_room(), options, 1).is_ok());
  // Start too close to a wall.
  World world = sae::sim::make_rectangle_room(4.0, 4.0, 0.05, 0.1);
  world.start = {0.1, 2.0, 0.0};
  const auto start_status = sim.init(world, SimOptions{}, 1);
  REQUIRE_FALSE(start_status.is_ok());
  CHECK(start_status.message().find("clearance") != std::string::npos);
  // Before a successful init the devices report faults instead of crashing.
  SimBackend fresh;
  sae::hal::WheelOdometry odometry;
  CHECK(fresh.hal().drive.read_odometry(odometry) == sae::hal::ReadResult::fault);
  CHECK(SimBackend::bytes_required(SimOptions{}, world) > 0u);
}

TEST_CASE("teleport: the robot is set down at rest where asked, unseen by the encoders") {
  SimBackend sim;
  REQUIRE(init_small_room(sim));
  auto hal = sim.hal();
  drive(sim, 0.3, 0.0, 1.0);
  sae::hal::WheelOdometry before;
  REQUIRE(hal.drive.read_odometry(before) == sae::hal::ReadResult::new_data);
  REQUIRE(sim.teleport({1.0, 3.0, 4.0}).is_ok());
  CHECK(sim.true_pose().x == 1.0);
  CHECK(sim.true_pose().y == 3.0);
  CHECK(sim.true_pose().yaw == Approx(4.0 - 2.0 * sae::kPi));  // wrapped
  CHECK(sim.true_speed_m_s() == 0.0);
  sim.advance_to(sim.now_ns() + sae::hal::from_seconds(0.1));
  sae::hal::WheelOdometry after;
  REQUIRE(hal.drive.read_odometry(after) == sae::hal::ReadResult::new_data);
  CHECK(after.left_wheel_m == before.left_wheel_m);  // a kidnapping: no wheel turned
  CHECK(after.right_wheel_m == before.right_wheel_m);
  // Into the wall (footprint 0.17 m from x = 0), or not a number: refused, pose unchanged.
  CHECK_FALSE(sim.teleport({0.1, 2.0, 0.0}).is_ok());
  CHECK_FALSE(sim.teleport({std::nan(""), 2.0, 0.0}).is_ok());
  CHECK(sim.true_pose().x == 1.0);
}
