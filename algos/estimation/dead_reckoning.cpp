#include "algos/estimation/dead_reckoning.hpp"

#include <cmath>

#include "hal/support/declared_ranges.hpp"
#include "hal/support/deterministic_math.hpp"

namespace sae::algos {

Status DeadReckoningOptions::validate() const {
  ValidationReport report("dead reckoning");
  check_declared_ranges(*this, report, "");
  // The fields no key sets.
  report.require_range("max_wheel_step_m", max_wheel_step_m, 0.01, 10.0, "m");
  report.require_range("max_gyro_rate_rad_s", max_gyro_rate_rad_s, 0.1, 100.0, "rad/s");
  report.require_range("gyro_full_scale_rad_s", gyro_full_scale_rad_s, 0.0, 1000.0, "rad/s");
  report.require_range("max_gyro_gap_s", max_gyro_gap_s, 0.0, 10.0, "s");
  report.require_range("stationary_settle_s", stationary_settle_s, 0.0, 60.0, "s");
  report.require_range("stationary_min_s", stationary_min_s, 0.0, 600.0, "s");
  return report.status();
}

Status DeadReckoning::configure(const DeadReckoningOptions& options) {
  const Status valid = options.validate();
  if (!valid) return valid;
  *this = DeadReckoning();
  options_ = options;
  calibrated_ = options.gyro_calibration_s <= 0.0;
  return Status::ok();
}

bool DeadReckoning::gyro_saturated(double rate) const {
  return options_.gyro_full_scale_rad_s > 0.0 && std::fabs(rate) >= options_.gyro_full_scale_rad_s;
}
bool DeadReckoning::gyro_sample_bad(double rate) const {
  return !std::isfinite(rate) || std::fabs(rate) > options_.max_gyro_rate_rad_s ||
         gyro_saturated(rate);
}

double DeadReckoning::wheel_turn_rate(const hal::WheelOdometry& odometry,
                                      bool odometry_valid) const {
  if (!odometry_valid || !have_odometry_) return std::nan("");
  const double dl = odometry.left_wheel_m - last_odometry_.left_wheel_m;
  const double dr = odometry.right_wheel_m - last_odometry_.right_wheel_m;
  const double dt = hal::to_seconds(odometry.stamp_ns - last_odometry_.stamp_ns);
  if (!std::isfinite(dl) || !std::isfinite(dr) || std::fabs(dl) > options_.max_wheel_step_m ||
      std::fabs(dr) > options_.max_wheel_step_m || !(dt > 0.0))
    return std::nan("");
  const double turn = (dr / calibration_.right_wheel_scale - dl / calibration_.left_wheel_scale) /
                      (options_.wheel_base_m * calibration_.track_width_scale);
  return turn / dt;
}

bool DeadReckoning::calibrate(const hal::ImuSample* samples, std::size_t count) {
  if (calibrated_) return true;
  for (std::size_t i = 0; i < count; ++i) {
    const double rate = samples[i].gyro_rad_s[2];
    // Faulty samples (non-finite, implausible, at the rail, a spike: standing still the rate is
    // a small bias) would bias the estimate for the whole run.
    const bool spike = options_.max_gyro_step_rad_s > 0.0 && std::isfinite(rate) &&
                       std::fabs(rate) > options_.max_gyro_step_rad_s;
    if (gyro_sample_bad(rate) || spike) {
      ++gyro_samples_rejected_;
      if (gyro_saturated(rate)) ++gyro_samples_saturated_;
      if (spike && !gyro_sample_bad(rate)) ++gyro_samples_spiking_;
      continue;
    }
    if (calibration_start_ns_ < 0) calibration_start_ns_ = samples[i].stamp_ns;
    calibration_sum_ += rate;
    ++calibration_count_;
    last_gyro_stamp_ns_ = samples[i].stamp_ns;
    last_good_rate_rad_s_ = rate;
    if (hal::to_seconds(samples[i].stamp_ns - calibration_start_ns_) >=
        options_.gyro_calibration_s) {
      gyro_bias_rad_s_ = calibration_sum_ / static_cast<double>(calibration_count_);
      calibrated_ = true;
    }
  }
  return calibrated_;
}

void DeadReckoning::update_bias(const hal::WheelOdometry& odometry, bool stationary,
                                const hal::ImuSample* samples, std::size_t count) {
  if (!(options_.stationary_min_s > 0.0) || !calibrated_) return;
  if (!stationary) {
    stationary_since_ns_ = -1;
    stationary_sum_ = 0.0;
    stationary_count_ = 0;
    stationary_first_sample_ns_ = -1;
    stationary_updated_ = false;
    return;
  }
  if (stationary_since_ns_ < 0) stationary_since_ns_ = odometry.stamp_ns;
  const hal::TimeNs settled_ns =
      stationary_since_ns_ + hal::from_seconds(options_.stationary_settle_s);
  for (std::size_t i = 0; i < count; ++i) {
    const double rate = samples[i].gyro_rad_s[2];
    // Standing still the true rate is the bias: a sample a step away is a spike.
    if (samples[i].stamp_ns < settled_ns || gyro_sample_bad(rate) ||
        (options_.max_gyro_step_rad_s > 0.0 &&
         std::fabs(rate - gyro_bias_rad_s_) > options_.max_gyro_step_rad_s))
      continue;
    if (stationary_first_sample_ns_ < 0) stationary_first_sample_ns_ = samples[i].stamp_ns;
    stationary_sum_ += samples[i].gyro_rad_s[2];
    ++stationary_count_;
  }
  if (stationary_count_ > 0 && count > 0 &&
      hal::to_seconds(samples[count - 1].stamp_ns - stationary_first_sample_ns_) >=
          options_.stationary_min_s) {
    gyro_bias_rad_s_ = stationary_sum_ / static_cast<double>(stationary_count_);
    if (!stationary_updated_) ++bias_updates_;
    stationary_updated_ = true;
  }
}

DeadReckoningHealth DeadReckoning::update(const hal::WheelOdometry& odometry, bool odometry_valid,
                                          const hal::ImuSample* samples, std::size_t count) {
  DeadReckoningHealth health = DeadReckoningHealth::ok;
  // Heading change from the gyro over this batch (rectangle rule on each sample interval).
  double gyro_turn = 0.0;
  // A bad sample (non-finite, implausible, at the rail) is skipped and the next good one spans
  // its interval, so a lone spike costs nothing; a gap longer than max_gyro_gap_s is not bridged
  // and the batch's heading comes from the encoders.
  std::size_t good = 0;
  bool long_gap = false;
  double gyro_dt = 0.0;
  const double wheel_rate =
      options_.max_gyro_step_rad_s > 0.0 ? wheel_turn_rate(odometry, odometry_valid) : 0.0;
  for (std::size_t i = 0; i < count; ++i) {
    const double rate = samples[i].gyro_rad_s[2];
    const bool bad = gyro_sample_bad(rate);
    // A spike in range: a step from the last accepted sample that the wheels do not make.
    const bool spike =
        !bad && options_.max_gyro_step_rad_s > 0.0 &&
        spikes_in_row_ < options_.max_gyro_spike_samples && last_gyro_stamp_ns_ >= 0 &&
        samples[i].stamp_ns - last_gyro_stamp_ns_ <= hal::from_seconds(options_.max_gyro_gap_s) &&
        std::fabs(rate - last_good_rate_rad_s_) > options_.max_gyro_step_rad_s &&
        !(std::fabs(rate - gyro_bias_rad_s_ - wheel_rate) <= options_.max_gyro_step_rad_s);
    if (bad || spike) {
      health = DeadReckoningHealth::gyro_fault;
      ++gyro_samples_rejected_;
      if (bad && gyro_saturated(rate)) ++gyro_samples_saturated_;
      if (spike) {
        ++gyro_samples_spiking_;
        ++spikes_in_row_;
      }
      continue;
    }
    spikes_in_row_ = 0;
    last_good_rate_rad_s_ = rate;
    ++good;
    if (last_gyro_stamp_ns_ >= 0 && samples[i].stamp_ns > last_gyro_stamp_ns_) {
      const double dt = hal::to_seconds(samples[i].stamp_ns - last_gyro_stamp_ns_);
      if (dt > options_.max_gyro_gap_s) long_gap = true;
      gyro_turn += (rate - gyro_bias_rad_s_) * dt;
      gyro_dt += dt;
    }
    last_gyro_stamp_ns_ = samples[i].stamp_ns;
  }
  const bool gyro_ok = good > 0 && !long_gap;

  double step_m = 0.0;
  double raw_step_m = 0.0;
  double encoder_turn = 0.0;
  double raw_encoder_turn = 0.0;
  double odometry_dt = 0.0;
  bool left_frozen = false, right_frozen = false;  // one encoder read no motion, the other some
  if (odometry_valid) {
    if (have_odometry_) {
      const double dl = odometry.left_wheel_m - last_odometry_.left_wheel_m;
      const double dr = odometry.right_wheel_m - last_odometry_.right_wheel_m;
      if (!std::isfinite(dl) || !std::isfinite(dr) || std::fabs(dl) > options_.max_wheel_step_m ||
          std::fabs(dr) > options_.max_wheel_step_m) {
        health = DeadReckoningHealth::encoder_fault;
      } else {
        raw_step_m = 0.5 * (dl + dr);
        raw_encoder_turn = (dr - dl) / options_.wheel_base_m;
        left_frozen = dl == 0.0 && dr != 0.0;
        right_frozen = dr == 0.0 && dl != 0.0;
        const double left_m = dl / calibration_.left_wheel_scale;
        const double right_m = dr / calibration_.right_wheel_scale;
        step_m = 0.5 * (left_m + right_m);
        encoder_turn =
            (right_m - left_m) / (options_.wheel_base_m * calibration_.track_width_scale);
        odometry_dt = hal::to_seconds(odometry.stamp_ns - last_odometry_.stamp_ns);
      }
    }
    if (health != DeadReckoningHealth::encoder_fault) {
      last_odometry_ = odometry;
      have_odometry_ = true;
    }
  }
  update_bias(odometry,
              odometry_valid && health != DeadReckoningHealth::encoder_fault && have_odometry_ &&
                  raw_step_m == 0.0 && raw_encoder_turn == 0.0,
              gyro_ok ? samples : nullptr, gyro_ok ? count : 0);
  const double turn = gyro_ok ? gyro_turn / calibration_.gyro_scale : encoder_turn;
  const bool disagrees = gyro_ok && odometry_dt > 0.0 && options_.wheel_slip_turn_rad > 0.0 &&
                         std::fabs(encoder_turn - turn) > options_.wheel_slip_turn_rad;
  const bool compared = gyro_ok && odometry_dt > 0.0;
  if (compared) slip_updates_in_row_ = disagrees ? slip_updates_in_row_ + 1 : 0;
  bool window_disagrees = false;
  if (compared && options_.wheel_slip_window_turn_rad > 0.0) {
    const std::size_t window = options_.wheel_slip_window_updates;
    slip_window_[slip_window_next_] = encoder_turn - turn;
    slip_window_next_ = (slip_window_next_ + 1) % window;
    if (slip_window_count_ < window) ++slip_window_count_;
    // Summed afresh in slot order each update (at most 64 terms), so nothing accumulates
    // rounding and the sum is the same on every platform.
    double sum_rad = 0.0;
    for (std::size_t i = 0; i < slip_window_count_; ++i) sum_rad += slip_window_[i];
    window_disagrees =
        slip_window_count_ == window && std::fabs(sum_rad) > options_.wheel_slip_window_turn_rad;
  }
  if ((disagrees && slip_updates_in_row_ >= options_.wheel_slip_updates) || window_disagrees) {
    // One wheel keeps disagreeing with the gyro. Either wheel with the gyro's turn gives a
    // translation. An encoder that reads no motion at all while the other moves has stalled
    // (a wheel in motion always counts something): the other one is right. Otherwise take the
    // smaller (a slipping wheel over-counts).
    ++wheel_slips_;
    const double track_m = options_.wheel_base_m * calibration_.track_width_scale;
    const double left_m = step_m - 0.5 * encoder_turn * track_m;
    const double right_m = step_m + 0.5 * encoder_turn * track_m;
    const double step_from_left = left_m + 0.5 * turn * track_m;
    const double step_from_right = right_m - 0.5 * turn * track_m;
    if (left_frozen)
      step_m = step_from_right;
    else if (right_frozen)
      step_m = step_from_left;
    else
      step_m =
          std::fabs(step_from_left) < std::fabs(step_from_right) ? step_from_left : step_from_right;
  }
  // Midpoint heading: exact for constant curvature to second order.
  const double mid_yaw = pose_.yaw + 0.5 * turn;
  const CosSin heading = cos_sin(mid_yaw);
  pose_.x += step_m * heading.cos;
  pose_.y += step_m * heading.sin;
  pose_.yaw = wrap_angle(pose_.yaw + turn);
  const double raw_turn = gyro_ok ? gyro_turn : raw_encoder_turn;
  const CosSin raw_heading = cos_sin(raw_pose_.yaw + 0.5 * raw_turn);
  raw_pose_.x += raw_step_m * raw_heading.cos;
  raw_pose_.y += raw_step_m * raw_heading.sin;
  raw_pose_.yaw = wrap_angle(raw_pose_.yaw + raw_turn);
  raw_distance_m_ += std::fabs(raw_step_m);
  distance_m_ += std::fabs(step_m);
  rotation_rad_ += std::fabs(turn);
  if (odometry_dt > 0.0) linear_velocity_m_s_ = step_m / odometry_dt;
  const double turn_dt = gyro_ok ? gyro_dt : odometry_dt;
  if (turn_dt > 0.0) angular_velocity_rad_s_ = turn / turn_dt;
  return health;
}

void DeadReckoningOptions::declare_settings(SettingsScope scope) {
  scope.real("wheel_base_m", wheel_base_m, "m", {0.05, 2.0});
  scope.real("max_gyro_step_rad_s", max_gyro_step_rad_s, "rad/s", {0.0, 100.0});
  scope.count("max_gyro_spike_samples", max_gyro_spike_samples, "samples", {1, 1000});
  scope.real("wheel_slip_turn_rad", wheel_slip_turn_rad, "rad", {0.0, 10.0});
  scope.count("wheel_slip_updates", wheel_slip_updates, "updates", Range::at_least(1));
  scope.count("wheel_slip_window_updates", wheel_slip_window_updates, "updates",
              {1, kMaxWheelSlipWindowUpdates});
  scope.real("wheel_slip_window_turn_rad", wheel_slip_window_turn_rad, "rad", {0.0, 10.0});
  scope.real("gyro_calibration_s", gyro_calibration_s, "s", {0.0, 60.0});
}

}  // namespace sae::algos
