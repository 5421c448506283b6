// The simulated base: its HAL face (SimDrive: commands, wheel odometry, the bumper) and the
// physics behind it, acceleration-limited motion on exact arcs, contact with the world, wheel
// encoders with scale errors and slip, and the robot moved by hand (teleport, kidnap).
#include <algorithm>
#include <cmath>

#include "platform/sim/sim_backend.hpp"

namespace sae::sim {

namespace {
double clamp(double value, double lo, double hi) { return std::min(hi, std::max(lo, value)); }
}  // namespace

namespace detail {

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
  if (b.read_refused(b.options_.faults.odometry_fault, b.faults_.counters().odometry_fault_reads))
    return hal::ReadResult::fault;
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

}  // namespace detail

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

}  // namespace sae::sim
