// The navigation mission (fsm/missions/navigate_mission.hpp) against a hand-worked trace: an empty
// 6 m x 6 m room with walls, two goals, a scripted motion planner (a fake port that ends plans when
// told). The trace: goal 0 reached at its heading, 2 s standing there (settle); goal 1's leg
// blocked -> recovery turn (+2 pi at 0.5 rad/s) -> the leg again -> reached, settle; return home
// with heading 0 -> settle -> done. Then a correction at the goal that sends the robot back,
// abandonment, SafeStop on repeated failures and on invalid input, and the refusals.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "fsm/missions/navigate_mission.hpp"
#include "tests/mission_room.hpp"

using namespace sae;
using namespace sae::fsm;

namespace {

struct ScriptedPort : MotionPort {
  algos::MotionStatus status;
  std::vector<algos::Plan> plans;
  int cancels = 0;
  void send(const algos::Plan& plan) override {
    algos::Plan copy;
    copy.reserve(plan.path.size() + 1);
    copy.assign_from(plan);
    plans.push_back(copy);
    status.previous.plan_id = status.plan_id;
    status.previous.outcome = status.outcome == algos::MotionOutcome::active
                                  ? algos::MotionOutcome::preempted
                                  : status.outcome;
    status.plan_id = plan.plan_id;
    status.kind = plan.kind;
    status.outcome = algos::MotionOutcome::active;
  }
  void cancel() override {
    ++cancels;
    if (status.outcome == algos::MotionOutcome::active)
      status.outcome = algos::MotionOutcome::cancelled;
  }
  void set_uncertainty_reference(std::uint32_t) override {}
  void end(algos::MotionOutcome o) { status.outcome = o; }
};

struct Room {
  algos::OccupancyGrid geometry;
  WorldSnapshot snap;
  Room() {
    REQUIRE(test::build_room(geometry, snap));
    snap.keyframes.reserve_capacity(4);
  }
};

struct Driver {
  NavigateMission& mission;
  Room& room;
  ScriptedPort port;
  MissionInput input;
  double t_s = 0.0;
  Driver(NavigateMission& m, Room& r) : mission(m), room(r) {
    input.snapshot = &room.snap;
    input.motion = &port.status;
  }
  void tick() {
    t_s += 0.1;
    input.now_ns = hal::from_seconds(t_s);
    // A new snapshot every tick (the planners retry a failed plan on a new one only).
    ++room.snap.sequence;
    room.snap.stamp_ns = input.now_ns;
    input.snapshot_is_new = true;
    mission.tick(input, port);
  }
  // Ticks until a new plan is sent (at most `limit` ticks); returns it.
  const algos::Plan& next_plan(int limit = 50) {
    const std::size_t before = port.plans.size();
    for (int i = 0; i < limit && port.plans.size() == before; ++i) tick();
    REQUIRE(port.plans.size() == before + 1);
    return port.plans.back();
  }
};

std::vector<std::string> reasons(const NavigateMission& m) {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < m.transition_count(); ++i) {
    const NavigateTransition& t = m.transition(i);
    out.push_back(std::string(t.from == kTop ? "(start)" : m.state_name(t.from)) + " -> " +
                  m.state_name(t.to) + ": " + t.reason);
  }
  return out;
}

NavigateOptions room_options() {
  NavigateOptions o;
  o.explorer.costmap.footprint_radius_m = 0.17;
  return o;
}

}  // namespace

TEST_CASE("navigation: goals, a recovery turn, home, against a hand-worked trace") {
  Room room;
  NavigateMission mission;
  REQUIRE(mission.reserve(room_options(), room.geometry));
  const Pose2 goals[2] = {{1.0, 0.0, 0.5}, {1.0, 1.5, -1.0}};
  REQUIRE(mission.set_goals(goals, 2));
  Driver d(mission, room);

  // Goal 0: a path from the robot to (1, 0), then a turn to its heading, the goal tolerance.
  const algos::Plan& p0 = d.next_plan();
  CHECK(p0.kind == algos::PlanKind::follow_path);
  CHECK(p0.planner_id == kNavigatePlannerGoal);
  REQUIRE(p0.final_yaw_rad.has_value());
  CHECK(*p0.final_yaw_rad == 0.5);
  CHECK(p0.position_tolerance_m == Approx(0.15));
  REQUIRE(!p0.path.empty());
  CHECK(std::hypot(p0.path.back().x - 1.0, p0.path.back().y - 0.0) < 0.05);
  d.port.end(algos::MotionOutcome::reached);
  d.input.pose = {1.0, 0.0, 0.5};
  d.tick();
  CHECK(mission.current_state() == NavigateMission::kSettle);
  // settle_s = 2 s at 0.1 s a tick: 19 more ticks stand, the 20th takes goal 1.
  for (int i = 0; i < 18; ++i) d.tick();
  CHECK(mission.current_state() == NavigateMission::kSettle);
  CHECK(mission.goal_records().empty());

  // Goal 1 (the leg is planned in the ticks after the settle).
  const algos::Plan& p1 = d.next_plan();
  CHECK(p1.kind == algos::PlanKind::follow_path);
  CHECK(std::hypot(p1.path.back().x - 1.0, p1.path.back().y - 1.5) < 0.05);
  REQUIRE(mission.goal_records().size() == 1);
  CHECK(mission.goal_records()[0].goal == 0);
  CHECK(mission.goal_records()[0].outcome == GoalOutcome::reached);
  CHECK(mission.goal_records()[0].attempts == 1);

  // Blocked: a recovery turn of +2 pi at 0.5 rad/s, then the same leg again.
  d.port.end(algos::MotionOutcome::failed_blocked);
  const algos::Plan& turn = d.next_plan();
  CHECK(turn.kind == algos::PlanKind::rotate_full_turn);
  CHECK(turn.rotation_rad == Approx(2.0 * kPi));
  CHECK(turn.rotation_rate_rad_s == Approx(0.5));
  CHECK(turn.planner_id == kNavigatePlannerRecovery);
  CHECK(mission.current_state() == NavigateMission::kRecover);
  d.tick();
  CHECK(mission.statistics().recovery_ticks >= 1);
  d.port.end(algos::MotionOutcome::reached);
  const algos::Plan& p1b = d.next_plan();
  CHECK(p1b.kind == algos::PlanKind::follow_path);
  CHECK(std::hypot(p1b.path.back().x - 1.0, p1b.path.back().y - 1.5) < 0.05);
  d.port.end(algos::MotionOutcome::reached);
  d.input.pose = {1.0, 1.5, -1.0};

  // Home after the settle: heading 0 at the end, the home tolerance.
  const algos::Plan& home = d.next_plan();
  CHECK(home.kind == algos::PlanKind::follow_path);
  CHECK(home.planner_id == kNavigatePlannerHome);
  REQUIRE(home.final_yaw_rad.has_value());
  CHECK(*home.final_yaw_rad == 0.0);
  CHECK(std::hypot(home.path.back().x, home.path.back().y) < 0.05);
  REQUIRE(mission.goal_records().size() == 2);
  CHECK(mission.goal_records()[1].attempts == 2);
  d.port.end(algos::MotionOutcome::reached);
  d.input.pose = {0.05, 0.0, 0.0};
  for (int i = 0; i < 20; ++i) d.tick();
  CHECK(mission.state() == MissionState::running);  // settling at home
  d.tick();
  CHECK(mission.state() == MissionState::succeeded);
  CHECK(std::string(mission.termination()) == "navigation complete: home reached");

  const std::vector<std::string> expected = {
      "(start) -> to_goal: start",
      "to_goal -> settle: at the goal: settle",
      "settle -> to_goal: settled at the goal: next goal",
      "to_goal -> recover: leg failed: recovery turn",
      "recover -> to_goal: recovery turn done: retry the leg",
      "to_goal -> settle: at the goal: settle",
      "settle -> return_home: settled at the last goal: return home",
      "return_home -> settle: at home: settle",
      "settle -> done: home reached",
  };
  CHECK(reasons(mission) == expected);
  const NavigateStatistics& st = mission.statistics();
  CHECK(st.goals_reached == 2);
  CHECK(st.goals_abandoned == 0);
  CHECK(st.recoveries == 1);
  CHECK(st.motion_failures == 1);
  CHECK(st.plans_sent == 5);
  CHECK(st.reapproaches == 0);
  CHECK(st.home_reached);
  // At most one plan per tick over the whole run: 5 plans, each from its own tick.
  CHECK(d.port.plans.size() == 5);
}

TEST_CASE("navigation: a correction at the goal sends the robot back, at most twice") {
  Room room;
  NavigateMission mission;
  REQUIRE(mission.reserve(room_options(), room.geometry));
  const Pose2 goal{1.0, 0.0, 0.0};
  REQUIRE(mission.set_goals(&goal, 1));
  Driver d(mission, room);
  for (int approach = 0; approach < 3; ++approach) {
    const algos::Plan& p = d.next_plan();
    CHECK(p.planner_id == kNavigatePlannerGoal);
    d.port.end(algos::MotionOutcome::reached);
    // A relocalisation at the goal moved the believed pose 0.3 m away: beyond 0.15 + 0.10 m.
    d.input.pose = {1.0, 0.3, 0.0};
  }
  // The third time the goal counts as reached (max_reapproaches = 2) and the robot goes home.
  const algos::Plan& home = d.next_plan();
  CHECK(home.planner_id == kNavigatePlannerHome);
  CHECK(mission.statistics().reapproaches == 2);
  REQUIRE(mission.goal_records().size() == 1);
  CHECK(mission.goal_records()[0].outcome == GoalOutcome::reached);
  const std::vector<std::string> log = reasons(mission);
  REQUIRE(log.size() == 7);
  CHECK(log[2] == "settle -> to_goal: relocalised off the goal: approach again");
  CHECK(log[4] == "settle -> to_goal: relocalised off the goal: approach again");
  CHECK(log[6] == "settle -> return_home: settled at the last goal: return home");
}

TEST_CASE("navigation: a goal is abandoned after max_leg_attempts failures") {
  Room room;
  NavigateOptions o = room_options();
  o.max_leg_attempts = 2;
  NavigateMission mission;
  REQUIRE(mission.reserve(o, room.geometry));
  const Pose2 goals[2] = {{1.0, 0.0, 0.0}, {-1.0, 0.0, 0.0}};
  REQUIRE(mission.set_goals(goals, 2));
  Driver d(mission, room);
  d.next_plan();
  d.port.end(algos::MotionOutcome::failed_timeout);
  CHECK(d.next_plan().kind == algos::PlanKind::rotate_full_turn);
  d.port.end(algos::MotionOutcome::reached);
  d.next_plan();
  d.port.end(algos::MotionOutcome::failed_no_progress);
  // The second failure abandons goal 0: goal 1 next, no turn.
  const algos::Plan& p = d.next_plan();
  CHECK(p.kind == algos::PlanKind::follow_path);
  CHECK(std::hypot(p.path.back().x + 1.0, p.path.back().y) < 0.05);
  REQUIRE(mission.goal_records().size() == 1);
  CHECK(mission.goal_records()[0].outcome == GoalOutcome::abandoned);
  CHECK(mission.goal_records()[0].attempts == 2);
  CHECK(mission.statistics().goals_abandoned == 1);
  // Preempted by someone else is not a failure: the leg is re-planned, no turn.
  d.port.end(algos::MotionOutcome::preempted);
  CHECK(d.next_plan().kind == algos::PlanKind::follow_path);
  CHECK(mission.statistics().motion_failures == 2);
  CHECK(reasons(mission).back() == "to_goal -> to_goal: goal abandoned: next goal");
}

TEST_CASE("navigation: repeated motion failures end in SafeStop with one stop plan") {
  Room room;
  NavigateOptions o = room_options();
  o.max_consecutive_motion_failures = 3;
  o.max_leg_attempts = 10;
  NavigateMission mission;
  REQUIRE(mission.reserve(o, room.geometry));
  const Pose2 goal{1.0, 0.0, 0.0};
  REQUIRE(mission.set_goals(&goal, 1));
  Driver d(mission, room);
  d.next_plan();                                     // leg
  d.port.end(algos::MotionOutcome::failed_blocked);  // 1
  d.next_plan();                                     // turn
  d.port.end(algos::MotionOutcome::failed_blocked);  // 2
  d.next_plan();                                     // leg again
  d.port.end(algos::MotionOutcome::failed_blocked);  // 3: stuck
  const algos::Plan& stop = d.next_plan();
  CHECK(stop.kind == algos::PlanKind::stop);
  CHECK(mission.state() == MissionState::failed);
  CHECK(std::string(mission.termination()) == "repeated motion failures");
  for (int i = 0; i < 20; ++i) d.tick();
  CHECK(d.port.plans.size() == 4);  // one stop plan only
}

TEST_CASE("navigation: invalid input ends in SafeStop after max_consecutive_invalid_inputs") {
  Room room;
  NavigateMission mission;
  REQUIRE(mission.reserve(room_options(), room.geometry));
  Driver d(mission, room);
  d.tick();
  d.input.pose.x = std::nan("");
  for (int i = 0; i < 4; ++i) d.tick();
  CHECK(mission.state() == MissionState::running);  // transients pass
  d.tick();
  CHECK(mission.state() == MissionState::failed);
  CHECK(std::string(mission.termination()) == "invalid input: non-finite robot pose");
}

TEST_CASE("navigation: no goals goes straight home; refusals name the problem") {
  Room room;
  NavigateMission mission;
  NavigateOptions bad = room_options();
  bad.goal_tolerance_m = 0.0;
  NavigateMission refused;
  const Status s = refused.reserve(bad, room.geometry);
  REQUIRE(!s);
  CHECK(s.message().find("navigate.goal_tolerance_m") != std::string::npos);

  NavigateOptions small = room_options();
  small.max_goals = 1;
  REQUIRE(mission.reserve(small, room.geometry));
  const Pose2 two[2] = {{1.0, 0.0, 0.0}, {2.0, 0.0, 0.0}};
  const Status too_many = mission.set_goals(two, 2);
  REQUIRE(!too_many);
  CHECK(too_many.message().find("exceed navigate.max_goals (1)") != std::string::npos);
  const Pose2 nan_goal{0.0, 0.0, std::nan("")};
  CHECK(!mission.set_goals(&nan_goal, 1));
  REQUIRE(mission.set_goals(two, 0));
  Driver d(mission, room);
  d.input.pose = {1.0, 1.0, 0.5};
  const algos::Plan& home = d.next_plan();
  CHECK(home.planner_id == kNavigatePlannerHome);
  CHECK(reasons(mission).back() == "to_goal -> return_home: no goals: return home");
  CHECK(!mission.set_goals(two, 1));  // after the first tick
}
