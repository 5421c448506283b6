#include "fsm/missions/route_mission.hpp"

#include <cmath>
#include <limits>

namespace sae::fsm {

Status RouteOptions::validate() const {
  ValidationReport report("route");
  const auto whole = ValidationReport::Numbers::whole;
  report.require_range("capacity", capacity, 1, 1000000, "waypoints", whole);
  report.require_range("max_retries", max_retries, 0, 100, "", whole);
  report.require_range("goal_tolerance_m", goal_tolerance_m, 0.01, 5.0, "m");
  return report.status();
}

Status RouteMission::reserve(const RouteOptions& options) {
  const Status valid = options.validate();
  if (!valid) return valid;
  options_ = options;
  route_.reserve_capacity(options.capacity);
  plan_.reserve(options.capacity);
  return Status::ok();
}

std::size_t RouteMission::bytes_required() const {
  return FixedVector<Point2>::bytes_for(options_.capacity) +
         algos::Plan::bytes_required(options_.capacity);
}

Status RouteMission::set_route(const Point2* waypoints, std::size_t count) {
  if (count > route_.capacity())
    return Status::error("route: " + std::to_string(count) + " waypoints exceed the capacity of " +
                         std::to_string(route_.capacity()));
  if (count == 0) return Status::error("route: no waypoints");
  route_.clear();
  for (std::size_t i = 0; i < count; ++i) {
    if (!std::isfinite(waypoints[i].x) || !std::isfinite(waypoints[i].y))
      return Status::error("route: waypoint " + std::to_string(i) + " is not finite");
    route_.push_back(waypoints[i]);
  }
  return Status::ok();
}

void RouteMission::send_from(std::size_t first, MotionPort& motion) {
  plan_.kind = algos::PlanKind::follow_path;
  plan_.path.clear();
  for (std::size_t i = first; i < route_.size(); ++i) plan_.path.push_back(route_[i]);
  plan_.final_yaw_rad.reset();
  plan_.position_tolerance_m = options_.goal_tolerance_m;
  plan_.plan_id = next_plan_id_++;
  plan_.planner_id = 1;
  active_plan_id_ = plan_.plan_id;
  motion.send(plan_);
}

void RouteMission::tick(const MissionInput& input, MotionPort& motion) {
  if (state_ != MissionState::running) return;
  if (!started_) {
    started_ = true;
    send_from(0, motion);
    return;
  }
  const algos::MotionStatus& m = *input.motion;
  if (m.plan_id != active_plan_id_) return;
  switch (m.outcome) {
    case algos::MotionOutcome::reached:
      state_ = MissionState::succeeded;
      termination_ = "route completed";
      return;
    case algos::MotionOutcome::failed_blocked:
    case algos::MotionOutcome::failed_timeout:
    case algos::MotionOutcome::failed_no_progress:
    case algos::MotionOutcome::cancelled: {
      if (m.outcome != algos::MotionOutcome::cancelled && ++retries_ > options_.max_retries) {
        state_ = MissionState::failed;
        termination_ = "route failed: motion planner gave up after retries";
        return;
      }
      // Resume from the waypoint nearest the robot (never backwards past it).
      std::size_t nearest = 0;
      double best = std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < route_.size(); ++i) {
        const double d = distance(route_[i], input.pose.position());
        if (d < best) best = d, nearest = i;
      }
      send_from(nearest, motion);
      return;
    }
    case algos::MotionOutcome::rejected:
      state_ = MissionState::failed;
      termination_ = "route failed: plan rejected by the motion planner";
      return;
    default:
      return;
  }
}

}  // namespace sae::fsm
