// The simulation backend: the world, the simulated time and the HAL it hands out. Each device is a
// driver in its own file (sim_depth, sim_imu, sim_drive, sim_stereo) over the state kept here;
// this file holds the options, start-up and the clock that steps physics and sensors in time.
#include "platform/sim/sim_backend.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sae::sim {

namespace {
// The simulated cameras' pinhole (the depth sensor's and each stereo image's): square pixels,
// pixel centres at integer coordinates, the outer pixel edges exactly on the FoV edges.
hal::CameraIntrinsics pinhole_from_fov(int width_px, int height_px, double horizontal_fov_rad) {
  hal::CameraIntrinsics k;
  k.width_px = width_px;
  k.height_px = height_px;
  k.fx_px = 0.5 * width_px / std::tan(0.5 * horizontal_fov_rad);
  k.fy_px = k.fx_px;
  k.cx_px = 0.5 * (width_px - 1);
  k.cy_px = 0.5 * (height_px - 1);
  return k;
}

}  // namespace

Status SimOptions::validate() const {
  ValidationReport report("SimOptions");
  report.require_range("robot.footprint_radius_m", robot.footprint_radius_m, 0.01, 2.0, "m");
  report.require_range("robot.wheel_base_m", robot.wheel_base_m, 0.01, 4.0, "m");
  report.require_range("robot.contact_margin_m", robot.contact_margin_m, 0.0, 0.2, "m");
  report.require_range("limits.max_linear_m_s", limits.max_linear_m_s, 0.0, 10.0, "m/s");
  report.require_range("limits.max_angular_rad_s", limits.max_angular_rad_s, 0.0, 20.0, "rad/s");
  report.require_positive("limits.max_linear_accel_m_s2", limits.max_linear_accel_m_s2, "m/s^2");
  report.require_positive("limits.max_angular_accel_rad_s2", limits.max_angular_accel_rad_s2,
                          "rad/s^2");
  report.require_range("odometry.scale_error_sigma", odometry.scale_error_sigma, 0.0, 0.5, "");
  report.require_range("odometry.wheel_scale_error_sigma", odometry.wheel_scale_error_sigma, 0.0,
                       0.5, "");
  report.require_range("odometry.track_width_error_sigma", odometry.track_width_error_sigma, 0.0,
                       0.5, "");
  report.require_range("odometry.slip_sigma_m_per_sqrt_m", odometry.slip_sigma_m_per_sqrt_m, 0.0,
                       1.0, "m/sqrt(m)");
  report.require_range("gyro.white_noise_rad_s_per_sqrt_hz", gyro.white_noise_rad_s_per_sqrt_hz,
                       0.0, 1.0, "rad/s/sqrt(Hz)");
  report.require_range("gyro.initial_bias_sigma_rad_s", gyro.initial_bias_sigma_rad_s, 0.0, 1.0,
                       "rad/s");
  report.require_range("gyro.bias_random_walk_rad_s_per_sqrt_s",
                       gyro.bias_random_walk_rad_s_per_sqrt_s, 0.0, 1.0, "rad/s/sqrt(s)");
  report.require_range("gyro.scale_error_sigma", gyro.scale_error_sigma, 0.0, 0.5, "");
  report.require_range("accel.white_noise_m_s2", accel.white_noise_m_s2, 0.0, 10.0, "m/s^2");
  report.require_range("drift_scale", drift_scale, 0.0, 100.0, "");
  report.require(depth.width_px >= 1 && depth.width_px <= 4096,
                 "depth.width_px " + std::to_string(depth.width_px) + " outside [1, 4096] px");
  report.require(depth.height_px >= 1 && depth.height_px <= 4096,
                 "depth.height_px " + std::to_string(depth.height_px) + " outside [1, 4096] px");
  report.require_range("depth.horizontal_fov_rad", depth.horizontal_fov_rad, 0.01, 3.0, "rad");
  report.require_positive("depth.min_range_m", depth.min_range_m, "m");
  report.require(depth.max_range_m > depth.min_range_m && depth.max_range_m <= 100.0,
                 "depth.max_range_m " + std::to_string(depth.max_range_m) +
                     " m must be in (min_range_m, 100] m");
  report.require_range("depth.noise_sigma_base_m", depth.noise_sigma_base_m, 0.0, 1.0, "m");
  report.require_range("depth.noise_sigma_quadratic_per_m", depth.noise_sigma_quadratic_per_m, 0.0,
                       1.0, "1/m");
  report.require_range("depth.grazing_dropout_angle_rad", depth.grazing_dropout_angle_rad, 0.0,
                       kPi / 2, "rad");
  report.require_range("depth.random_dropout_probability", depth.random_dropout_probability, 0.0,
                       1.0, "");
  report.require(std::isfinite(depth.mount.x) && std::isfinite(depth.mount.y) &&
                     std::isfinite(depth.mount.yaw),
                 "depth.mount must be finite");
  report.require_range("imu.sample_rate_hz", imu.sample_rate_hz, 1.0, physics_rate_hz, "Hz");
  report.require(
      imu.queue_capacity >= 1 && imu.queue_capacity <= 100000,
      "imu.queue_capacity " + std::to_string(imu.queue_capacity) + " outside [1, 100000] samples");
  report.require_range("depth.frame_rate_hz", depth.frame_rate_hz, 0.1, physics_rate_hz, "Hz");
  report.require(stereo.width_px >= 1 && stereo.height_px >= 1, "stereo size must be >= 1 px");
  report.require_range("stereo.horizontal_fov_rad", stereo.horizontal_fov_rad, 0.01, 3.0, "rad");
  report.require_range("stereo.baseline_m", stereo.baseline_m, 0.001, 1.0, "m");
  report.require_range("stereo.frame_rate_hz", stereo.frame_rate_hz, 0.1, 1000.0, "Hz");
  report.require_range("stereo.exposure_step_sigma", stereo.exposure_step_sigma, 0.0, 1.0, "");
  report.require_range("stereo.exposure_min", stereo.exposure_min, 0.05, 10.0, "");
  report.require_range("stereo.exposure_max", stereo.exposure_max, stereo.exposure_min, 10.0, "");
  if (Status r = stereo.renderer.validate(); !r)
    report.require(false, "stereo.renderer: " + r.message());
  report.require_range("physics_rate_hz", physics_rate_hz, 10.0, 10000.0, "Hz");
  report.require_range("imu.gyro_full_scale_rad_s", imu.gyro_full_scale_rad_s, 0.1, 1000.0,
                       "rad/s");
  if (Status r = faults.validate(); !r) report.require(false, r.message());
  return report.status();
}

// ------------------------------------------------------------------------------------------------
// Devices: thin views over the backend.
namespace detail {

hal::TimeNs SimClock::now_ns() const { return backend_.now_ns_; }
void SimClock::sleep_until_ns(hal::TimeNs deadline_ns) {
  // The clock-jump fault lands the sleep past its deadline (only the engine's sleeps: tools that
  // call advance_to() directly get the time they ask for).
  backend_.advance_to(backend_.faults_.clock_target(backend_.now_ns_, deadline_ns));
}

}  // namespace detail

bool SimBackend::read_fails(const TimeWindow& window, std::uint64_t& fault_reads) {
  if (!window.contains(now_ns_)) return false;
  ++fault_reads;
  return true;
}

bool SimBackend::read_refused(const TimeWindow& window, std::uint64_t& fault_reads) {
  return !initialised_ || read_fails(window, fault_reads);
}

// ------------------------------------------------------------------------------------------------

SimBackend::SimBackend()
    : clock_(*this), depth_(*this), imu_(*this), drive_(*this), stereo_(*this) {}

hal::Hal SimBackend::hal() { return hal::Hal{clock_, depth_, imu_, drive_, stereo_}; }

hal::StereoCameraInfo stereo_camera_info(const StereoSimOptions& s) {
  hal::StereoCameraInfo info;
  info.intrinsics = pinhole_from_fov(s.width_px, s.height_px, s.horizontal_fov_rad);
  info.baseline_m = s.baseline_m;
  info.mount = s.mount;
  info.frame_rate_hz = s.frame_rate_hz;
  return info;
}

std::size_t SimBackend::bytes_required(const SimOptions& options, const World& world) {
  const std::size_t cells = static_cast<std::size_t>(std::max(0, world.width)) *
                            static_cast<std::size_t>(std::max(0, world.height));
  const std::size_t pixels = static_cast<std::size_t>(std::max(0, options.depth.width_px)) *
                             static_cast<std::size_t>(std::max(0, options.depth.height_px));
  const std::size_t columns = static_cast<std::size_t>(std::max(0, options.depth.width_px));
  const std::size_t stereo = options.stereo.enabled ? StereoRenderer::bytes_required(
                                                          world, stereo_camera_info(options.stereo),
                                                          options.stereo.renderer)
                                                    : 0;
  return sizeof(SimBackend) + stereo + cells * (sizeof(std::uint8_t) + sizeof(float)) +
         options.imu.queue_capacity * sizeof(hal::ImuSample) + pixels * sizeof(float) +
         columns * (sizeof(float) + 2 * sizeof(double));
}

Status SimBackend::init(const World& world, const SimOptions& options, std::uint64_t seed) {
  initialised_ = false;
  Status status = options.validate();
  if (!status) return status;
  world_ = world;
  if (!(status = world_.validate())) return status.with_context("SimBackend::init");
  world_.compute_clearance();
  options_ = options;
  const double start_distance = world_.distance_to_obstacle_m(
      world_.start.position(), options.robot.footprint_radius_m + 1.0);
  if (start_distance < options.robot.footprint_radius_m)
    return Status::error("SimBackend::init: world '" + world_.name + "' start (" +
                         std::to_string(world_.start.x) + ", " + std::to_string(world_.start.y) +
                         ") m has clearance " + std::to_string(start_distance) +
                         " m, less than the footprint radius " +
                         std::to_string(options.robot.footprint_radius_m) + " m");

  const double drift = options.drift_scale;
  Random calibration(derive_seed(seed, static_cast<std::uint64_t>(SimStream::encoder_calibration)));
  const double common = calibration.normal() * options.odometry.scale_error_sigma * drift;
  left_scale_ =
      1.0 + common + calibration.normal() * options.odometry.wheel_scale_error_sigma * drift;
  right_scale_ =
      1.0 + common + calibration.normal() * options.odometry.wheel_scale_error_sigma * drift;
  // Drawn after the wheel scales, so each seed keeps the wheel scales it had before.
  track_width_scale_ =
      1.0 + calibration.normal() * options.odometry.track_width_error_sigma * drift;
  encoder_random_.reseed(derive_seed(seed, static_cast<std::uint64_t>(SimStream::encoder_slip)));
  gyro_random_.reseed(derive_seed(seed, static_cast<std::uint64_t>(SimStream::gyro)));
  accel_random_.reseed(derive_seed(seed, static_cast<std::uint64_t>(SimStream::accel)));
  depth_random_.reseed(derive_seed(seed, static_cast<std::uint64_t>(SimStream::depth)));
  faults_.reset(options.faults, derive_seed(seed, static_cast<std::uint64_t>(SimStream::faults)));
  kidnapped_ = false;
  gyro_bias_rad_s_ = gyro_random_.normal() * options.gyro.initial_bias_sigma_rad_s * drift;
  gyro_scale_ = 1.0 + gyro_random_.normal() * options.gyro.scale_error_sigma * drift;

  now_ns_ = 0;
  physics_times_ = TimeGrid::at_rate(options.physics_rate_hz);
  imu_times_ = TimeGrid::at_rate(options.imu.sample_rate_hz);
  depth_times_ = TimeGrid::at_rate(options.depth.frame_rate_hz);

  pose_ = world_.start;
  pose_.yaw = wrap_angle(pose_.yaw);
  yaw_unwrapped_rad_ = pose_.yaw;
  linear_m_s_ = angular_rad_s_ = 0.0;
  target_ = hal::VelocityCommand{};
  in_contact_ = false;
  collisions_ = 0;
  distance_travelled_m_ = 0.0;
  left_wheel_m_ = right_wheel_m_ = 0.0;
  odometry_stamp_ns_ = 0;
  odometry_read_stamp_ns_ = -1;

  last_gyro_z_ = 0.0;
  imu_last_yaw_rad_ = yaw_unwrapped_rad_;
  imu_last_linear_m_s_ = 0.0;
  imu_last_ns_ = 0;
  imu_queue_.assign(options.imu.queue_capacity, hal::ImuSample{});
  imu_head_ = imu_count_ = 0;
  imu_overflow_ = 0;

  const DepthSimOptions& d = options.depth;
  depth_info_ = hal::DepthSensorInfo{};
  depth_info_.intrinsics = pinhole_from_fov(d.width_px, d.height_px, d.horizontal_fov_rad);
  depth_info_.min_range_m = d.min_range_m;
  depth_info_.max_range_m = d.max_range_m;
  depth_info_.mount = d.mount;
  depth_info_.frame_rate_hz = d.frame_rate_hz;
  depth_frame_.assign(static_cast<std::size_t>(d.width_px) * d.height_px, 0.0f);
  depth_planar_.assign(static_cast<std::size_t>(d.width_px), 0.0f);
  depth_incidence_.assign(static_cast<std::size_t>(d.width_px), 0.0);
  depth_ray_angle_.assign(static_cast<std::size_t>(d.width_px), 0.0);
  for (int c = 0; c < d.width_px; ++c)
    depth_ray_angle_[c] =
        -std::atan((c - depth_info_.intrinsics.cx_px) / depth_info_.intrinsics.fx_px);
  depth_sequence_ = depth_read_sequence_ = 0;

  const StereoSimOptions& s = options.stereo;
  stereo_info_ = stereo_camera_info(s);
  stereo_times_ = TimeGrid::at_rate(s.frame_rate_hz);
  stereo_times_.next_ns = 0;  // the first capture is due at once
  exposure_ = 1.0;
  exposure_random_.reseed(derive_seed(seed, static_cast<std::uint64_t>(SimStream::exposure)));
  if (s.enabled) {
    status =
        stereo_renderer_.init(world_, stereo_info_, s.renderer,
                              derive_seed(seed, static_cast<std::uint64_t>(SimStream::stereo)));
    if (!status) return status.with_context("SimBackend::init: stereo camera");
  }

  initialised_ = true;
  render_depth(0);  // the first frame exists at t = 0
  return Status::ok();
}

void SimBackend::advance_to(hal::TimeNs t_ns) {
  if (!initialised_ || t_ns <= now_ns_) return;
  const double dt_s = static_cast<double>(physics_times_.period_ns) * 1e-9;
  while (physics_times_.next_ns <= t_ns) {
    const hal::TimeNs step_ns = physics_times_.next_ns;
    if (!kidnapped_ && options_.faults.kidnap_at_s >= 0.0 &&
        step_ns >= hal::from_seconds(options_.faults.kidnap_at_s)) {
      kidnapped_ = true;
      kidnap();
    }
    physics_step(dt_s, step_ns);
    odometry_stamp_ns_ = step_ns;
    while (imu_times_.pass(step_ns)) sample_imu(step_ns);
    while (depth_times_.pass(step_ns)) render_depth(step_ns);
    physics_times_.next_ns += physics_times_.period_ns;
  }
  now_ns_ = t_ns;
}

}  // namespace sae::sim
