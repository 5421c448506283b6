// Online odometry calibration: each keyframe's scan matched to an earlier one by point-to-line
// ICP in slices, the match's degeneracy test, and the filter that estimates the wheel scales,
// track width and gyro scale from the matches. Over 600 lines on purpose: every part is a member
// of the one OdometryCalibrator and shares its reserved scan slots and match state.
#include "algos/estimation/odometry_calibrator.hpp"

#include <cmath>

#include "hal/support/declared_ranges.hpp"
#include "hal/support/deterministic_math.hpp"

namespace sae::algos {

namespace {

// Solves the 3x3 system A x = b by Gaussian elimination with partial pivoting; false if singular.
bool solve3(const double* a_in, const double* b_in, double* x) {
  double a[3][4];
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) a[r][c] = a_in[3 * r + c];
    a[r][3] = b_in[r];
  }
  for (int col = 0; col < 3; ++col) {
    int pivot = col;
    for (int r = col + 1; r < 3; ++r)
      if (std::fabs(a[r][col]) > std::fabs(a[pivot][col])) pivot = r;
    if (!(std::fabs(a[pivot][col]) > 1e-12)) return false;
    if (pivot != col)
      for (int c = 0; c < 4; ++c) {
        const double t = a[col][c];
        a[col][c] = a[pivot][c];
        a[pivot][c] = t;
      }
    for (int r = col + 1; r < 3; ++r) {
      const double f = a[r][col] / a[col][col];
      for (int c = col; c < 4; ++c) a[r][c] -= f * a[col][c];
    }
  }
  for (int r = 2; r >= 0; --r) {
    double sum = a[r][3];
    for (int c = r + 1; c < 3; ++c) sum -= a[r][c] * x[c];
    x[r] = sum / a[r][r];
  }
  return true;
}

// Eigen-decomposition of the symmetric 2x2 [[a, b], [b, d]]: values l0 >= l1, unit vectors.
void eigen2(double a, double b, double d, double* l, double* v0, double* v1) {
  const double mean = 0.5 * (a + d);
  const double half = 0.5 * (a - d);
  const double radius = std::sqrt(half * half + b * b);
  l[0] = mean + radius;
  l[1] = mean - radius;
  if (radius <= 1e-15 * (std::fabs(mean) + 1e-300)) {
    v0[0] = 1.0, v0[1] = 0.0;
  } else {
    // (b, l0 - a) or (l0 - d, b): take the better conditioned.
    double x = b, y = l[0] - a;
    if (std::fabs(l[0] - d) > std::fabs(y)) {
      x = l[0] - d;
      y = b;
    }
    const double n = std::sqrt(x * x + y * y);
    v0[0] = x / n, v0[1] = y / n;
  }
  v1[0] = -v0[1], v1[1] = v0[0];
}

// The rotation's information with the translation marginalised out (the Schur complement of
// the translation block of the row-major 3x3 `h`), for a translation block of determinant
// `det` (> 0).
double rotation_information(const double* h, double det) {
  return h[8] - (h[2] * (h[4] * h[2] - h[1] * h[5]) + h[5] * (h[0] * h[5] - h[1] * h[2])) / det;
}

// One scalar Kalman update with outlier gating; false when the innovation is rejected.
bool scalar_update(double& x, double& p, double z, double r, double gate_sigma) {
  const double innovation = z - x;
  const double s = p + r;
  if (innovation * innovation > gate_sigma * gate_sigma * s) return false;
  const double k = p / s;
  x += k * innovation;
  p *= (1.0 - k);
  return true;
}

}  // namespace

Status OdometryCalibrationOptions::validate() const {
  ValidationReport report("odometry calibration");
  check_declared_ranges(*this, report, "odometry_calibration");
  report.require_range("odometry_calibration.min_correspondence_m", min_correspondence_m, 0.005,
                       max_correspondence_m, "m");
  return report.status();
}

std::size_t OdometryCalibrator::bytes_required(const OdometryCalibrationOptions& options,
                                               std::size_t beams) {
  const std::size_t slots = options.max_reference_back + 2;
  return beams * sizeof(double) + slots * beams * sizeof(float) + slots * sizeof(Record) +
         2 * beams * sizeof(Point);
}

Status OdometryCalibrator::configure(const OdometryCalibrationOptions& options, std::size_t beams,
                                     const double* bearings_rad, const Pose2& mount,
                                     double wheel_base_m) {
  const Status valid = options.validate();
  if (!valid) return valid;
  if (beams < 2 || bearings_rad == nullptr)
    return Status::error("odometry calibration: the depth scan needs at least 2 beams");
  if (!(wheel_base_m > 0.0))
    return Status::error("odometry calibration: the wheel base must be positive");
  *this = OdometryCalibrator();
  options_ = options;
  beams_ = beams;
  slots_ = options.max_reference_back + 2;
  bearing_rad_.reserve_capacity(beams);
  for (std::size_t b = 0; b < beams; ++b) bearing_rad_.push_back(bearings_rad[b]);
  descending_bearings_ = bearings_rad[0] > bearings_rad[beams - 1];
  ranges_.reserve_capacity(slots_ * beams);
  ranges_.resize(slots_ * beams, 0.0f);
  records_.reserve_capacity(slots_);
  records_.resize(slots_);
  reference_points_.reserve_capacity(beams);
  reference_points_.resize(beams);
  current_points_.reserve_capacity(beams);
  current_points_.resize(beams);
  mount_ = mount;
  wheel_base_m_ = wheel_base_m;
  distance_p_ = options.prior_scale_sigma * options.prior_scale_sigma;
  gyro_p_ = distance_p_;
  wheel_x_[0] = wheel_base_m;
  wheel_x_[1] = 0.0;
  const double track_sigma = options.prior_track_width_sigma * wheel_base_m;
  wheel_p_[0] = track_sigma * track_sigma;
  wheel_p_[1] = 0.0;
  wheel_p_[2] = options.prior_scale_sigma * options.prior_scale_sigma;
  return Status::ok();
}

void OdometryCalibrator::add_keyframe(const float* ranges_m, const Pose2& raw_pose,
                                      double raw_left_m, double raw_right_m,
                                      double raw_distance_m) {
  if (!options_.enabled || beams_ == 0) return;
  const std::uint64_t sequence = next_sequence_++;
  const std::size_t s = slot(sequence);
  // The ring holds two more keyframes than a match can reach back, so a keyframe arriving during
  // a match overwrites neither of its scans unless two arrive before it ends.
  if (matching_ && (s == slot(current_) || s == slot(reference_))) {
    matching_ = false;
    ++keyframes_skipped_;
  }
  for (std::size_t b = 0; b < beams_; ++b) ranges_[s * beams_ + b] = ranges_m[b];
  Record& r = records_[s];
  r.raw_pose = raw_pose;
  r.raw_left_m = raw_left_m;
  r.raw_right_m = raw_right_m;
  r.raw_distance_m = raw_distance_m;
  r.sequence = sequence;
  if (sequence > 0) update_wheels(records_[slot(sequence - 1)], r);
}

void OdometryCalibrator::points_of(std::size_t slot_index, Point* out, bool with_normals) const {
  const float* ranges = ranges_.data() + slot_index * beams_;
  for (std::size_t b = 0; b < beams_; ++b) {
    Point& p = out[b];
    p = Point{};
    const double range = ranges[b];
    if (!(range > 0.0) || !std::isfinite(range) || range > options_.max_range_m) continue;
    const double sigma =
        options_.point_sigma_m + options_.point_sigma_quadratic_per_m * range * range;
    p.information = 1.0 / (sigma * sigma);
    const CosSin cs = cos_sin(bearing_rad_[b]);
    const Point2 base = mount_.transform(Point2{range * cs.cos, range * cs.sin});
    p.x = base.x;
    p.y = base.y;
    p.valid = true;
  }
  if (!with_normals) return;
  const double gap2 = options_.normal_gap_m * options_.normal_gap_m;
  const std::size_t k = options_.normal_beams;
  for (std::size_t b = 0; b < beams_; ++b) {
    if (!out[b].valid) continue;
    const std::size_t first = b > k ? b - k : 0;
    const std::size_t last = b + k < beams_ ? b + k : beams_ - 1;
    double sx = 0.0, sy = 0.0;
    std::size_t n = 0;
    for (std::size_t i = first; i <= last; ++i) {
      if (!out[i].valid) continue;
      const double dx = out[i].x - out[b].x, dy = out[i].y - out[b].y;
      if (dx * dx + dy * dy > gap2) continue;
      sx += dx;
      sy += dy;
      ++n;
    }
    if (n < 4) continue;
    const double mx = sx / static_cast<double>(n), my = sy / static_cast<double>(n);
    double cxx = 0.0, cxy = 0.0, cyy = 0.0;
    for (std::size_t i = first; i <= last; ++i) {
      if (!out[i].valid) continue;
      const double dx = out[i].x - out[b].x, dy = out[i].y - out[b].y;
      if (dx * dx + dy * dy > gap2) continue;
      cxx += (dx - mx) * (dx - mx);
      cxy += (dx - mx) * (dy - my);
      cyy += (dy - my) * (dy - my);
    }
    double l[2], along[2], across[2];
    eigen2(cxx, cxy, cyy, l, along, across);
    if (!(l[0] > 0.0) || l[1] > options_.max_normal_spread * options_.max_normal_spread * l[0])
      continue;
    out[b].nx = across[0];
    out[b].ny = across[1];
    out[b].lx = out[b].x + mx;
    out[b].ly = out[b].y + my;
    // The weight from the fitted line's range, so that it does not depend on this point's noise.
    const Point2 sensor = mount_.inverse().transform(Point2{out[b].lx, out[b].ly});
    const double range = length(sensor.x, sensor.y);
    const double sigma =
        options_.point_sigma_m + options_.point_sigma_quadratic_per_m * range * range;
    out[b].information = 1.0 / (sigma * sigma);
  }
}

std::size_t OdometryCalibrator::beam_of(double bearing_rad) const {
  // Binary search for the beam nearest the bearing (bearings are monotonic across the image).
  std::size_t lo = 0, hi = beams_ - 1;
  while (hi - lo > 1) {
    const std::size_t mid = lo + (hi - lo) / 2;
    const bool past =
        descending_bearings_ ? bearing_rad_[mid] < bearing_rad : bearing_rad_[mid] > bearing_rad;
    if (past)
      hi = mid;
    else
      lo = mid;
  }
  return std::fabs(bearing_rad_[lo] - bearing_rad) <= std::fabs(bearing_rad_[hi] - bearing_rad)
             ? lo
             : hi;
}

void OdometryCalibrator::begin_match() {
  const std::uint64_t latest = next_sequence_ - 1;
  if (latest > matched_up_to_) keyframes_skipped_ += latest - matched_up_to_;
  matched_up_to_ = latest + 1;
  if (latest == 0) return;
  const Record& current = records_[slot(latest)];
  const std::size_t back_limit = static_cast<std::size_t>(
      latest < options_.max_reference_back ? latest : options_.max_reference_back);
  for (std::size_t back = back_limit; back >= 1; --back) {
    const std::uint64_t candidate = latest - back;
    const Record& reference = records_[slot(candidate)];
    const Pose2 delta = reference.raw_pose.between(current.raw_pose);
    if (std::fabs(delta.yaw) > options_.max_reference_turn_rad ||
        length(delta.x, delta.y) > options_.max_reference_distance_m)
      continue;
    matching_ = true;
    current_ = latest;
    reference_ = candidate;
    raw_delta_ = delta;
    estimate_ = {delta.x * distance_c_, delta.y * distance_c_, delta.yaw * gyro_c_};
    match_guess_ = estimate_;
    iteration_ = 0;
    points_of(slot(reference_), reference_points_.data(), true);
    points_of(slot(current_), current_points_.data(), false);
    return;
  }
}

std::uint64_t OdometryCalibrator::iterate(double gate_m) {
  for (double& h : hessian_) h = 0.0;
  for (double& g : gradient_) g = 0.0;
  residual_sum_ = 0.0;
  weight_sum_ = 0.0;
  inliers_ = 0;
  std::uint64_t work = 0;
  const CosSin rot = cos_sin(estimate_.yaw);
  const Pose2 sensor_from_base = mount_.inverse();
  const double gate2 = gate_m * gate_m;
  const double huber_sigmas = 2.0;
  const std::size_t w = options_.search_beams;
  for (std::size_t b = 0; b < beams_; ++b) {
    const Point& q = current_points_[b];
    if (!q.valid) continue;
    const double ox = rot.cos * q.x - rot.sin * q.y;
    const double oy = rot.sin * q.x + rot.cos * q.y;
    const double x = ox + estimate_.x, y = oy + estimate_.y;
    const Point2 s = sensor_from_base.transform(Point2{x, y});
    ++work;
    if (!(s.x > 0.0)) continue;
    const std::size_t centre = beam_of(atan2(s.y, s.x));
    const std::size_t first = centre > w ? centre - w : 0;
    const std::size_t last = centre + w < beams_ ? centre + w : beams_ - 1;
    double best = gate2;
    std::size_t match = beams_;
    for (std::size_t r = first; r <= last; ++r) {
      ++work;
      const Point& p = reference_points_[r];
      if (!p.valid || (p.nx == 0.0 && p.ny == 0.0)) continue;
      const double dx = x - p.x, dy = y - p.y;
      const double d2 = dx * dx + dy * dy;
      if (d2 < best) {
        best = d2;
        match = r;
      }
    }
    if (match == beams_) continue;
    const Point& p = reference_points_[match];
    // The distance to the fitted line, not to the noisy point itself.
    const double e = p.nx * (x - p.lx) + p.ny * (y - p.ly);
    const double j[3] = {p.nx, p.ny, -p.nx * oy + p.ny * ox};
    // Weighted by the noisier of the two points; Huber on the residual in sigmas.
    const double information = p.information;
    const double normalised = std::fabs(e) * std::sqrt(information);
    const double weight =
        information * (normalised <= huber_sigmas ? 1.0 : huber_sigmas / normalised);
    weight_sum_ += information;
    for (int r = 0; r < 3; ++r) {
      gradient_[r] += weight * j[r] * e;
      for (int c = 0; c < 3; ++c) hessian_[3 * r + c] += weight * j[r] * j[c];
    }
    residual_sum_ += e * e * information;
    ++inliers_;
  }
  return work;
}

std::uint64_t OdometryCalibrator::max_work_units_per_step() const {
  if (!options_.enabled) return 0;
  const auto beams = static_cast<std::uint64_t>(beams_);
  return 2 * beams + static_cast<std::uint64_t>(options_.iterations_per_tick) * beams *
                         (2 * static_cast<std::uint64_t>(options_.search_beams) + 2);
}

std::uint64_t OdometryCalibrator::step() {
  if (!options_.enabled || beams_ == 0) return 0;
  if (!matching_) {
    if (next_sequence_ == 0 || next_sequence_ <= matched_up_to_) return 0;
    begin_match();
    if (!matching_) return beams_;
  }
  std::uint64_t work = 2 * beams_;
  const std::size_t iterations = options_.icp_iterations;
  for (std::size_t n = 0; n < options_.iterations_per_tick && iteration_ < iterations; ++n) {
    const double t = iterations > 1
                         ? static_cast<double>(iteration_) / static_cast<double>(iterations - 1)
                         : 1.0;
    const double gate = options_.max_correspondence_m +
                        (options_.min_correspondence_m - options_.max_correspondence_m) * t;
    work += iterate(gate);
    ++iteration_;
    double delta[3];
    const double minus_gradient[3] = {-gradient_[0], -gradient_[1], -gradient_[2]};
    if (inliers_ < 3 || !solve3(hessian_, minus_gradient, delta)) {
      iteration_ = iterations;  // nothing to solve: finish with what there is
      break;
    }
    estimate_.x += delta[0];
    estimate_.y += delta[1];
    estimate_.yaw = wrap_angle(estimate_.yaw + delta[2]);
    // Converged: the last linearisation holds; later ones would only shrink the gate.
    if (std::fabs(delta[0]) + std::fabs(delta[1]) < 1e-6 && std::fabs(delta[2]) < 1e-6 &&
        iteration_ + 2 < iterations)
      iteration_ = iterations - 1;
  }
  if (iteration_ >= iterations) {
    matching_ = false;
    finish_match();
  }
  return work;
}

void OdometryCalibrator::finish_match() {
  ++matches_;
  const double rms =
      inliers_ > 0 ? std::sqrt(residual_sum_ / static_cast<double>(inliers_)) : 1e300;
  if (inliers_ < options_.min_inliers || rms > options_.max_residual_rms_sigmas) {
    ++matches_rejected_;
    return;
  }
  last_match_ = estimate_;
  last_inliers_ = inliers_;
  const double* h = hessian_;
  // The Hessian is already information (1/sigma^2 weights); inflated since the points' errors
  // are not independent.
  const double sigma2 = options_.measurement_inflation * options_.measurement_inflation;
  // Translation information with the rotation marginalised out (the rotation is estimated too).
  double a = h[0], b = h[1], d = h[4];
  if (h[8] > 1e-12) {
    a -= h[2] * h[2] / h[8];
    b -= h[2] * h[5] / h[8];
    d -= h[5] * h[5] / h[8];
  }
  double l[2], v0[2], v1[2];
  eigen2(a, b, d, l, v0, v1);
  const double threshold = options_.min_direction_share * weight_sum_;
  double info[3] = {0.0, 0.0, 0.0};  // xx, xy, yy of the kept directions, 1/m^2
  const double* vectors[2] = {v0, v1};
  for (int i = 0; i < 2; ++i) {
    if (!(l[i] >= threshold) || !(l[i] > 0.0)) {
      ++degenerate_directions_;
      continue;
    }
    const double* v = vectors[i];
    info[0] += l[i] * v[0] * v[0] / sigma2;
    info[1] += l[i] * v[0] * v[1] / sigma2;
    info[2] += l[i] * v[1] * v[1] / sigma2;
  }
  last_information_[0] = info[0];
  last_information_[1] = info[1];
  last_information_[2] = info[2];
  offer_constraint(l, v1, threshold, sigma2);

  const Record& from = records_[slot(reference_)];
  const Record& to = records_[slot(current_)];
  const double wheel_travel =
      std::fabs(to.raw_left_m - from.raw_left_m) + std::fabs(to.raw_right_m - from.raw_right_m);
  const double slip2 = options_.wheel_slip_sigma_m_per_sqrt_m *
                       options_.wheel_slip_sigma_m_per_sqrt_m * wheel_travel;

  // Distance scale: t_scan = c * t_raw along the kept directions.
  const double tx = raw_delta_.x, ty = raw_delta_.y;
  const double traw = length(tx, ty);
  const double q = tx * (info[0] * tx + info[1] * ty) + ty * (info[1] * tx + info[2] * ty);
  if (traw >= options_.min_interval_distance_m && q > 0.0) {
    const double z = (tx * (info[0] * estimate_.x + info[1] * estimate_.y) +
                      ty * (info[1] * estimate_.x + info[2] * estimate_.y)) /
                     q;
    // The raw translation carries the encoders' slip too (about half the two wheels' variance).
    const double r = 1.0 / q + 0.5 * slip2 / (traw * traw);
    if (scalar_update(distance_c_, distance_p_, z, r, options_.outlier_gate_sigma))
      ++distance_updates_;
    else
      ++outliers_;
    if (distance_at_converged_m_ < 0.0 &&
        std::sqrt(distance_p_) * (1.0 / distance_c_) < options_.converged_sigma)
      distance_at_converged_m_ = to.raw_distance_m;
  }

  // Gyro scale: the rotation is observable apart from the translation only when the normals hold
  // both translation directions.
  const double turn = raw_delta_.yaw;
  double raw_l[2], raw_v0[2], raw_v1[2];
  eigen2(h[0], h[1], h[4], raw_l, raw_v0, raw_v1);
  if (std::fabs(turn) >= options_.min_interval_turn_rad && raw_l[1] >= threshold) {
    // Rotation information with the translation marginalised out.
    const double det = h[0] * h[4] - h[1] * h[1];
    if (det > 1e-12) {
      const double schur = rotation_information(h, det);
      if (schur > 1e-12) {
        const double variance =
            sigma2 / schur + options_.gyro_turn_sigma_rad * options_.gyro_turn_sigma_rad;
        if (scalar_update(gyro_c_, gyro_p_, estimate_.yaw / turn, variance / (turn * turn),
                          options_.outlier_gate_sigma))
          ++gyro_updates_;
        else
          ++outliers_;
      }
    }
  }

  // Apply what has converged.
  if (std::sqrt(distance_p_) < options_.apply_sigma) {
    const OdometryCalibration e = estimate();
    const double mean = 1.0 / distance_c_;
    const bool wheels = wheel_difference_sigma() < options_.apply_sigma;
    applied_.left_wheel_scale = wheels ? e.left_wheel_scale : mean;
    applied_.right_wheel_scale = wheels ? e.right_wheel_scale : mean;
    if (wheels) applied_.track_width_scale = e.track_width_scale;
  }
  if (options_.apply_gyro_scale && std::sqrt(gyro_p_) < options_.apply_sigma)
    applied_.gyro_scale = 1.0 / gyro_c_;
}

void OdometryCalibrator::offer_constraint(const double* l, const double* weak, double threshold,
                                          double sigma2) {
  // l: eigenvalues (strong first) of the translation information with the rotation marginalised
  // out, `weak` the eigenvector of l[1]. No constraint when even the strong direction is below
  // the degeneracy threshold.
  if (!(l[0] >= threshold) || !(l[0] > 0.0)) return;
  double h[9];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) h[3 * r + c] = 0.5 * (hessian_[3 * r + c] + hessian_[3 * c + r]);
  // A weak direction (a corridor seen along its axis) keeps only the floor of information
  // (1 / constraint_degenerate_sigma_m^2 after the inflation): lowering the translation block
  // along an eigenvector of the marginal lowers the marginal along it by as much and leaves the
  // other direction, so the matrix stays positive definite and says next to nothing there.
  const bool weak_kept = l[1] >= threshold;
  if (!weak_kept) {
    const double floor_h =
        sigma2 / (options_.constraint_degenerate_sigma_m * options_.constraint_degenerate_sigma_m);
    const double lower = l[1] - floor_h;
    if (lower > 0.0) {
      h[0] -= lower * weak[0] * weak[0];
      h[1] -= lower * weak[0] * weak[1];
      h[3] -= lower * weak[0] * weak[1];
      h[4] -= lower * weak[1] * weak[1];
    }
  }
  // The rotation must be held apart from the translation: its Schur complement positive.
  const double det = h[0] * h[4] - h[1] * h[1];
  if (!(det > 0.0)) return;
  if (!(rotation_information(h, det) > 1e-12)) return;
  // How far the match moved the guess it started from, along the directions it constrains only:
  // along a weak one ICP may slide freely.
  const Pose2& guess = match_guess_;
  double dx = estimate_.x - guess.x, dy = estimate_.y - guess.y;
  if (!weak_kept) {
    const double along = dx * weak[0] + dy * weak[1];
    dx -= along * weak[0];
    dy -= along * weak[1];
  }
  if (length(dx, dy) > options_.constraint_max_correction_m ||
      std::fabs(wrap_angle(estimate_.yaw - guess.yaw)) > options_.constraint_max_correction_rad)
    return;
  constraint_.reference = reference_;
  constraint_.current = current_;
  constraint_.measurement = estimate_;
  for (int i = 0; i < 9; ++i) constraint_.information[i] = h[i] / sigma2;
  constraint_waiting_ = true;
  ++constraints_;
}

bool OdometryCalibrator::take_constraint(ScanConstraint& out) {
  if (!constraint_waiting_) return false;
  out = constraint_;
  constraint_waiting_ = false;
  return true;
}

void OdometryCalibrator::update_wheels(const Record& from, const Record& to) {
  const double left = to.raw_left_m - from.raw_left_m;
  const double right = to.raw_right_m - from.raw_right_m;
  const double travel = std::fabs(left) + std::fabs(right);
  if (!(travel > 1e-3) || !std::isfinite(travel)) return;
  // Model: R - L = b_eff * turn + delta * distance, with the true turn from the gyro as the dead
  // reckoning calibrates it and the true distance from the distance scale.
  const double turn = wrap_angle(to.raw_pose.yaw - from.raw_pose.yaw) / applied_.gyro_scale;
  const double distance = 0.5 * (left + right) * distance_c_;
  const double hm[2] = {turn, distance};
  const double y = right - left;
  const double predicted = hm[0] * wheel_x_[0] + hm[1] * wheel_x_[1];
  const double ph0 = wheel_p_[0] * hm[0] + wheel_p_[1] * hm[1];
  const double ph1 = wheel_p_[1] * hm[0] + wheel_p_[2] * hm[1];
  const double turn_noise = options_.gyro_turn_sigma_rad * wheel_base_m_;
  const double r =
      options_.wheel_slip_sigma_m_per_sqrt_m * options_.wheel_slip_sigma_m_per_sqrt_m * travel +
      turn_noise * turn_noise;
  const double s = hm[0] * ph0 + hm[1] * ph1 + r;
  const double innovation = y - predicted;
  if (innovation * innovation > options_.outlier_gate_sigma * options_.outlier_gate_sigma * s) {
    ++outliers_;
    return;
  }
  const double k0 = ph0 / s, k1 = ph1 / s;
  wheel_x_[0] += k0 * innovation;
  wheel_x_[1] += k1 * innovation;
  wheel_p_[0] -= k0 * ph0;
  wheel_p_[1] -= k0 * ph1;
  wheel_p_[2] -= k1 * ph1;
  ++wheel_updates_;
}

OdometryCalibration OdometryCalibrator::estimate() const {
  OdometryCalibration e;
  const double mean = 1.0 / distance_c_;
  e.left_wheel_scale = mean - 0.5 * wheel_x_[1];
  e.right_wheel_scale = mean + 0.5 * wheel_x_[1];
  e.track_width_scale = wheel_x_[0] / (mean * wheel_base_m_);
  e.gyro_scale = 1.0 / gyro_c_;
  return e;
}

double OdometryCalibrator::distance_scale_sigma() const {
  return std::sqrt(distance_p_) / distance_c_;
}
double OdometryCalibrator::gyro_scale_sigma() const { return std::sqrt(gyro_p_) / gyro_c_; }
double OdometryCalibrator::wheel_difference_sigma() const { return std::sqrt(wheel_p_[2]); }

void OdometryCalibrationOptions::declare_settings(SettingsScope scope) {
  scope.flag("enabled", enabled);
  scope.flag("apply_gyro_scale", apply_gyro_scale);
  scope.count("max_reference_back", max_reference_back, "keyframes", {1, 16});
  scope.real("max_reference_turn_rad", max_reference_turn_rad, "rad", {0.01, 1.5});
  scope.real("max_reference_distance_m", max_reference_distance_m, "m", {0.05, 5.0});
  scope.count("icp_iterations", icp_iterations, "iterations", {1, 100});
  scope.count("iterations_per_tick", iterations_per_tick, "ICP iterations per tick", {1, 100});
  scope.real("max_correspondence_m", max_correspondence_m, "m", {0.005, 2.0});
  scope.real("min_correspondence_m", min_correspondence_m, "m");  // [0.005, max_correspondence_m]
  scope.count("search_beams", search_beams, "beams", {0, 32});
  scope.count("normal_beams", normal_beams, "beams", {2, 32});
  scope.real("max_normal_spread", max_normal_spread, "", {0.0, 1.0});
  scope.real("point_sigma_quadratic_per_m", point_sigma_quadratic_per_m, "m per m^2", {0.0, 1.0});
  scope.real("max_range_m", max_range_m, "m", {0.1, 100.0});
  scope.real("normal_gap_m", normal_gap_m, "m", {0.005, 2.0});
  scope.count("min_inliers", min_inliers, "points", Range::at_least(3));
  scope.real("point_sigma_m", point_sigma_m, "m", {1e-4, 1.0});
  scope.real("max_residual_rms_sigmas", max_residual_rms_sigmas, "sigmas", {0.1, 100.0});
  scope.real("min_direction_share", min_direction_share, "fraction", {0.0, 1.0});
  scope.real("min_interval_distance_m", min_interval_distance_m, "m", {0.0, 5.0});
  scope.real("min_interval_turn_rad", min_interval_turn_rad, "rad", {0.0, 1.5});
  scope.real("measurement_inflation", measurement_inflation, "factor", {1.0, 100.0});
  scope.real("gyro_turn_sigma_rad", gyro_turn_sigma_rad, "rad", {0.0, 1.0});
  scope.real("wheel_slip_sigma_m_per_sqrt_m", wheel_slip_sigma_m_per_sqrt_m, "m per sqrt(m)",
             {1e-5, 1.0});
  scope.real("prior_scale_sigma", prior_scale_sigma, "fraction", {1e-4, 0.5});
  scope.real("prior_track_width_sigma", prior_track_width_sigma, "fraction", {1e-4, 0.5});
  scope.real("outlier_gate_sigma", outlier_gate_sigma, "sigmas", {1.0, 100.0});
  scope.real("apply_sigma", apply_sigma, "fraction", {0.0, 0.5});
  scope.real("converged_sigma", converged_sigma, "fraction", {0.0, 0.5});
  scope.real("constraint_max_correction_m", constraint_max_correction_m, "m", {0.0, 1.0});
  scope.real("constraint_max_correction_rad", constraint_max_correction_rad, "rad", {0.0, 1.0});
  scope.real("constraint_degenerate_sigma_m", constraint_degenerate_sigma_m, "m", {0.01, 100.0});
}

}  // namespace sae::algos
