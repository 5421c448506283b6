#include "platform/sim/sim_backend.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sae::sim {

namespace {
constexpr double kGravity_m_s2 = 9.80665;

double clamp(double value, double lo, double hi) { return std::min(hi, std::max(lo, value)); }

hal::TimeNs period_ns(double rate_hz) {
  return static_cast<hal::TimeNs>(std::llround(1e9 / rate_hz));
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

hal::DepthSensorInfo SimDepth::info() const { return backend_.depth_info_; }
hal::ReadResult SimDepth::read(hal::DepthFrame& frame) {
  SimBackend& b = backend_;
  if (!b.initialised_) return hal::ReadResult::fault;
  if (b.options_.faults.depth_fault.contains(b.now_ns_)) {
    ++b.faults_.counters().depth_fault_reads;
    return hal::ReadResult::fault;
  }
  if (b.depth_sequence_ == b.depth_read_sequence_) return hal::ReadResult::no_new_data;
  if (frame.depth_m.size() != b.depth_frame_.size()) return hal::ReadResult::fault;
  std::copy(b.depth_frame_.begin(), b.depth_frame_.end(), frame.depth_m.begin());
  frame.width_px = b.depth_info_.intrinsics.width_px;
  frame.height_px = b.depth_info_.intrinsics.height_px;
  frame.stamp_ns = b.depth_stamp_ns_;
  frame.sequence = b.depth_sequence_;
  b.depth_read_sequence_ = b.depth_sequence_;
  return hal::ReadResult::new_data;
}

hal::ImuInfo SimImu::info() const {
  hal::ImuInfo info;
  info.sample_rate_hz = backend_.options_.imu.sample_rate_hz;
  info.gyro_full_scale_rad_s = backend_.options_.imu.gyro_full_scale_rad_s;
  return info;
}
std::size_t SimImu::read(hal::ImuSample* out, std::size_t capacity) {
  SimBackend& b = backend_;
  const std::size_t n = std::min(capacity, b.imu_count_);
  const std::size_t size = b.imu_queue_.size();
  for (std::size_t i = 0; i < n; ++i) out[i] = b.imu_queue_[(b.imu_head_ + i) % size];
  if (size > 0) b.imu_head_ = (b.imu_head_ + n) % size;
  b.imu_count_ -= n;
  return n;
}

hal::BaseLimits SimDrive::limits() const {
  const SimOptions& o = backend_.options_;
  hal::BaseLimits limits;
  limits.max_linear_m_s = o.limits.max_linear_m_s;
  limits.max_angular_rad_s = o.limits.max_angular_rad_s;
  limits.max_linear_accel_m_s2 = o.limits.max_linear_accel_m_s2;
  limits.max_angular_accel_rad_s2 = o.limits.max_angular_accel_rad_s2;
  limits.wheel_base_m = o.robot.wheel_base_m;
  limits.footprint_radius_m = o.robot.footprint_radius_m;
  return limits;
}
void SimDrive::command(const hal::VelocityCommand& command) {
  const DriveLimitOptions& l = backend_.options_.limits;
  // A non-finite command is treated as stop: the base must never integrate NaN.
  const double v = std::isfinite(command.linear_m_s) ? command.linear_m_s : 0.0;
  const double w = std::isfinite(command.angular_rad_s) ? command.angular_rad_s : 0.0;
  backend_.target_.linear_m_s = clamp(v, -l.max_linear_m_s, l.max_linear_m_s);
  backend_.target_.angular_rad_s = clamp(w, -l.max_angular_rad_s, l.max_angular_rad_s);
}
hal::ReadResult SimDrive::read_odometry(hal::WheelOdometry& odometry) {
  SimBackend& b = backend_;
  if (!b.initialised_) return hal::ReadResult::fault;
  if (b.options_.faults.odometry_fault.contains(b.now_ns_)) {
    ++b.faults_.counters().odometry_fault_reads;
    return hal::ReadResult::fault;
  }
  if (b.odometry_stamp_ns_ == b.odometry_read_stamp_ns_) return hal::ReadResult::no_new_data;
  odometry.stamp_ns = b.odometry_stamp_ns_;
  odometry.left_wheel_m = b.left_wheel_m_;
  odometry.right_wheel_m = b.right_wheel_m_;
  b.odometry_read_stamp_ns_ = b.odometry_stamp_ns_;
  return hal::ReadResult::new_data;
}
hal::BumperState SimDrive::bumper() const {
  hal::BumperState state;
  state.pressed = backend_.bumper_pressed();
  return state;
}

hal::StereoCameraInfo SimStereo::info() const { return backend_.stereo_info_; }
hal::ReadResult SimStereo::read(hal::StereoFrame& frame) {
  SimBackend& b = backend_;
  if (!b.initialised_ || !b.options_.stereo.enabled) return hal::ReadResult::no_new_data;
  if (b.options_.faults.stereo_fault.contains(b.now_ns_)) {
    ++b.faults_.counters().stereo_fault_reads;
    return hal::ReadResult::fault;
  }
  if (b.now_ns_ < b.next_stereo_ns_) return hal::ReadResult::no_new_data;
  if (b.faults_.drop_stereo_frame()) {
    // The capture is lost; the next one is a frame period later.
    ++b.faults_.counters().stereo_frames_dropped;
    b.next_stereo_ns_ = (b.now_ns_ / b.stereo_period_ns_ + 1) * b.stereo_period_ns_;
    return hal::ReadResult::no_new_data;
  }
  const StereoSimOptions& s = b.options_.stereo;
  b.exposure_ = std::clamp(b.exposure_ + s.exposure_step_sigma * b.exposure_random_.normal(),
                           s.exposure_min, s.exposure_max);
  const Pose2 camera_pose = b.pose_.compose(s.mount);
  if (b.stereo_renderer_.render(camera_pose, b.exposure_, frame) != RenderResult::rendered)
    return hal::ReadResult::fault;  // frame not allocated to the camera size
  frame.stamp_ns = b.now_ns_;
  // The next capture is the first frame-grid time after now.
  b.next_stereo_ns_ = (b.now_ns_ / b.stereo_period_ns_ + 1) * b.stereo_period_ns_;
  return hal::ReadResult::new_data;
}

}  // namespace detail

// ------------------------------------------------------------------------------------------------

SimBackend::SimBackend()
    : clock_(*this), depth_(*this), imu_(*this), drive_(*this), stereo_(*this) {}

hal::Hal SimBackend::hal() { return hal::Hal{clock_, depth_, imu_, drive_, stereo_}; }

hal::StereoCameraInfo stereo_camera_info(const StereoSimOptions& s) {
  hal::StereoCameraInfo info;
  // The same pinhole model as the depth sensor's (pixel centres at integer coordinates).
  info.intrinsics.width_px = s.width_px;
  info.intrinsics.height_px = s.height_px;
  info.intrinsics.fx_px = 0.5 * s.width_px / std::tan(0.5 * s.horizontal_fov_rad);
  info.intrinsics.fy_px = info.intrinsics.fx_px;
  info.intrinsics.cx_px = 0.5 * (s.width_px - 1);
  info.intrinsics.cy_px = 0.5 * (s.height_px - 1);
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
  physics_period_ns_ = period_ns(options.physics_rate_hz);
  imu_period_ns_ = period_ns(options.imu.sample_rate_hz);
  depth_period_ns_ = period_ns(options.depth.frame_rate_hz);
  next_physics_ns_ = physics_period_ns_;
  next_imu_ns_ = imu_period_ns_;
  next_depth_ns_ = depth_period_ns_;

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
  depth_info_.intrinsics.width_px = d.width_px;
  depth_info_.intrinsics.height_px = d.height_px;
  // Pixel centres at integer coordinates; the outer pixel edges lie exactly on the FoV edges.
  depth_info_.intrinsics.fx_px = 0.5 * d.width_px / std::tan(0.5 * d.horizontal_fov_rad);
  depth_info_.intrinsics.fy_px = depth_info_.intrinsics.fx_px;
  depth_info_.intrinsics.cx_px = 0.5 * (d.width_px - 1);
  depth_info_.intrinsics.cy_px = 0.5 * (d.height_px - 1);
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
  stereo_period_ns_ = period_ns(s.frame_rate_hz);
  next_stereo_ns_ = 0;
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
  const double dt_s = static_cast<double>(physics_period_ns_) * 1e-9;
  while (next_physics_ns_ <= t_ns) {
    const hal::TimeNs step_ns = next_physics_ns_;
    if (!kidnapped_ && options_.faults.kidnap_at_s >= 0.0 &&
        step_ns >= hal::from_seconds(options_.faults.kidnap_at_s)) {
      kidnapped_ = true;
      kidnap();
    }
    physics_step(dt_s, step_ns);
    odometry_stamp_ns_ = step_ns;
    while (next_imu_ns_ <= step_ns) {
      sample_imu(step_ns);
      next_imu_ns_ += imu_period_ns_;
    }
    while (next_depth_ns_ <= step_ns) {
      render_depth(step_ns);
      next_depth_ns_ += depth_period_ns_;
    }
    next_physics_ns_ += physics_period_ns_;
  }
  now_ns_ = t_ns;
}

namespace {
// Exact constant-velocity arc.
Pose2 integrate_arc(const Pose2& pose, double linear_m, double angle_rad) {
  Pose2 next = pose;
  if (std::abs(angle_rad) < 1e-12) {
    next.x += linear_m * std::cos(pose.yaw);
    next.y += linear_m * std::sin(pose.yaw);
  } else {
    const double radius = linear_m / angle_rad;
    next.x += radius * (std::sin(pose.yaw + angle_rad) - std::sin(pose.yaw));
    next.y -= radius * (std::cos(pose.yaw + angle_rad) - std::cos(pose.yaw));
  }
  next.yaw = wrap_angle(pose.yaw + angle_rad);
  return next;
}
}  // namespace

bool SimBackend::bumper_pressed() const {
  if (!in_contact_) return false;
  // The bumper covers the front half of the footprint: pressed when the touching obstacle lies
  // within +-90 deg of the heading.
  const double reach = options_.robot.footprint_radius_m + options_.robot.contact_margin_m;
  Point2 nearest;
  const double d = world_.nearest_obstacle_m(pose_.position(), reach, nearest);
  if (d >= reach) return false;
  const double dx = nearest.x - pose_.x, dy = nearest.y - pose_.y;
  return dx * std::cos(pose_.yaw) + dy * std::sin(pose_.yaw) > 0.0;
}

bool SimBackend::footprint_free(const Pose2& pose) const {
  const double radius = options_.robot.footprint_radius_m;
  const Point2 p = pose.position();
  // The clearance raster is exact at cell centres; the conservative margin covers the offset of p
  // within its cell and the half-extent of the obstacle cell.
  if (world_.clearance_at(p) - world_.resolution_m * 1.4142135623730951 > radius) return true;
  return world_.distance_to_obstacle_m(p, radius + world_.resolution_m) >= radius;
}

void SimBackend::physics_step(double dt_s, hal::TimeNs step_ns) {
  const DriveLimitOptions& l = options_.limits;
  linear_m_s_ += clamp(target_.linear_m_s - linear_m_s_, -l.max_linear_accel_m_s2 * dt_s,
                       l.max_linear_accel_m_s2 * dt_s);
  angular_rad_s_ += clamp(target_.angular_rad_s - angular_rad_s_,
                          -l.max_angular_accel_rad_s2 * dt_s, l.max_angular_accel_rad_s2 * dt_s);
  double linear_m = linear_m_s_ * dt_s;
  double angle_rad = angular_rad_s_ * dt_s;
  bool blocked = false;
  if (linear_m != 0.0) {
    Pose2 next = integrate_arc(pose_, linear_m, angle_rad);
    if (!footprint_free(next)) {
      // Stop at the contact. A round footprint centred on the axle can always turn in place, so
      // the step keeps its full rotation and only the translation is cut: bisect (12 fixed rounds)
      // the largest free fraction of the translation, which keeps the step a single arc.
      double lo = 0.0, hi = 1.0;
      for (int i = 0; i < 12; ++i) {
        const double mid = 0.5 * (lo + hi);
        if (footprint_free(integrate_arc(pose_, mid * linear_m, angle_rad))) {
          lo = mid;
        } else {
          hi = mid;
        }
      }
      linear_m *= lo;
      blocked = true;
    }
  }
  if (linear_m != 0.0 || angle_rad != 0.0) pose_ = integrate_arc(pose_, linear_m, angle_rad);
  yaw_unwrapped_rad_ += angle_rad;
  distance_travelled_m_ += std::abs(linear_m);
  if (blocked) {
    linear_m_s_ = 0.0;
    if (!in_contact_) ++collisions_;
    in_contact_ = true;
  } else if (in_contact_) {
    const double release = options_.robot.footprint_radius_m + options_.robot.contact_margin_m;
    if (world_.distance_to_obstacle_m(pose_.position(), release + world_.resolution_m) >= release)
      in_contact_ = false;
  }

  // Encoders see the motion actually made, with per-run scale errors and white slip.
  const double half_base = 0.5 * options_.robot.wheel_base_m * track_width_scale_;
  double left_true = linear_m - angle_rad * half_base;
  double right_true = linear_m + angle_rad * half_base;
  if (faults_.wheel_slips(step_ns, pose_.x, pose_.y)) {
    // The slipping wheel turns wheel_slip_factor times as far as the ground it covers.
    double& wheel = options_.faults.wheel_slip_wheel == 0 ? left_true : right_true;
    if (wheel != 0.0) ++faults_.counters().wheel_slip_steps;
    wheel *= options_.faults.wheel_slip_factor;
  }
  const double slip = options_.odometry.slip_sigma_m_per_sqrt_m * options_.drift_scale;
  const double left_noise = encoder_random_.normal();
  const double right_noise = encoder_random_.normal();
  if (options_.drift_scale == 0.0) {
    left_wheel_m_ += left_true;
    right_wheel_m_ += right_true;
  } else {
    left_wheel_m_ += left_true * left_scale_ + slip * std::sqrt(std::abs(left_true)) * left_noise;
    right_wheel_m_ +=
        right_true * right_scale_ + slip * std::sqrt(std::abs(right_true)) * right_noise;
  }
}

void SimBackend::sample_imu(hal::TimeNs t_ns) {
  const double dt_s = static_cast<double>(t_ns - imu_last_ns_) * 1e-9;
  if (dt_s <= 0.0) return;
  const double drift = options_.drift_scale;
  const GyroNoiseOptions& g = options_.gyro;
  const double rate_hz = 1.0 / dt_s;
  // Average true rate over the sample interval, so integrating perfect gyro samples gives the
  // true heading exactly.
  const double true_rate = (yaw_unwrapped_rad_ - imu_last_yaw_rad_) / dt_s;
  const double true_accel = (linear_m_s_ - imu_last_linear_m_s_) / dt_s;
  imu_last_yaw_rad_ = yaw_unwrapped_rad_;
  imu_last_linear_m_s_ = linear_m_s_;
  imu_last_ns_ = t_ns;
  gyro_bias_rad_s_ +=
      gyro_random_.normal() * g.bias_random_walk_rad_s_per_sqrt_s * drift * std::sqrt(dt_s);
  const double white = g.white_noise_rad_s_per_sqrt_hz * drift * std::sqrt(rate_hz);
  const double n0 = gyro_random_.normal(), n1 = gyro_random_.normal(), n2 = gyro_random_.normal();
  const double a0 = accel_random_.normal(), a1 = accel_random_.normal(),
               a2 = accel_random_.normal();
  const int spike = faults_.imu_spike();
  if (options_.faults.imu_dropout.contains(t_ns)) {
    ++faults_.counters().imu_samples_dropped;
    return;
  }

  hal::ImuSample sample;
  sample.stamp_ns = t_ns;
  sample.gyro_rad_s[0] = white * n0;
  sample.gyro_rad_s[1] = white * n1;
  double gyro_z = true_rate * (drift == 0.0 ? 1.0 : gyro_scale_) + gyro_bias_rad_s_ + white * n2;
  if (options_.faults.gyro_stuck.contains(t_ns)) {
    gyro_z = last_gyro_z_;
    ++faults_.counters().imu_samples_stuck;
  }
  if (spike != 0) {
    gyro_z += spike * options_.faults.imu_spike_rad_s;
    ++faults_.counters().imu_spikes;
  }
  const double rail = options_.imu.gyro_full_scale_rad_s;
  if (options_.faults.imu_saturation.contains(t_ns)) gyro_z = gyro_z < 0.0 ? -rail : rail;
  if (std::abs(gyro_z) >= rail) {
    gyro_z = gyro_z < 0.0 ? -rail : rail;
    ++faults_.counters().imu_samples_saturated;
  }
  last_gyro_z_ = gyro_z;
  sample.gyro_rad_s[2] = gyro_z;
  const double sigma_a = options_.accel.white_noise_m_s2;
  sample.accel_m_s2[0] = true_accel + sigma_a * a0;
  sample.accel_m_s2[1] = linear_m_s_ * angular_rad_s_ + sigma_a * a1;
  sample.accel_m_s2[2] = kGravity_m_s2 + sigma_a * a2;

  const std::size_t size = imu_queue_.size();
  if (imu_count_ == size) {
    imu_head_ = (imu_head_ + 1) % size;  // drop the oldest
    --imu_count_;
    ++imu_overflow_;
  }
  imu_queue_[(imu_head_ + imu_count_) % size] = sample;
  ++imu_count_;
}

Status SimBackend::teleport(const Pose2& pose) {
  if (!initialised_) return Status::error("sim: teleport before init()");
  if (!std::isfinite(pose.x) || !std::isfinite(pose.y) || !std::isfinite(pose.yaw))
    return Status::error("sim: teleport to a non-finite pose");
  Pose2 target = pose;
  target.yaw = wrap_angle(target.yaw);
  if (!footprint_free(target))
    return Status::error("sim: teleport target (" + std::to_string(pose.x) + ", " +
                         std::to_string(pose.y) + ") is not free for the footprint");
  pose_ = target;
  yaw_unwrapped_rad_ = target.yaw;
  linear_m_s_ = angular_rad_s_ = 0.0;
  target_ = hal::VelocityCommand{};  // set down at rest: the next command starts it again
  imu_last_linear_m_s_ = 0.0;
  in_contact_ = false;
  return Status::ok();
}

void SimBackend::kidnap() {
  const double d = options_.faults.kidnap_distance_m;
  const double c = std::cos(pose_.yaw), s = std::sin(pose_.yaw);
  // Left, right, ahead, behind: the first place the footprint fits.
  const double offsets[4][2] = {{-s * d, c * d}, {s * d, -c * d}, {c * d, s * d}, {-c * d, -s * d}};
  for (const auto& offset : offsets) {
    Pose2 target = pose_;
    target.x += offset[0];
    target.y += offset[1];
    if (!footprint_free(target)) continue;
    // Set down at rest; the heading is kept (the gyro's unwrapped yaw stays continuous).
    pose_ = target;
    linear_m_s_ = angular_rad_s_ = 0.0;
    imu_last_linear_m_s_ = 0.0;
    in_contact_ = false;
    ++faults_.counters().kidnaps;
    return;
  }
}

double SimBackend::cast_ray(const Point2& from, double angle_rad, double max_range_m,
                            double& incidence_rad) const {
  // Amanatides-Woo traversal in cell units.
  const double res = world_.resolution_m;
  const double dx = std::cos(angle_rad), dy = std::sin(angle_rad);
  const double gx = (from.x - world_.origin.x) / res, gy = (from.y - world_.origin.y) / res;
  int column = static_cast<int>(std::floor(gx)), row = static_cast<int>(std::floor(gy));
  incidence_rad = 0.0;
  if (world_.occupied_cell(column, row)) return 0.0;
  const int step_x = dx > 0 ? 1 : -1, step_y = dy > 0 ? 1 : -1;
  const double inf = std::numeric_limits<double>::infinity();
  const double delta_x = dx != 0.0 ? std::abs(1.0 / dx) : inf;
  const double delta_y = dy != 0.0 ? std::abs(1.0 / dy) : inf;
  double t_x = dx != 0.0 ? (dx > 0 ? (column + 1 - gx) : (gx - column)) * delta_x : inf;
  double t_y = dy != 0.0 ? (dy > 0 ? (row + 1 - gy) : (gy - row)) * delta_y : inf;
  const double max_t = max_range_m / res;
  while (true) {
    double t = 0.0;
    bool crossed_x = false;
    if (t_x < t_y) {
      t = t_x;
      column += step_x;
      t_x += delta_x;
      crossed_x = true;
    } else {
      t = t_y;
      row += step_y;
      t_y += delta_y;
    }
    if (t > max_t) return -1.0;
    if (world_.occupied_cell(column, row)) {
      // The face normal is along x for an x crossing, along y otherwise.
      incidence_rad = std::acos(std::min(1.0, crossed_x ? std::abs(dx) : std::abs(dy)));
      return t * res;
    }
  }
}

void SimBackend::render_noiseless(const Pose2& sensor_pose, float* depth_z_m) const {
  const DepthSimOptions& d = options_.depth;
  if (!initialised_) return;  // the ray table exists only after init()
  for (int c = 0; c < d.width_px; ++c) {
    const double relative = depth_ray_angle_[c];
    const double cos_relative = std::cos(relative);
    double incidence = 0.0;
    const double range = cast_ray(sensor_pose.position(), sensor_pose.yaw + relative,
                                  d.max_range_m / cos_relative, incidence);
    const double z = range * cos_relative;
    const bool valid = range >= 0.0 && z >= d.min_range_m && z <= d.max_range_m &&
                       incidence <= d.grazing_dropout_angle_rad;
    depth_z_m[c] = valid ? static_cast<float>(z) : 0.0f;
  }
}

void SimBackend::render_depth(hal::TimeNs t_ns) {
  const DepthSimOptions& d = options_.depth;
  const Pose2 sensor = pose_.compose(d.mount);
  render_noiseless(sensor, depth_planar_.data());
  const FaultOptions& f = options_.faults;
  // One draw each per frame, whether the faults are on or not.
  const bool dropped = faults_.drop_depth_frame();
  const bool max_range_drawn = faults_.max_range_depth_frame();
  const bool blackout = f.depth_blackout.contains(t_ns) || dropped;
  const bool max_range = !blackout && (f.depth_max_range.contains(t_ns) || max_range_drawn);
  if (f.depth_blackout.contains(t_ns))
    ++faults_.counters().depth_blackout_frames;
  else if (dropped)
    ++faults_.counters().depth_dropout_frames;
  if (max_range) ++faults_.counters().depth_max_range_frames;
  for (int row = 0; row < d.height_px; ++row) {
    for (int c = 0; c < d.width_px; ++c) {
      // Draws happen for every pixel so that the stream does not depend on the scene.
      const double n = depth_random_.normal();
      const bool dropout = depth_random_.bernoulli(d.random_dropout_probability);
      const double z = depth_planar_[c];
      float value = 0.0f;
      if (max_range) {
        value = static_cast<float>(d.max_range_m);
      } else if (z > 0.0 && !dropout && !blackout) {
        const double noisy = z + n * (d.noise_sigma_base_m + d.noise_sigma_quadratic_per_m * z * z);
        value = noisy > 0.0 ? static_cast<float>(noisy) : 0.0f;
      }
      depth_frame_[static_cast<std::size_t>(row) * d.width_px + c] = value;
    }
  }
  depth_stamp_ns_ = t_ns;
  ++depth_sequence_;
}

}  // namespace sae::sim
