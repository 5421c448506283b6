#pragma once
// Dead reckoning of a differential-drive base: translation from the wheel encoders, heading from
// the gyro (encoders slip in turns; a calibrated gyro does not), falling back to the encoder
// differential when the IMU gives nothing. The gyro bias is estimated while the base stands still
// at start-up, and again whenever it stands still later (zero-velocity update: the encoders read
// exactly no motion), because a MEMS gyro's bias wanders during a run.
#include <array>
#include <cstddef>

#include "algos/estimation/odometry_calibrator.hpp"
#include "hal/base_drive.hpp"
#include "hal/imu.hpp"
#include "hal/support/pose2.hpp"
#include "hal/support/settings_registry.hpp"
#include "hal/support/status.hpp"

namespace sae::algos {

struct DeadReckoningOptions {
  double wheel_base_m = 0.23;         // distance between the wheels
  double gyro_calibration_s = 1.0;    // stationary time averaged for the gyro bias (0: none)
  double max_wheel_step_m = 0.5;      // a larger encoder jump in one update is a fault
  double max_gyro_rate_rad_s = 10.0;  // a larger gyro reading is a fault
  // The gyro's full scale (the engine sets it from hal::ImuInfo; 0: unknown): a reading at the
  // rail is saturated and rejected like a fault, since the true rate may be anything beyond it.
  double gyro_full_scale_rad_s = 0.0;
  // A rejected sample's interval is bridged by the next good sample's rate when the gap is at
  // most this long (a lone spike at 100 Hz leaves 0.02 s); a longer gap (a saturated or silent
  // spell) gives the batch's heading to the encoders.
  double max_gyro_gap_s = 0.05;
  // A spike inside the range: a sample further than max_gyro_step_rad_s from the last accepted
  // one (within max_gyro_gap_s before it) and from the encoders' turn rate over the update is
  // rejected like a fault (0: never checked). The base turns at most 1 rad/s and its rate changes
  // by hundredths of a rad/s between 100 Hz samples; a real jolt (a bump) moves the wheels too.
  // After max_gyro_spike_samples such rejections in a row the next sample is accepted whatever
  // it reads, so a true step (after a gap, say) cannot lock the gyro out.
  double max_gyro_step_rad_s = 2.0;
  std::size_t max_gyro_spike_samples = 3;
  // A wheel slips (or its encoder stalls) when the encoders' turn over an update differs from
  // the gyro's by more than wheel_slip_turn_rad (0: never checked) in wheel_slip_updates updates
  // in a row. A real turn agrees within about 1.5 % (track width and wheel scales), gyro noise
  // adds ~1e-3 rad a tick and the two sensors' sample times differ by up to 10 ms (0.01 rad at
  // 1 rad/s); single-tick disagreements above 0.02 rad did occur in fault-free runs (3 in the
  // default SAE mission), none three in a row. A wheel counting 1.5 x at 0.3 m/s gives 0.065 rad
  // per 0.1 s tick, a stalled one 0.13 rad. The update's translation is then taken from the
  // wheel that agrees with the gyro and moved less (a slipping wheel over-counts).
  double wheel_slip_turn_rad = 0.03;
  std::size_t wheel_slip_updates = 3;
  // Slower slips: the encoders' and the gyro's turns summed over the last wheel_slip_window_updates
  // updates differ by more than wheel_slip_window_turn_rad (0: never checked). In a turn in place
  // at 0.5 rad/s a stalled encoder reads half the turn, 0.025 rad a tick, and a wheel counting
  // 1.5 x on a rug 0.0125 rad: both under the tick threshold, yet each puts a false translation
  // into every tick (0.25 m over a 10 s stall, measured). Summed, they pass 0.06 rad within 3 and
  // 5 updates. A fault-free turn's scale and track-width errors (1.5 %) sum to 0.0075 rad over 10
  // updates and the sample-time offsets telescope to about one tick's; yet fault-free runs did
  // reach 0.04 (the default world, seed 2: 7 updates over it in 240 s, none over 0.06), and at
  // 0.06 it still corrects updates in 114 of the full set's 174 fault-free episodes, which the
  // tick rule alone never does: the simulator's white wheel slip (5 mm/sqrt(m) per wheel) sums
  // to 0.017 rad (1 sigma) over 10 updates at 0.3 m/s, so 0.06 is only 3.6 sigma
  // (docs/fault-sweep.md). Off (0) by default until the threshold follows the wheels' travel in
  // the window. The update's translation is then corrected as above.
  std::size_t wheel_slip_window_updates = 10;
  double wheel_slip_window_turn_rad = 0.0;
  static constexpr std::size_t kMaxWheelSlipWindowUpdates = 64;
  // Zero-velocity updates: after the encoders have read no motion for stationary_settle_s (the
  // base has stopped rocking), the bias is re-estimated as the mean gyro rate of the stationary
  // samples once they span stationary_min_s. 0 disables.
  double stationary_settle_s = 0.3;
  double stationary_min_s = 0.5;

  Status validate() const;
  // Its keys, under the scope its owner gives (hal/support/settings_registry.hpp).
  void declare_settings(SettingsScope scope);
};

enum class DeadReckoningHealth { ok, encoder_fault, gyro_fault };

class DeadReckoning {
 public:
  Status configure(const DeadReckoningOptions& options);

  // Feeds stationary gyro samples while calibrating; returns true once calibration is complete.
  bool calibrate(const hal::ImuSample* samples, std::size_t count);
  bool calibrated() const { return calibrated_; }
  double gyro_bias_rad_s() const { return gyro_bias_rad_s_; }
  std::size_t bias_updates() const { return bias_updates_; }  // zero-velocity updates made

  // One update with this tick's encoder reading and IMU batch. `odometry_valid` false means the
  // encoders gave nothing new (the pose then only turns with the gyro).
  DeadReckoningHealth update(const hal::WheelOdometry& odometry, bool odometry_valid,
                             const hal::ImuSample* samples, std::size_t count);

  // The odometry calibration applied to every later update (encoder metres per true metre of
  // each wheel, true over nominal track width, gyro radians per true radian); 1 = none.
  void set_calibration(const OdometryCalibration& calibration) { calibration_ = calibration; }
  const OdometryCalibration& calibration() const { return calibration_; }

  // Pose in the odometry frame (identity at start-up), and travelled distance / rotation.
  const Pose2& pose() const { return pose_; }
  // The same integrated without the calibration (what the calibrator compares the scans with),
  // its distance, and the encoders' last raw cumulative travel.
  const Pose2& raw_pose() const { return raw_pose_; }
  double raw_distance_m() const { return raw_distance_m_; }
  double raw_left_wheel_m() const { return last_odometry_.left_wheel_m; }
  double raw_right_wheel_m() const { return last_odometry_.right_wheel_m; }
  double distance_m() const { return distance_m_; }
  double rotation_rad() const { return rotation_rad_; }
  // Faults seen: gyro samples rejected (non-finite or beyond max_gyro_rate_rad_s), of them at the
  // rail (saturated), and updates corrected for a wheel disagreeing with the gyro.
  std::size_t gyro_samples_rejected() const { return gyro_samples_rejected_; }
  std::size_t gyro_samples_saturated() const { return gyro_samples_saturated_; }
  // Of the rejected, in range but a step from the last accepted sample and the encoders' rate.
  std::size_t gyro_samples_spiking() const { return gyro_samples_spiking_; }
  std::size_t wheel_slips() const { return wheel_slips_; }
  // Rates estimated over the last update.
  double linear_velocity_m_s() const { return linear_velocity_m_s_; }
  double angular_velocity_rad_s() const { return angular_velocity_rad_s_; }

 private:
  bool gyro_saturated(double rate) const;
  bool gyro_sample_bad(double rate) const;  // non-finite, implausible or saturated
  // The encoders' turn rate over this update (calibrated), or NaN when they give none.
  double wheel_turn_rate(const hal::WheelOdometry& odometry, bool odometry_valid) const;
  void update_bias(const hal::WheelOdometry& odometry, bool stationary,
                   const hal::ImuSample* samples, std::size_t count);

  DeadReckoningOptions options_;
  OdometryCalibration calibration_;
  Pose2 pose_;
  Pose2 raw_pose_;
  double raw_distance_m_ = 0.0;
  bool have_odometry_ = false;
  hal::WheelOdometry last_odometry_;
  bool calibrated_ = false;
  double calibration_sum_ = 0.0;
  std::size_t calibration_count_ = 0;
  hal::TimeNs calibration_start_ns_ = -1;
  double gyro_bias_rad_s_ = 0.0;
  hal::TimeNs last_gyro_stamp_ns_ = -1;
  hal::TimeNs stationary_since_ns_ = -1;  // encoders first read no motion (-1: moving)
  double stationary_sum_ = 0.0;
  std::size_t stationary_count_ = 0;
  hal::TimeNs stationary_first_sample_ns_ = -1;
  bool stationary_updated_ = false;
  std::size_t bias_updates_ = 0;
  double distance_m_ = 0.0;
  double rotation_rad_ = 0.0;
  double linear_velocity_m_s_ = 0.0;
  double angular_velocity_rad_s_ = 0.0;
  std::size_t gyro_samples_rejected_ = 0;
  std::size_t gyro_samples_saturated_ = 0;
  std::size_t gyro_samples_spiking_ = 0;
  std::size_t spikes_in_row_ = 0;
  double last_good_rate_rad_s_ = 0.0;  // of the sample at last_gyro_stamp_ns_
  std::size_t wheel_slips_ = 0;
  std::size_t slip_updates_in_row_ = 0;
  // The last wheel_slip_window_updates disagreements (encoder turn - gyro turn), a ring.
  std::array<double, DeadReckoningOptions::kMaxWheelSlipWindowUpdates> slip_window_{};
  std::size_t slip_window_next_ = 0;
  std::size_t slip_window_count_ = 0;
};

}  // namespace sae::algos
