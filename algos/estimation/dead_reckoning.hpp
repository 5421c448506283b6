#pragma once
// Dead reckoning of a differential-drive base: translation from the wheel encoders, heading from
// the gyro (encoders slip in turns; a calibrated gyro does not), falling back to the encoder
// differential when the IMU gives nothing. The gyro bias is estimated while the base stands still
// at start-up, as home-robot firmware does.
#include <cstddef>

#include "hal/base_drive.hpp"
#include "hal/core/pose2.hpp"
#include "hal/core/status.hpp"
#include "hal/imu.hpp"

namespace sae::algos {

struct DeadReckoningOptions {
  double wheel_base_m = 0.23;         // distance between the wheels
  double gyro_calibration_s = 1.0;    // stationary time averaged for the gyro bias (0: none)
  double max_wheel_step_m = 0.5;      // a larger encoder jump in one update is a fault
  double max_gyro_rate_rad_s = 10.0;  // a larger gyro reading is a fault

  Status validate() const;
};

enum class DeadReckoningHealth { ok, encoder_fault, gyro_fault };

class DeadReckoning {
 public:
  Status configure(const DeadReckoningOptions& options);

  // Feeds stationary gyro samples while calibrating; returns true once calibration is complete.
  bool calibrate(const hal::ImuSample* samples, std::size_t count);
  bool calibrated() const { return calibrated_; }
  double gyro_bias_rad_s() const { return gyro_bias_rad_s_; }

  // One update with this tick's encoder reading and IMU batch. `odometry_valid` false means the
  // encoders gave nothing new (the pose then only turns with the gyro).
  DeadReckoningHealth update(const hal::WheelOdometry& odometry, bool odometry_valid,
                             const hal::ImuSample* samples, std::size_t count);

  // Pose in the odometry frame (identity at start-up), and travelled distance / rotation.
  const Pose2& pose() const { return pose_; }
  double distance_m() const { return distance_m_; }
  double rotation_rad() const { return rotation_rad_; }
  // Rates estimated over the last update.
  double linear_velocity_m_s() const { return linear_velocity_m_s_; }
  double angular_velocity_rad_s() const { return angular_velocity_rad_s_; }

 private:
  DeadReckoningOptions options_;
  Pose2 pose_;
  bool have_odometry_ = false;
  hal::WheelOdometry last_odometry_;
  bool calibrated_ = false;
  double calibration_sum_ = 0.0;
  std::size_t calibration_count_ = 0;
  hal::TimeNs calibration_start_ns_ = -1;
  double gyro_bias_rad_s_ = 0.0;
  hal::TimeNs last_gyro_stamp_ns_ = -1;
  double distance_m_ = 0.0;
  double rotation_rad_ = 0.0;
  double linear_velocity_m_s_ = 0.0;
  double angular_velocity_rad_s_ = 0.0;
};

}  // namespace sae::algos
