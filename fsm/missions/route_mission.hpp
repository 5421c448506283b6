#pragma once
// A scripted route: follow a fixed list of map-frame waypoints, then stop. Used by sae-sim before
// the explorer lands and by tests; a failed leg is retried from the nearest waypoint ahead.
// Not on the HSM (unlike the SAE, FE and navigation missions): it has one state that acts
// (following) and two ends, no hierarchy, pause or events beyond the plan's end, so a state
// variable says all a state chart would, in fewer lines than its table.
#include <cstddef>

#include "fsm/missions/mission.hpp"
#include "hal/support/fixed_vector.hpp"
#include "hal/support/status.hpp"

namespace sae::fsm {

struct RouteOptions {
  std::size_t capacity = 4096;     // waypoints
  int max_retries = 3;             // failed legs retried before the route fails
  double goal_tolerance_m = 0.25;  // last waypoint reached within this

  Status validate() const;
};

class RouteMission final : public Mission {
 public:
  Status reserve(const RouteOptions& options);
  // Start-up: the route (map frame). Refused when longer than the capacity.
  Status set_route(const Point2* waypoints, std::size_t count);

  const char* name() const override { return "route"; }
  std::size_t bytes_required() const override;
  void tick(const MissionInput& input, MotionPort& motion) override;
  MissionState state() const override { return state_; }
  const char* termination() const override { return termination_; }
  int retries() const { return retries_; }

 private:
  void send_from(std::size_t first, MotionPort& motion);

  RouteOptions options_;
  FixedVector<Point2> route_;
  algos::Plan plan_;
  std::uint32_t next_plan_id_ = 1;
  std::uint32_t active_plan_id_ = 0;
  bool started_ = false;
  int retries_ = 0;
  MissionState state_ = MissionState::running;
  const char* termination_ = "";
};

}  // namespace sae::fsm
