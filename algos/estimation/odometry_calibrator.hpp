#pragma once
// Online odometry calibration from the depth scans. Loop closures cannot see a wheel-scale error (a
// uniformly scaled loop still closes), but the depth sensor is metric: matching a keyframe's scan
// against an earlier keyframe's scan (point-to-line ICP, projective association) gives their
// relative motion in metres, which is compared with the raw (uncalibrated) dead reckoning over the
// same interval. Only the directions the match constrains count: the match's information on the
// translation (rotation marginalised out) is split into eigen-directions and those with too little
// of it are dropped, so a corridor seen along its axis says nothing about motion along it.
//
// Three Kalman filters with outlier gating:
//  - distance: true distance over raw encoder distance (the mean wheel scale's inverse), from the
//    scan-matched translation;
//  - gyro: true turn over raw gyro turn, from the scan-matched rotation;
//  - wheels: the encoder difference R - L = b_eff * turn + delta * distance, with the turn from the
//    calibrated gyro (two states: the effective track width in encoder metres and the left/right
//    scale difference), which needs no scan.
// A figure is applied (calibration()) once its filter's sigma is below apply_sigma.
//
// Work is sliced: add_keyframe() copies the scan; step() runs at most iterations_per_tick ICP
// iterations. Storage is reserved in configure(); nothing allocates afterwards. Deterministic: no
// time, no hashing, deterministic trigonometry.
#include <cstddef>
#include <cstdint>

#include "hal/support/fixed_vector.hpp"
#include "hal/support/pose2.hpp"
#include "hal/support/settings_registry.hpp"
#include "hal/support/status.hpp"

namespace sae::algos {

struct OdometryCalibrationOptions {
  bool enabled = true;
  // Reference choice: the oldest of the last max_reference_back keyframes whose raw motion to the
  // new one is within these bounds (a longer baseline measures the scale more precisely).
  std::size_t max_reference_back = 5;     // keyframes
  double max_reference_turn_rad = 0.45;   // rad
  double max_reference_distance_m = 1.5;  // m
  // ICP.
  std::size_t icp_iterations = 15;
  std::size_t iterations_per_tick = 5;
  double max_correspondence_m = 0.10;  // first iteration's gate (m)
  double min_correspondence_m = 0.03;  // last iteration's gate (m)
  std::size_t search_beams = 3;        // reference beams searched each side of the projection
  // Reference normals: a line fitted to the points within normal_beams each side and within
  // normal_gap_m of the centre point (at least 4 of them, flat enough).
  std::size_t normal_beams = 6;
  double normal_gap_m = 0.20;      // m
  double max_normal_spread = 0.5;  // sigma across the line over sigma along it, at most
  std::size_t min_inliers = 40;    // fewer correspondences: the match is discarded
  // Range noise of a point, sigma = base + quadratic * range^2 (the depth sensor's): far points
  // weigh less. point_sigma_m is also the Huber threshold on the residual.
  double point_sigma_m = 0.005;                // m
  double point_sigma_quadratic_per_m = 0.005;  // 1/m
  double max_range_m = 3.5;                    // farther points are not matched (m)
  double max_residual_rms_sigmas = 2.5;  // a worse fit (rms residual in point sigmas) is discarded
  // Degeneracy: a translation direction is constrained when its eigenvalue of the (rotation-
  // marginalised) information is at least this share of the inliers (1 = every normal along it).
  double min_direction_share = 0.08;
  // Filters.
  double min_interval_distance_m = 0.15;  // shorter raw translation: no distance update (m)
  double min_interval_turn_rad = 0.12;    // smaller raw turn: no gyro update (rad)
  double measurement_inflation = 2.0;     // ICP's information is optimistic (correlated noise)
  double gyro_turn_sigma_rad = 0.002;     // turn noise of an interval besides the match (rad)
  double wheel_slip_sigma_m_per_sqrt_m = 0.005;  // encoder noise: sigma * sqrt(wheel travel)
  double prior_scale_sigma = 0.05;               // prior of each scale (fraction)
  double prior_track_width_sigma = 0.05;         // prior of the track width (fraction)
  double outlier_gate_sigma = 3.0;               // innovations beyond this many sigma are rejected
  double apply_sigma = 0.0015;                   // a figure is applied once its sigma is below this
  // The gyro scale is estimated and reported, but applied only when set: its estimate is biased by
  // up to 1 % on noisy scans (tests/test_odometry_calibration.cpp), five times the simulated error.
  bool apply_gyro_scale = false;
  double converged_sigma = 0.0015;  // distance_m_at_first_converged: wheel-scale sigma below this
  // Scan constraints (take_constraint()): a finished match offered to the pose graph as an edge
  // between its two keyframes. Only a match that constrains a translation direction and the
  // rotation is offered, and only when it moved the odometry's guess by at most these (along what
  // it constrains): ICP that slid into another wall's basin lands farther off than the odometry
  // drifts over 1.5 m.
  double constraint_max_correction_m = 0.10;    // m
  double constraint_max_correction_rad = 0.05;  // rad
  // A match constrained in one translation direction only (a corridor, one wall) is offered
  // too, with the other direction's information lowered to this sigma: the odometry edge beside
  // it then holds that direction.
  double constraint_degenerate_sigma_m = 1.0;  // m

  Status validate() const;
  // Its keys, under the scope its owner gives (hal/support/settings_registry.hpp).
  void declare_settings(SettingsScope scope);
};

// A scan match between two keyframes for the pose graph: the pose of keyframe `current` in the
// frame of keyframe `reference` (the keyframes' sequence numbers: the order of add_keyframe
// calls) and its information (x, y, yaw; row-major), the ICP Hessian in point sigmas deflated by
// measurement_inflation squared.
struct ScanConstraint {
  std::uint64_t reference = 0;
  std::uint64_t current = 0;
  Pose2 measurement;
  double information[9] = {};
};

// Calibration of the raw odometry: encoder metres per true metre of each wheel, the true effective
// track width over the nominal one, gyro radians per true radian. 1 = no correction.
struct OdometryCalibration {
  double left_wheel_scale = 1.0;
  double right_wheel_scale = 1.0;
  double track_width_scale = 1.0;
  double gyro_scale = 1.0;
};

class OdometryCalibrator {
 public:
  static std::size_t bytes_required(const OdometryCalibrationOptions& options, std::size_t beams);
  // `bearings_rad`: each beam's bearing in the sensor frame (monotonic across the beams);
  // `mount`: the sensor's pose in the base frame; `wheel_base_m`: the nominal track width.
  Status configure(const OdometryCalibrationOptions& options, std::size_t beams,
                   const double* bearings_rad, const Pose2& mount, double wheel_base_m);

  // A new keyframe: its scan (ranges along each beam, 0 = no return), the raw dead-reckoned pose
  // (odometry frame, no calibration applied: encoder translation, gyro heading), the raw
  // cumulative travel of each wheel and the raw distance driven. Copies the scan and updates the
  // wheel filter over the interval since the previous keyframe; matching follows in step().
  void add_keyframe(const float* ranges_m, const Pose2& raw_pose, double raw_left_m,
                    double raw_right_m, double raw_distance_m);
  // One tick's slice of matching and filtering. Returns the work units done (point associations).
  std::uint64_t step();
  // The most work units one step() counts once configured: the scan preparation (two passes
  // over the beams) and iterations_per_tick ICP iterations, each beam compared with at most
  // 2 * search_beams + 1 reference beams.
  std::uint64_t max_work_units_per_step() const;
  bool busy() const { return matching_; }

  // The calibration to apply (figures not yet converged stay at their last applied value, 1 at
  // first), and the current estimates whether applied or not.
  const OdometryCalibration& calibration() const { return applied_; }
  OdometryCalibration estimate() const;
  double distance_scale_sigma() const;
  double gyro_scale_sigma() const;
  double wheel_difference_sigma() const;

  // The last finished match as a constraint, once: true and `out` filled when one is waiting
  // (a later match replaces one not taken; the engine takes it the tick it finishes).
  bool take_constraint(ScanConstraint& out);

  // Counters.
  std::uint64_t matches() const { return matches_; }          // ICP runs finished
  std::uint64_t constraints() const { return constraints_; }  // matches offered as constraints
  std::uint64_t matches_rejected() const { return matches_rejected_; }  // too few inliers / bad fit
  std::uint64_t distance_updates() const { return distance_updates_; }
  std::uint64_t gyro_updates() const { return gyro_updates_; }
  std::uint64_t wheel_updates() const { return wheel_updates_; }
  std::uint64_t outliers() const { return outliers_; }
  std::uint64_t degenerate_directions() const { return degenerate_directions_; }
  std::uint64_t keyframes_skipped() const { return keyframes_skipped_; }
  // Raw distance driven when the distance sigma first fell below converged_sigma (-1: never).
  double distance_m_at_first_converged() const { return distance_at_converged_m_; }
  // The last finished match (for tests): relative pose of the new keyframe in the reference's
  // frame, the translation information kept after the degeneracy test (xx, xy, yy, 1/m^2) and
  // inliers.
  const Pose2& last_match() const { return last_match_; }
  double last_information_xx() const { return last_information_[0]; }
  double last_information_xy() const { return last_information_[1]; }
  double last_information_yy() const { return last_information_[2]; }
  std::size_t last_inliers() const { return last_inliers_; }

 private:
  struct Record {
    Pose2 raw_pose;
    double raw_left_m = 0.0;
    double raw_right_m = 0.0;
    double raw_distance_m = 0.0;
    std::uint64_t sequence = 0;
  };
  struct Point {
    double x = 0.0, y = 0.0;
    double nx = 0.0, ny = 0.0;  // unit normal; 0, 0: none
    double lx = 0.0, ly = 0.0;  // a point of the fitted line (the window's mean)
    double information = 0.0;   // 1 / sigma^2 along the beam (1/m^2)
    bool valid = false;
  };
  std::size_t slot(std::uint64_t sequence) const { return sequence % slots_; }
  void points_of(std::size_t slot_index, Point* out, bool with_normals) const;
  std::size_t beam_of(double bearing_rad) const;
  // One Gauss-Newton iteration; fills the 3x3 normal equations (row-major, upper used).
  std::uint64_t iterate(double gate_m);
  void begin_match();
  void finish_match();
  void update_wheels(const Record& from, const Record& to);
  void offer_constraint(const double* l, const double* weak, double threshold, double sigma2);

  OdometryCalibrationOptions options_;
  std::size_t beams_ = 0;
  std::size_t slots_ = 0;
  FixedVector<double> bearing_rad_;
  FixedVector<float> ranges_;  // slots_ x beams_
  FixedVector<Record> records_;
  FixedVector<Point> reference_points_;
  FixedVector<Point> current_points_;
  Pose2 mount_;
  double wheel_base_m_ = 0.23;
  bool descending_bearings_ = true;

  std::uint64_t next_sequence_ = 0;  // keyframes added
  std::uint64_t matched_up_to_ = 0;  // keyframes before this one have been matched or skipped
  bool matching_ = false;
  std::uint64_t current_ = 0, reference_ = 0;
  Pose2 raw_delta_;
  Pose2 estimate_;
  Pose2 match_guess_;  // where the match started: the raw delta with the scale estimates then
  std::size_t iteration_ = 0;
  double hessian_[9] = {};
  double gradient_[3] = {};
  double residual_sum_ = 0.0;
  double weight_sum_ = 0.0;  // sum of 1 / sigma^2 of the inliers
  std::size_t inliers_ = 0;

  // Filters: distance scale c = true / raw (state and variance), gyro scale cg = true / raw, and
  // the wheel state [b_eff, delta] with its covariance.
  double distance_c_ = 1.0, distance_p_ = 0.0;
  double gyro_c_ = 1.0, gyro_p_ = 0.0;
  double wheel_x_[2] = {0.23, 0.0};
  double wheel_p_[3] = {};  // xx, xy, yy
  OdometryCalibration applied_;
  double distance_at_converged_m_ = -1.0;

  Pose2 last_match_;
  ScanConstraint constraint_;
  bool constraint_waiting_ = false;
  double last_information_[3] = {};
  std::size_t last_inliers_ = 0;
  std::uint64_t matches_ = 0, matches_rejected_ = 0, distance_updates_ = 0, gyro_updates_ = 0,
                wheel_updates_ = 0, outliers_ = 0, degenerate_directions_ = 0,
                keyframes_skipped_ = 0, constraints_ = 0;
};

}  // namespace sae::algos
