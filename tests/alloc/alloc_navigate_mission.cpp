// No heap allocation in NavigateMission::tick() after reserve() and set_goals(): a counting global
// operator new around every tick of a scripted run through every state (goals reached, a blocked
// leg and its recovery turn, an abandoned goal, settling at goals and home, done), and of a run
// that ends in SafeStop.
// Built only without sanitizers (tests/alloc/), with sae_counting_new.
#include <catch2/catch.hpp>
#include <set>

#include "engine/allocation_counter.hpp"
#include "fsm/missions/navigate_mission.hpp"
#include "tests/alloc/quiet_port.hpp"
#include "tests/mission_room.hpp"

using namespace sae;
using namespace sae::fsm;

namespace {
using sae::test::QuietPort;

std::uint64_t run(NavigateMission& mission, WorldSnapshot& snap, bool fail_everything,
                  std::uint64_t& plans, std::set<StateId>* visited) {
  QuietPort port;
  port.last.reserve(4096);
  MissionInput input;
  input.snapshot = &snap;
  input.motion = &port.status;
  std::uint64_t allocations = 0;
  std::uint64_t active_ticks = 0;
  for (int tick = 0; tick < 3000 && mission.state() == MissionState::running; ++tick) {
    input.now_ns = hal::from_seconds(0.1 * (tick + 1));
    ++snap.sequence;
    snap.stamp_ns = input.now_ns;
    input.snapshot_is_new = true;
    if (port.status.outcome == algos::MotionOutcome::active && ++active_ticks % 5 == 0) {
      // Plans 3 and 5 (goal 2's leg, then the same leg after the recovery turn) are blocked:
      // a recovery turn and an abandoned goal; the others are reached where they lead.
      const bool blocked = fail_everything || port.plans == 3 || port.plans == 5;
      port.status.outcome =
          blocked ? algos::MotionOutcome::failed_blocked : algos::MotionOutcome::reached;
      if (!blocked && port.last.kind == algos::PlanKind::follow_path && !port.last.path.empty())
        input.pose = {port.last.path.back().x, port.last.path.back().y, 0.0};
    }
    const std::uint64_t before = sae::engine::allocation_counts().allocations;
    mission.tick(input, port);
    allocations += sae::engine::allocation_counts().allocations - before;
    if (visited) visited->insert(mission.current_state());
  }
  plans = port.plans;
  return allocations;
}
}  // namespace

TEST_CASE("NavigateMission::tick does not allocate after reserve") {
  REQUIRE(sae::engine::allocation_counting_enabled());
  algos::OccupancyGrid geometry;
  WorldSnapshot snap;
  REQUIRE(sae::test::build_room(geometry, snap));
  snap.keyframes.reserve_capacity(4);
  NavigateOptions o;
  o.explorer.costmap.footprint_radius_m = 0.17;
  o.max_leg_attempts = 2;
  const Pose2 goals[6] = {{1, 0, 0}, {1, 1, 1}, {-1, 1, 2}, {-1, -1, 3}, {2, -2, -1}, {0, 2, 0}};

  NavigateMission mission;
  REQUIRE(mission.reserve(o, geometry));
  REQUIRE(mission.set_goals(goals, 6));
  std::uint64_t plans = 0;
  std::set<StateId> visited;
  const std::uint64_t allocations = run(mission, snap, false, plans, &visited);
  CHECK(mission.state() == MissionState::succeeded);
  CHECK(visited.count(NavigateMission::kToGoal) == 1);
  CHECK(visited.count(NavigateMission::kRecover) == 1);
  CHECK(visited.count(NavigateMission::kSettle) == 1);
  CHECK(visited.count(NavigateMission::kReturnHome) == 1);
  CHECK(mission.statistics().goals_abandoned >= 1);
  CHECK(plans == 9);  // 6 legs, goal 2 twice with a turn between, home
  CHECK(allocations == 0);

  NavigateMission stuck;
  REQUIRE(stuck.reserve(o, geometry));
  REQUIRE(stuck.set_goals(goals, 6));
  CHECK(run(stuck, snap, true, plans, nullptr) == 0);
  CHECK(stuck.state() == MissionState::failed);
}
