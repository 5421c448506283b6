// The SAE mission driven by scripted snapshots and a fake motion port (tests/test_sae_support.hpp).
// The golden transition log below was written by hand from the paper's system design (III.E) and
// the state chart in fsm/README.md, not recorded from the implementation.
#include <catch2/catch.hpp>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <string>
#include <vector>

#include "tests/test_sae_support.hpp"

using namespace sae;
using namespace sae::fsm;
using sae::algos::MotionOutcome;
using sae::algos::PlanKind;
using sae::test::SaeRig;

namespace {
std::string log_text(const SaeMission& m) {
  std::string out;
  for (std::size_t i = 0; i < m.transition_count(); ++i) {
    const SaeTransition& t = m.transition(i);
    out +=
        std::string(m.state_name(t.from)) + " -> " + m.state_name(t.to) + " : " + t.reason + "\n";
  }
  return out;
}

// Reaches the current plan and runs a tick, once for each of `states`: the mission must then be
// in that state.
void reach_through(SaeRig& rig, std::initializer_list<StateId> states) {
  for (const StateId expected : states) {
    rig.reach();
    rig.tick();
    INFO("expected " << rig.mission.state_name(expected));
    CHECK(rig.state() == expected);
  }
}
}  // namespace

TEST_CASE("SAE: the full scripted run, with the golden transition log") {
  SaeRig rig;
  // Tick 1: LH-ALC creates the home lighthouse first: two full turns in place.
  rig.add_keyframe(0.0, 0.0);
  rig.tick();
  CHECK(rig.state() == SaeMission::kHomeLighthouse);
  CHECK(rig.mission.keyframe_phase() == algos::KeyframePhase::discovery);
  REQUIRE(rig.port.plans.size() == 1);
  CHECK(rig.port.last().kind == PlanKind::rotate_full_turn);
  CHECK(rig.port.last().rotation_rad == Approx(4.0 * kPi));
  CHECK(rig.port.last().planner_id == kSaePlannerLighthouse);
  // The rotation makes keyframes 1..3, then ends.
  rig.add_keyframe(0.02, 0.0);
  rig.add_keyframe(0.0, 0.02);
  rig.add_keyframe(-0.02, -0.02);
  rig.tick();
  CHECK(rig.port.plans.size() == 1);  // still turning
  rig.reach();
  rig.tick();
  // Home lighthouse made of keyframes 0..3; LH-ALC yields to FE, which sends a frontier goal.
  REQUIRE(rig.mission.lighthouses().size() == 1);
  CHECK(rig.mission.lighthouses()[0].keyframe_count == 4);
  CHECK(rig.mission.lighthouses()[0].position.x == Approx(0.0).margin(1e-12));
  CHECK(rig.state() == SaeMission::kExploring);
  REQUIRE(rig.port.plans.size() == 2);
  CHECK(rig.port.last().kind == PlanKind::follow_path);
  CHECK(rig.port.last().planner_id == kSaePlannerFrontier);
  REQUIRE_FALSE(rig.port.references.empty());
  CHECK(rig.port.references.back() == 0);  // uncertainty reference: home's first keyframe

  // FE drives toward the frontier; a keyframe with a good view score arrives 1.2 m from home.
  rig.pose = {1.2, 0.5, 0.0};
  rig.add_keyframe(1.2, 0.5, 400);
  rig.tick();
  CHECK(rig.state() == SaeMission::kNewLighthouse);
  CHECK(rig.port.last().kind == PlanKind::rotate_full_turn);
  // Turns alternate in direction: home's anticlockwise, this one clockwise.
  CHECK(rig.port.last().rotation_rad == Approx(-2.0 * kPi));
  rig.add_keyframe(1.25, 0.5);
  rig.add_keyframe(1.15, 0.5);
  rig.reach();
  rig.tick();
  // Lighthouse 1 = keyframes 5, 6 (those taken during the rotation); connect to home.
  REQUIRE(rig.mission.lighthouses().size() == 2);
  CHECK(rig.mission.lighthouses()[1].keyframe_count == 2);
  CHECK(rig.mission.lighthouses().keyframe_id(1, 0) == 5);
  CHECK(rig.mission.lighthouses().keyframe_id(1, 1) == 6);
  CHECK(rig.mission.lighthouses()[1].position.x == Approx(1.2));
  CHECK(rig.mission.lighthouses()[1].position.y == Approx(0.5));
  CHECK(rig.state() == SaeMission::kConnectTravel);
  CHECK(rig.port.last().kind == PlanKind::follow_path);
  CHECK(distance(rig.port.last().path.back(), {0.0, 0.0}) < 0.05);
  rig.reach();
  rig.tick();
  CHECK(rig.state() == SaeMission::kConnectRotate);
  CHECK(rig.port.last().kind == PlanKind::rotate_full_turn);
  CHECK(rig.port.last().rotation_rad == Approx(2.0 * kPi));
  rig.reach();
  rig.tick();
  CHECK(rig.state() == SaeMission::kExploring);
  REQUIRE(rig.mission.lighthouses().connections().size() == 1);
  CHECK(rig.mission.lighthouses().connections()[0].from == 1);
  CHECK(rig.mission.lighthouses().connections()[0].to == 0);
  CHECK(rig.mission.lighthouses()[0].revisits == 1);

  // A second good keyframe within lighthouse_spacing_m (1 m) of lighthouse 1: suppressed.
  rig.pose = {1.3, 0.6, 0.0};
  rig.add_keyframe(1.3, 0.6, 500);
  rig.tick();
  CHECK(rig.state() == SaeMission::kExploring);
  CHECK(rig.mission.alc_statistics().suppressed_by_spacing == 1);
  CHECK(rig.mission.lighthouses().size() == 2);

  // The ALC timer: T0 = 100 s from the start (the first tick, t = 0.1 s). Just before: nothing.
  rig.tick(100.05 - rig.t_s);
  CHECK(rig.state() == SaeMission::kExploring);
  rig.tick(100.1 - rig.t_s);
  CHECK(rig.state() == SaeMission::kRevisitTravel);
  CHECK(rig.mission.lh_alc().next_timer_deadline_s() == Approx(100.1 + 150.0));
  // The closest lighthouse to (1.3, 0.6) is lighthouse 1 at (1.2, 0.5).
  CHECK(distance(rig.port.last().path.back(), {1.2, 0.5}) < 0.05);
  rig.reach();
  rig.tick();
  CHECK(rig.state() == SaeMission::kRevisitRotate);
  rig.snap.loop_closures = 1;  // a loop closure during the revisit rotation
  rig.tick();
  rig.reach();
  rig.tick();
  CHECK(rig.state() == SaeMission::kExploring);
  CHECK(rig.mission.alc_statistics().timer == 1);
  CHECK(rig.mission.alc_statistics().with_loop_closure == 1);
  CHECK(rig.mission.lighthouses()[1].revisits_with_loop_closure == 1);

  // The map becomes complete: FE finishes its goal, finds no frontier; discovery ends.
  rig.set_band_unknown(false);
  for (int i = 0; i < 30 && rig.state() == SaeMission::kExploring; ++i) {
    if (rig.port.status.outcome == MotionOutcome::active) rig.reach();
    rig.tick();
  }
  CHECK(rig.state() == SaeMission::kReturnHomeTravel);
  // Keyframes of the return home still belong to discovery (as the phase statistics count them).
  CHECK(rig.mission.keyframe_phase() == algos::KeyframePhase::discovery);
  CHECK(rig.port.last().planner_id == kSaePlannerHome);
  CHECK(distance(rig.port.last().path.back(), rig.mission.lighthouses()[0].position) < 0.05);
  // Keyframes at the corners of a 4 m square make the hull GGS tours.
  rig.add_keyframe(-1.8, -1.8);
  rig.add_keyframe(2.2, -1.8);
  rig.add_keyframe(2.2, 2.2);
  rig.add_keyframe(-1.8, 2.2);
  reach_through(rig, {SaeMission::kReturnHomeRotate, SaeMission::kGgsClockwise});
  CHECK(rig.mission.keyframe_phase() == algos::KeyframePhase::refinement);
  CHECK(rig.mission.statistics().discovery.ended);
  CHECK(rig.mission.statistics().discovery.keyframes == 11);  // 12 listed, 1 before the first tick
  CHECK(rig.mission.statistics().discovery.loop_closures == 1);
  CHECK(rig.mission.statistics().exploration_time_without_ggs_s > 100.0);

  // GGS: start at the vertex nearest home (0, 0): (-1.8, -1.8), 2.55 m away (the others are
  // 2.86 m and 3.11 m); clockwise (-1.8,-1.8) (-1.8,2.2) (2.2,2.2) (2.2,-1.8) (-1.8,-1.8), then
  // anticlockwise (2.2,-1.8) (2.2,2.2) (-1.8,2.2) (-1.8,-1.8).
  const double expected[9][2] = {{-1.8, -1.8}, {-1.8, 2.2}, {2.2, 2.2},  {2.2, -1.8}, {-1.8, -1.8},
                                 {2.2, -1.8},  {2.2, 2.2},  {-1.8, 2.2}, {-1.8, -1.8}};
  // The route is planned a slice per tick: the costmap brought up to this snapshot (in the tick
  // that entered ggs_clockwise), then the hull with the start of the flood, the rest of the flood
  // (this grid is small), the vertex goals with the route, and the first leg's plan in the 4th
  // tick. No plan is sent meanwhile.
  const std::size_t plans_before_route = rig.port.plans.size();
  int route_ticks = 0;
  while (rig.port.plans.size() == plans_before_route && route_ticks < 20) {
    rig.tick();
    ++route_ticks;
    CHECK(rig.state() == SaeMission::kGgsClockwise);
  }
  CHECK(route_ticks == 4);
  for (int leg = 0; leg < 9; ++leg) {
    INFO("GGS leg " << leg);
    CHECK(rig.state() == (leg < 5 ? SaeMission::kGgsClockwise : SaeMission::kGgsAnticlockwise));
    CHECK(rig.port.last().planner_id == kSaePlannerGgs);
    CHECK(distance(rig.port.last().path.back(), {expected[leg][0], expected[leg][1]}) < 0.05);
    if (leg == 6) rig.snap.loop_closures = 3;
    rig.reach();
    rig.tick();
  }
  CHECK(rig.state() == SaeMission::kFinalReturnTravel);
  CHECK(rig.mission.keyframe_phase() == algos::KeyframePhase::refinement);
  REQUIRE(rig.port.last().final_yaw_rad.has_value());
  CHECK(*rig.port.last().final_yaw_rad == 0.0);
  reach_through(rig, {SaeMission::kFinalReturnRotate, SaeMission::kDone});
  CHECK(rig.mission.state() == MissionState::succeeded);
  CHECK(std::string(rig.mission.termination()) == "mission complete");
  CHECK(rig.mission.statistics().ggs_legs == 9);
  CHECK(rig.mission.statistics().refinement.keyframes == 0);
  CHECK(rig.mission.statistics().refinement.loop_closures == 2);
  CHECK(rig.mission.statistics().exploration_time_with_ggs_s >
        rig.mission.statistics().exploration_time_without_ggs_s);

  const std::string golden =
      "top -> home_lighthouse : start\n"
      "home_lighthouse -> exploring : home lighthouse created: LH-ALC yields to FE\n"
      "exploring -> new_lighthouse : view score above threshold, no lighthouse within spacing: "
      "create one\n"
      "new_lighthouse -> connect_travel : lighthouse created: connect to the nearest earlier "
      "lighthouse\n"
      "connect_travel -> connect_rotate : at the earlier lighthouse: rotate to connect\n"
      "connect_rotate -> exploring : lighthouses connected: FE resumes\n"
      "exploring -> revisit_travel : ALC timer: revisit the closest lighthouse\n"
      "revisit_travel -> revisit_rotate : at the lighthouse: rotate for a loop closure\n"
      "revisit_rotate -> exploring : revisit done: FE resumes\n"
      "exploring -> return_home_travel : exploration complete: no reachable frontier\n"
      "return_home_travel -> return_home_rotate : home reached: rotate at the home lighthouse\n"
      "return_home_rotate -> ggs_clockwise : at the home lighthouse: refinement starts\n"
      "ggs_clockwise -> ggs_anticlockwise : GGS clockwise tour done: anticlockwise\n"
      "ggs_anticlockwise -> final_return_travel : GGS tour done: final return home\n"
      "final_return_travel -> final_return_rotate : home reached: final rotation\n"
      "final_return_rotate -> done : final global correction at home\n";
  CHECK(log_text(rig.mission) == golden);
  CHECK(rig.mission.transitions_dropped() == 0);

  // The event each transition was taken on, from the script: a step ends on the end of its plan
  // (the rig stamps each snapshot at the tick's time, so a turn's keyframes are ready at once),
  // LH-ALC preempts FE with its triggers, and FE's own end comes from its tick's goal loop.
  std::string events;
  for (std::size_t i = 0; i < rig.mission.transition_count(); ++i)
    events += std::string(rig.mission.signal_name(rig.mission.transition(i).signal)) + " ";
  CHECK(events ==
        "start plan_ended alc_triggered plan_ended plan_ended plan_ended alc_triggered plan_ended "
        "plan_ended tick plan_ended plan_ended plan_ended plan_ended plan_ended plan_ended ");
}

TEST_CASE("SAE: at most one plan per tick across a whole run") {
  SaeRig rig;
  rig.add_keyframe(0, 0);
  for (int i = 0; i < 400 && rig.mission.state() == MissionState::running; ++i) {
    if (i == 100) rig.set_band_unknown(false);
    if (rig.port.status.outcome == MotionOutcome::active) rig.reach();
    rig.tick(i == 5 ? 120.0 : 0.1);
    REQUIRE(rig.plans_this_tick() <= 1);
  }
  INFO(log_text(rig.mission));
  CHECK(rig.mission.state() == MissionState::succeeded);
  CHECK(rig.mission.alc_statistics().timer == 1);
}

TEST_CASE(
    "SAE: with view_score = -1 and NaN uncertainty only home exists and the timer drives ALC") {
  SaeRig rig;
  rig.script_to_exploring();
  REQUIRE(rig.state() == SaeMission::kExploring);
  rig.snap.relative_position_variance_m2 = std::numeric_limits<double>::quiet_NaN();
  rig.snap.uncertainty_reference_id = 0;
  for (int i = 0; i < 20; ++i) {
    rig.pose.x += 0.1;
    rig.add_keyframe(rig.pose.x, 0.0, -1);
    rig.tick();
  }
  CHECK(rig.state() == SaeMission::kExploring);
  CHECK(rig.mission.lighthouses().size() == 1);
  rig.tick(100.1 - rig.t_s);
  CHECK(rig.state() == SaeMission::kRevisitTravel);
}

TEST_CASE("SAE: relative uncertainty above the threshold preempts FE; NaN does not") {
  SaeRig rig;
  rig.script_to_exploring();
  REQUIRE(rig.state() == SaeMission::kExploring);
  rig.pose = {1.0, 0.0, 0.0};
  rig.snap.uncertainty_reference_id = 0;
  rig.snap.relative_position_variance_m2 = std::numeric_limits<double>::quiet_NaN();
  rig.tick();
  CHECK(rig.state() == SaeMission::kExploring);
  rig.snap.relative_position_variance_m2 = 0.2;  // below 0.25
  rig.tick();
  CHECK(rig.state() == SaeMission::kExploring);
  rig.snap.relative_position_variance_m2 = 0.3;
  rig.tick();
  CHECK(rig.state() == SaeMission::kRevisitTravel);
  CHECK(rig.mission.alc_statistics().uncertainty == 1);
  CHECK(std::string(rig.mission.transition(rig.mission.transition_count() - 1).reason) ==
        "relative uncertainty above threshold: revisit the closest lighthouse");
  CHECK(distance(rig.port.last().path.back(), {0, 0}) < 0.05);
}

TEST_CASE("SAE: pause and resume restore the exact leaf and re-issue its plan") {
  SaeRig rig;
  rig.script_to_connect_travel();
  REQUIRE(rig.state() == SaeMission::kConnectTravel);
  const std::size_t plans = rig.port.plans.size();
  const int cancels = rig.port.cancels;
  rig.mission.pause();
  rig.tick();
  CHECK(rig.state() == SaeMission::kPaused);
  CHECK(rig.port.cancels == cancels + 1);
  for (int i = 0; i < 5; ++i) rig.tick(1000.0);  // the timer is due, but paused does nothing
  CHECK(rig.port.plans.size() == plans);
  rig.mission.resume();
  rig.tick();
  CHECK(rig.state() == SaeMission::kConnectTravel);
  REQUIRE(rig.port.plans.size() == plans + 1);
  CHECK(rig.port.last().kind == PlanKind::follow_path);
  CHECK(distance(rig.port.last().path.back(), {0, 0}) < 0.05);
  const std::size_t n = rig.mission.transition_count();
  CHECK(std::string(rig.mission.transition(n - 2).reason) == "pause command");
  CHECK(std::string(rig.mission.transition(n - 1).reason) == "resume command");
  CHECK(rig.mission.transition(n - 1).to == SaeMission::kConnectTravel);
  // The pause is taken by `active` for every state inside it; the resume by history.
  CHECK(std::string(rig.mission.signal_name(rig.mission.transition(n - 2).signal)) == "pause");
  CHECK(rig.mission.transition(n - 2).source == SaeMission::kActive);
  CHECK(rig.mission.transition(n - 2).from == SaeMission::kConnectTravel);
  CHECK(std::string(rig.mission.signal_name(rig.mission.transition(n - 1).signal)) == "resume");
  CHECK(rig.mission.transition(n - 1).source == SaeMission::kPaused);
  CHECK(rig.mission.machine().history_of(SaeMission::kActive) == SaeMission::kConnectTravel);
  // The connect visit completes as usual.
  rig.reach();
  rig.tick();
  CHECK(rig.state() == SaeMission::kConnectRotate);
}

TEST_CASE("SAE: repeated motion failures end in SafeStop with the reason, and the robot stops") {
  SaeOptions o = SaeRig::test_options();
  o.max_consecutive_motion_failures = 3;
  o.max_step_attempts = 10;
  SaeRig rig(true, o);
  rig.add_keyframe(0, 0);
  rig.tick();
  for (int i = 0; i < 3; ++i) {
    REQUIRE(rig.state() == SaeMission::kHomeLighthouse);
    rig.port.end(MotionOutcome::failed_no_progress);
    rig.tick();
  }
  CHECK(rig.state() == SaeMission::kSafeStop);
  CHECK(rig.mission.state() == MissionState::failed);
  CHECK(std::string(rig.mission.termination()) == "repeated motion failures");
  CHECK(rig.port.cancels >= 1);
  rig.tick();
  CHECK(rig.port.last().kind == PlanKind::stop);
  const std::size_t plans = rig.port.plans.size();
  rig.mission.resume();
  rig.tick();
  rig.tick();
  CHECK(rig.state() == SaeMission::kSafeStop);
  CHECK(rig.port.plans.size() == plans);  // the stop is sent once
}

TEST_CASE("SAE: a return home that cannot get there starts the refinement; a final one faults") {
  SaeOptions o = SaeRig::test_options();
  o.max_consecutive_motion_failures = 3;
  o.max_step_attempts = 10;
  fsm::ExplorationOptions exploration = SaeRig::test_exploration();
  exploration.max_home_attempts = 10;
  SaeRig rig(true, o, exploration);
  rig.script_to_exploring();
  REQUIRE(rig.state() == SaeMission::kExploring);
  rig.set_band_unknown(false);
  for (int i = 0; i < 30 && rig.state() == SaeMission::kExploring; ++i) {
    if (rig.port.status.outcome == MotionOutcome::active) rig.reach();
    rig.tick();
  }
  REQUIRE(rig.state() == SaeMission::kReturnHomeTravel);
  // Three plans home fail in a row (the robot is stuck on its way): not a fault, the refinement
  // starts from here, with the failure count cleared for it.
  // Each plan is ended as failed once it is being driven (a replan takes a few ticks of slices).
  const auto fail_next_plan = [&rig] {
    for (int i = 0; i < 20 && rig.port.status.outcome != MotionOutcome::active; ++i) rig.tick();
    REQUIRE(rig.port.status.outcome == MotionOutcome::active);
    rig.port.end(MotionOutcome::failed_blocked);
    rig.tick();
  };
  for (int i = 0; i < 3; ++i) {
    REQUIRE(rig.state() == SaeMission::kReturnHomeTravel);
    fail_next_plan();
  }
  CHECK(rig.mission.statistics().motion_failures >= 3);
  CHECK(rig.state() == SaeMission::kGgsClockwise);
  CHECK(rig.mission.state() == MissionState::running);
  CHECK(rig.mission.statistics().home_returns_abandoned == 1);
  CHECK(std::string(rig.mission.transition(rig.mission.transition_count() - 1).reason) ==
        "return home abandoned after repeated motion failures: refinement starts");
  CHECK(rig.mission.statistics().discovery.ended);
  // GGS tours from here (its legs reached), then the final return starts.
  for (int i = 0; i < 100 && rig.state() != SaeMission::kFinalReturnTravel &&
                  rig.state() != SaeMission::kSafeStop;
       ++i) {
    if (rig.port.status.outcome == MotionOutcome::active) rig.reach();
    rig.tick();
  }
  REQUIRE(rig.state() == SaeMission::kFinalReturnTravel);
  // The final return has nowhere else to go: three failures in a row stop the robot.
  for (int i = 0; i < 3; ++i) {
    REQUIRE(rig.state() == SaeMission::kFinalReturnTravel);
    fail_next_plan();
  }
  CHECK(rig.state() == SaeMission::kSafeStop);
  CHECK(std::string(rig.mission.termination()) == "repeated motion failures");
  CHECK(rig.mission.statistics().home_returns_abandoned == 1);
}

TEST_CASE("SAE: a failed step is retried, then abandoned; preempted is not a failure") {
  SaeOptions o = SaeRig::test_options();
  o.max_step_attempts = 2;
  SaeRig rig(true, o);
  rig.script_to_connect_travel();
  REQUIRE(rig.state() == SaeMission::kConnectTravel);
  rig.port.end(MotionOutcome::preempted);  // replaced by someone else: re-issued, not counted
  rig.tick();
  CHECK(rig.mission.statistics().motion_failures == 0);
  CHECK(rig.port.status.outcome == MotionOutcome::active);
  rig.port.end(MotionOutcome::failed_blocked);
  rig.tick();
  CHECK(rig.state() == SaeMission::kConnectTravel);  // retry
  rig.port.end(MotionOutcome::failed_blocked);
  rig.tick();
  CHECK(rig.state() == SaeMission::kExploring);
  CHECK(std::string(rig.mission.transition(rig.mission.transition_count() - 1).reason) ==
        "connect travel failed: FE resumes");
  CHECK(rig.mission.statistics().steps_abandoned == 1);
  CHECK(rig.mission.lighthouses().connections().empty());
}

TEST_CASE("SAE: invalid input faults after max_consecutive_invalid_inputs ticks") {
  SaeRig rig;
  rig.add_keyframe(0, 0);
  rig.tick();
  rig.pose.x = std::numeric_limits<double>::quiet_NaN();
  for (int i = 0; i < 4; ++i) rig.tick();
  CHECK(rig.state() == SaeMission::kHomeLighthouse);
  rig.tick();
  CHECK(rig.state() == SaeMission::kSafeStop);
  CHECK(std::string(rig.mission.termination()) == "invalid input: non-finite robot pose");
  CHECK(rig.mission.statistics().invalid_input_ticks == 5);
}

TEST_CASE("SAE: reserve refuses bad options with the field named") {
  SaeMission m;
  algos::OccupancyGrid g;
  algos::OccupancyOptions go;
  REQUIRE(g.reserve(go, 20, 20, Point2{0, 0}));
  SaeOptions o;
  o.alc.lighthouse_spacing_m = 0.0;
  const Status s = m.reserve(o, g);
  REQUIRE_FALSE(s);
  CHECK(s.message().find("lighthouse_spacing_m") != std::string::npos);
  CHECK(SaeMission::bytes_required(ExplorationOptions{}, SaeOptions{}, g) > 0);
}
