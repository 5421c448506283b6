// The odometry calibrator on scans ray-cast by hand: a room of line segments, a 60-degree scan of
// 160 beams, odometry made from the true path with known wheel and gyro scale errors.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <vector>

#include "algos/estimation/dead_reckoning.hpp"
#include "algos/estimation/odometry_calibrator.hpp"
#include "tests/dead_reckoning_cases.hpp"

using namespace sae;
using namespace sae::algos;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr std::size_t kBeams = 160;
constexpr double kWheelBase = 0.23;

struct Segment {
  double x0, y0, x1, y1;
};

// Beam bearings like the simulator's depth camera: +30 degrees (left) down to -30 (right).
std::vector<double> bearings() {
  std::vector<double> b(kBeams);
  const double fx = 80.0 / std::tan(kPi / 6.0);
  for (std::size_t u = 0; u < kBeams; ++u) b[u] = std::atan2(80.0 - (u + 0.5), fx);
  return b;
}

// A deterministic normal draw (Box-Muller on a 64-bit LCG), so the test needs no library RNG.
struct Noise {
  std::uint64_t state = 12345;
  double uniform() {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return (static_cast<double>(state >> 11) + 0.5) / 9007199254740992.0;
  }
  double normal() {
    const double u = uniform(), v = uniform();
    return std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * kPi * v);
  }
};

// Ranges along each beam from `pose` (sensor at the base centre) to the nearest segment, 0 beyond
// 4 m, with range noise of sigma_m.
void cast(const std::vector<Segment>& room, const Pose2& pose, const std::vector<double>& bearing,
          double sigma_m, Noise& noise, float* ranges) {
  for (std::size_t b = 0; b < kBeams; ++b) {
    const double angle = pose.yaw + bearing[b];
    const double dx = std::cos(angle), dy = std::sin(angle);
    double best = 1e9;
    for (const Segment& s : room) {
      const double ex = s.x1 - s.x0, ey = s.y1 - s.y0;
      const double denominator = dx * ey - dy * ex;
      if (std::fabs(denominator) < 1e-12) continue;
      const double wx = s.x0 - pose.x, wy = s.y0 - pose.y;
      const double t = (wx * ey - wy * ex) / denominator;
      const double u = (wx * dy - wy * dx) / denominator;
      if (t > 0.0 && u >= 0.0 && u <= 1.0 && t < best) best = t;
    }
    // Depth z with the simulator's noise model (sigma 0.005 + 0.01 z^2 per pixel), the median of
    // five rows, back to a range along the beam.
    const double cosine = std::cos(bearing[b]);
    const double z = best * cosine;
    double rows[5];
    for (double& r : rows) r = z + sigma_m * (0.5 + z * z) * noise.normal();
    std::sort(rows, rows + 5);
    const double range = rows[2] / cosine;
    ranges[b] = z <= 4.0 && range >= 0.2 && range <= 4.0 ? static_cast<float>(range) : 0.0f;
  }
}

// Drives a path of (distance, turn) legs in small steps; the raw odometry sees each wheel's travel
// times its scale and the gyro turn times its scale. A keyframe (scan + raw odometry) every 0.3 m
// or 15 degrees, after which the calibrator gets ticks until it is idle.
struct Drive {
  std::vector<Segment> room;
  double left_scale = 1.0, right_scale = 1.0, track_scale = 1.0, gyro_scale = 1.0;
  double range_sigma_m = 0.01;
  Pose2 truth;
  Pose2 raw;
  double raw_left = 0.0, raw_right = 0.0, raw_distance = 0.0;
  Pose2 last_keyframe;
  bool first = true;
  std::vector<double> bearing = bearings();
  Noise noise;
  std::uint64_t max_step_work = 0;
  std::size_t max_ticks_per_keyframe = 0;
  double distance_true_m = 0.0;

  std::vector<Pose2> keyframe_truth;        // true pose of each keyframe, in order
  std::vector<ScanConstraint> constraints;  // every constraint offered, taken when it came

  void keyframe(OdometryCalibrator& calibrator) {
    float ranges[kBeams];
    cast(room, truth, bearing, range_sigma_m, noise, ranges);
    keyframe_truth.push_back(truth);
    calibrator.add_keyframe(ranges, raw, raw_left, raw_right, raw_distance);
    std::size_t ticks = 0;
    do {
      max_step_work = std::max(max_step_work, calibrator.step());
      ++ticks;
      ScanConstraint c;
      if (calibrator.take_constraint(c)) constraints.push_back(c);
    } while (calibrator.busy());
    max_ticks_per_keyframe = std::max(max_ticks_per_keyframe, ticks);
    last_keyframe = truth;
    first = false;
  }
  void leg(OdometryCalibrator& calibrator, double distance_m, double turn_rad) {
    const int steps =
        static_cast<int>(std::ceil((std::fabs(distance_m) + std::fabs(turn_rad)) / 0.01));
    for (int i = 0; i < steps; ++i) {
      const double ds = distance_m / steps, dtheta = turn_rad / steps;
      const double half = 0.5 * kWheelBase * track_scale;
      const double dl = (ds - dtheta * half) * left_scale;
      const double dr = (ds + dtheta * half) * right_scale;
      const double mid = truth.yaw + 0.5 * dtheta;
      truth.x += ds * std::cos(mid);
      truth.y += ds * std::sin(mid);
      truth.yaw = wrap_angle(truth.yaw + dtheta);
      distance_true_m += std::fabs(ds);
      const double raw_turn = dtheta * gyro_scale;
      const double raw_step = 0.5 * (dl + dr);
      const double raw_mid = raw.yaw + 0.5 * raw_turn;
      raw.x += raw_step * std::cos(raw_mid);
      raw.y += raw_step * std::sin(raw_mid);
      raw.yaw = wrap_angle(raw.yaw + raw_turn);
      raw_left += dl;
      raw_right += dr;
      raw_distance += std::fabs(raw_step);
      const Pose2 moved = last_keyframe.between(truth);
      if (first || std::hypot(moved.x, moved.y) >= 0.3 || std::fabs(moved.yaw) >= 0.26)
        keyframe(calibrator);
    }
  }
};

// A 6 x 4 m room with a pillar and a cupboard, so every view holds walls of two directions.
std::vector<Segment> room() {
  return {{0, 0, 6, 0},         {6, 0, 6, 4},         {6, 4, 0, 4},         {0, 4, 0, 0},
          {2.8, 1.8, 3.2, 1.8}, {3.2, 1.8, 3.2, 2.2}, {3.2, 2.2, 2.8, 2.2}, {2.8, 2.2, 2.8, 1.8},
          {5.0, 3.6, 5.6, 3.6}, {5.0, 3.6, 5.0, 4.0}};
}

OdometryCalibrator configured(OdometryCalibrationOptions options = {}) {
  options.enabled = true;
  OdometryCalibrator calibrator;
  const std::vector<double> b = bearings();
  REQUIRE(calibrator.configure(options, kBeams, b.data(), Pose2{}, kWheelBase));
  return calibrator;
}

// Laps of a 3.6 x 1.6 m rectangle inside the room, anticlockwise, from (1.2, 1.2).
// A drive round room() with both wheels reading `wheel_scale` times the true distance and the
// gyro `gyro_scale` times the true rate.
Drive room_drive(double wheel_scale, double gyro_scale = 1.0) {
  Drive drive;
  drive.room = room();
  drive.left_scale = drive.right_scale = wheel_scale;
  drive.gyro_scale = gyro_scale;
  return drive;
}

void laps(Drive& drive, OdometryCalibrator& calibrator, int count, bool from_start = true) {
  if (from_start) {
    drive.truth = {1.2, 1.2, 0.0};
    drive.keyframe(calibrator);
  }
  for (int lap = 0; lap < count; ++lap) {
    drive.leg(calibrator, 3.6, 0.0);
    drive.leg(calibrator, 0.0, kPi / 2);
    drive.leg(calibrator, 1.6, 0.0);
    drive.leg(calibrator, 0.0, kPi / 2);
    drive.leg(calibrator, 3.6, 0.0);
    drive.leg(calibrator, 0.0, kPi / 2);
    drive.leg(calibrator, 1.6, 0.0);
    drive.leg(calibrator, 0.0, kPi / 2);
  }
}

}  // namespace

TEST_CASE("odometry calibrator: a wheel scale of +1.58 % is found within 0.3 % after 30 m") {
  OdometryCalibrator calibrator = configured();
  Drive drive = room_drive(1.0158);
  laps(drive, calibrator, 3);  // 3 x 10.4 m
  REQUIRE(drive.distance_true_m >= 30.0);
  const OdometryCalibration e = calibrator.estimate();
  const double mean = 0.5 * (e.left_wheel_scale + e.right_wheel_scale);
  INFO("estimate " << mean << " sigma " << calibrator.distance_scale_sigma() << " updates "
                   << calibrator.distance_updates() << " outliers " << calibrator.outliers());
  CHECK(std::fabs(mean / 1.0158 - 1.0) <= 0.003);
  CHECK(calibrator.distance_updates() >= 50);
  // Its sigma is below apply_sigma (0.15 %, 2 sigma inside the target), so it is applied: the
  // dead reckoning gets the estimate; converged (the same sigma) within the 30 m.
  CHECK(calibrator.distance_scale_sigma() < 0.0015);
  CHECK(calibrator.calibration().left_wheel_scale == Approx(e.left_wheel_scale));
  CHECK(calibrator.distance_m_at_first_converged() > 10.0);
  CHECK(calibrator.distance_m_at_first_converged() <= drive.raw_distance);
  // Two laps more: still on target.
  laps(drive, calibrator, 2, false);
  const OdometryCalibration later = calibrator.estimate();
  CHECK(std::fabs(0.5 * (later.left_wheel_scale + later.right_wheel_scale) / 1.0158 - 1.0) <=
        0.003);
  // Bounded work: a match is spread over ticks (15 iterations, 5 per tick), each slice at most
  // iterations_per_tick x beams x (2 x search_beams + 2) associations plus the set-up.
  CHECK(drive.max_ticks_per_keyframe <= 3);
  CHECK(drive.max_step_work <= 5 * kBeams * 8 + 2 * kBeams);
}

TEST_CASE("odometry calibrator: a wheel scale of -0.92 % and a gyro scale of +0.5 %") {
  OdometryCalibrator calibrator = configured();
  Drive drive = room_drive(0.9908, 1.005);
  laps(drive, calibrator, 3);
  const OdometryCalibration e = calibrator.estimate();
  const double mean = 0.5 * (e.left_wheel_scale + e.right_wheel_scale);
  INFO("wheel " << mean << " gyro " << e.gyro_scale << " gyro updates "
                << calibrator.gyro_updates());
  CHECK(std::fabs(mean / 0.9908 - 1.0) <= 0.003);
  CHECK(calibrator.gyro_updates() >= 10);
  // The gyro scale from the scan-matched turns is biased on these noisy scans (about 1 %), so it
  // is reported, not applied (apply_gyro_scale is off by default).
  CHECK(std::fabs(e.gyro_scale / 1.005 - 1.0) <= 0.02);
  CHECK(calibrator.calibration().gyro_scale == 1.0);
}

TEST_CASE("odometry calibrator: separate left and right scales and the track width") {
  OdometryCalibrator calibrator = configured();
  Drive drive;
  drive.room = room();
  drive.left_scale = 1.006;
  drive.right_scale = 1.012;
  drive.track_scale = 1.02;
  laps(drive, calibrator, 3);
  const OdometryCalibration e = calibrator.estimate();
  INFO("left " << e.left_wheel_scale << " right " << e.right_wheel_scale << " track "
               << e.track_width_scale);
  CHECK(e.left_wheel_scale == Approx(1.006).epsilon(0.002));
  CHECK(e.right_wheel_scale == Approx(1.012).epsilon(0.002));
  CHECK(e.track_width_scale == Approx(1.02).epsilon(0.003));
  CHECK(calibrator.wheel_updates() >= 50);
}

TEST_CASE("odometry calibrator: a corridor seen along its axis gives no update along it") {
  // Two walls 1.2 m apart, 40 m long: every normal is across the corridor.
  OdometryCalibrator calibrator = configured();
  Drive drive;
  drive.room = {{-1, -0.6, 40, -0.6}, {-1, 0.6, 40, 0.6}};
  drive.left_scale = drive.right_scale = 1.0158;
  drive.truth = {0.0, 0.0, 0.0};
  drive.keyframe(calibrator);
  drive.leg(calibrator, 10.0, 0.0);
  CHECK(calibrator.matches() >= 20);
  CHECK(calibrator.degenerate_directions() >= calibrator.matches());
  // The kept information has nothing along the axis (x).
  CHECK(calibrator.last_information_xx() ==
        Approx(0.0).margin(1e-6 * calibrator.last_information_yy()));
  CHECK(calibrator.distance_updates() == 0);
  CHECK(calibrator.estimate().left_wheel_scale == 1.0);
  CHECK(calibrator.calibration().left_wheel_scale == 1.0);
}

TEST_CASE("odometry calibrator: a wall ahead constrains the forward motion") {
  OdometryCalibrator calibrator = configured();
  Drive drive;
  drive.room = {{3.0, -3.0, 3.0, 3.0}};
  drive.range_sigma_m = 0.0;
  drive.truth = {0.0, 0.0, 0.0};
  drive.keyframe(calibrator);
  drive.leg(calibrator, 0.61, 0.0);
  REQUIRE(calibrator.matches() >= 1);
  // One wall: x is held, y (along the wall) and the coupled rotation are not.
  CHECK(calibrator.last_information_xx() > 0.0);
  CHECK(calibrator.last_match().x == Approx(0.6).margin(1e-3));
}

TEST_CASE("dead reckoning applies the calibration to new motion and keeps the raw pose") {
  DeadReckoningOptions o = test::by_hand_dead_reckoning();
  DeadReckoning dr;
  REQUIRE(dr.configure(o));
  dr.update({0, 0.0, 0.0}, true, nullptr, 0);
  OdometryCalibration c;
  c.left_wheel_scale = 1.02;
  c.right_wheel_scale = 1.02;
  dr.set_calibration(c);
  dr.update({hal::from_seconds(1.0), 1.02, 1.02}, true, nullptr, 0);
  CHECK(dr.pose().x == Approx(1.0));
  CHECK(dr.raw_pose().x == Approx(1.02));
  CHECK(dr.raw_distance_m() == Approx(1.02));
  CHECK(dr.raw_left_wheel_m() == 1.02);
  // Encoder turn: right 0.1 m more than left on a track 1.25 x the nominal: (0.1 / 1.02) / 0.25.
  c.track_width_scale = 1.25;
  dr.set_calibration(c);
  dr.update({hal::from_seconds(2.0), 1.02, 1.12}, true, nullptr, 0);
  CHECK(dr.pose().yaw == Approx((0.1 / 1.02) / 0.25));
  CHECK(dr.raw_pose().yaw == Approx(0.1 / 0.2));
}

// The translation information of a constraint with the rotation marginalised out, as its two
// eigenvalues (strong first, 1/m^2) and the strong direction.
struct Marginal {
  double strong = 0.0, weak = 0.0;
  double direction[2] = {1.0, 0.0};
};
Marginal marginal_translation(const double* I) {
  const double a = I[0] - I[2] * I[6] / I[8], b = I[1] - I[2] * I[7] / I[8],
               d = I[4] - I[5] * I[7] / I[8];
  const double mean = 0.5 * (a + d), radius = std::sqrt(0.25 * (a - d) * (a - d) + b * b);
  Marginal m;
  m.strong = mean + radius;
  m.weak = mean - radius;
  double x = b, y = m.strong - a;
  if (std::fabs(m.strong - d) > std::fabs(y)) x = m.strong - d, y = b;
  const double n = std::hypot(x, y);
  if (n > 0.0) m.direction[0] = x / n, m.direction[1] = y / n;
  return m;
}

TEST_CASE(
    "odometry calibrator: scan constraints hold the true relative pose within their information") {
  OdometryCalibrator calibrator = configured();
  Drive drive = room_drive(1.0158, 1.005);
  laps(drive, calibrator, 2);
  REQUIRE(calibrator.matches() >= 40);
  CHECK(drive.constraints.size() == calibrator.constraints());
  CHECK(calibrator.constraints() >= calibrator.matches() / 2);
  double chi2_sum = 0.0;
  std::size_t well_constrained = 0;
  for (const ScanConstraint& c : drive.constraints) {
    REQUIRE(c.reference < c.current);
    REQUIRE(c.current < drive.keyframe_truth.size());
    REQUIRE(c.current - c.reference <= 5);  // max_reference_back
    const Pose2 truth = drive.keyframe_truth[c.reference].between(drive.keyframe_truth[c.current]);
    const double e[3] = {c.measurement.x - truth.x, c.measurement.y - truth.y,
                         wrap_angle(c.measurement.yaw - truth.yaw)};
    const double* I = c.information;
    // Exactly symmetric and positive definite (Sylvester's criterion).
    CHECK(I[1] == I[3]);
    CHECK(I[2] == I[6]);
    CHECK(I[5] == I[7]);
    CHECK(I[0] > 0.0);
    CHECK(I[0] * I[4] - I[1] * I[3] > 0.0);
    const double det = I[0] * (I[4] * I[8] - I[5] * I[7]) - I[1] * (I[3] * I[8] - I[5] * I[6]) +
                       I[2] * (I[3] * I[7] - I[4] * I[6]);
    CHECK(det > 0.0);
    // Centimetre-level along what the match constrains, far inside the odometry's own error over
    // the interval (1.58 % of up to 1.5 m is 2.4 cm, before the gyro's 0.5 %); a direction the
    // scan leaves open holds at most the floor of information (sigma 1 m).
    // Along the strong direction a few centimetres at most: under the odometry's own error over
    // the interval (1.58 % of up to 1.5 m is 2.4 cm, before the gyro's 0.5 %). Views of one wall
    // leave the rotation and the other direction coupled, so the rest is judged by the chi2.
    const Marginal m = marginal_translation(I);
    CHECK(std::fabs(e[0] * m.direction[0] + e[1] * m.direction[1]) < 0.025);
    if (m.weak > 1.0 + 1e-6) ++well_constrained;
    double chi2 = 0.0;
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) chi2 += e[r] * I[3 * r + k] * e[k];
    // No gross error: beyond 16.3 a 3-dof chi2 falls with probability 0.001.
    CHECK(chi2 < 16.3);
    chi2_sum += chi2;
  }
  // Consistent information: the error's chi2 averages near the 3 degrees of freedom it would
  // with exact information (the inflation makes it smaller, correlated range noise larger); an
  // information 10 times too confident would put it near 30.
  const double chi2_mean = chi2_sum / static_cast<double>(drive.constraints.size());
  INFO("constraints " << drive.constraints.size() << " of " << calibrator.matches() << " matches, "
                      << well_constrained << " in both directions, mean chi2 " << chi2_mean);
  CHECK(chi2_mean < 9.0);
}

TEST_CASE("odometry calibrator: one wall's constraint holds the distance to it, not along it") {
  {
    // Driving at a wall 3 m ahead: x (toward it) and the rotation are measured, y is not.
    OdometryCalibrator calibrator = configured();
    Drive drive;
    drive.room = {{3.0, -3.0, 3.0, 3.0}};
    drive.left_scale = drive.right_scale = 1.0158;
    drive.truth = {0.0, 0.0, 0.0};
    drive.keyframe(calibrator);
    drive.leg(calibrator, 2.0, 0.0);
    REQUIRE(calibrator.matches() >= 5);
    REQUIRE(drive.constraints.size() >= 5);
    for (const ScanConstraint& c : drive.constraints) {
      const Marginal m = marginal_translation(c.information);
      // Toward the wall (x, within 8 degrees) the strong direction, sigma under 3 cm; along it
      // the floor, 1 / (1 m)^2. The distance within 4 of its own sigmas.
      CHECK(std::fabs(m.direction[0]) > 0.99);
      CHECK(m.weak == Approx(1.0).epsilon(1e-6));
      CHECK(m.strong > 1.0 / (0.03 * 0.03));
      const Pose2 truth =
          drive.keyframe_truth[c.reference].between(drive.keyframe_truth[c.current]);
      CHECK(std::fabs(c.measurement.x - truth.x) < 4.0 / std::sqrt(m.strong));
    }
  }
  {
    // A gate of zero: every match moved the guess (the wheels are 1.58 % long), none is offered.
    OdometryCalibrationOptions options;
    options.constraint_max_correction_m = 0.0;
    OdometryCalibrator calibrator = configured(options);
    Drive drive;
    drive.room = room();
    drive.left_scale = drive.right_scale = 1.0158;
    laps(drive, calibrator, 1);
    CHECK(calibrator.matches() >= 20);
    CHECK(calibrator.constraints() == 0);
  }
}
