// The FE mission (fsm/fe_mission) on a scripted snapshot: a 10 m x 6 m room at 0.05 m, walls on
// the border, the robot at the centre, unknown bands that make frontiers, and the fake motion port
// of tests/test_sae_support.hpp deciding how each plan ends. What each step expects follows from
// the state chart in fsm/missions/fe_mission.hpp and the README's FE description: a full turn
// first, one viewpoint per frontier chosen by cost, a failed goal blacklisted, home when no
// frontier is left.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "fsm/missions/fe_mission.hpp"
#include "tests/test_sae_support.hpp"

using namespace sae;
using namespace sae::fsm;
using sae::algos::MotionOutcome;
using sae::algos::PlanKind;

namespace {
constexpr std::uint32_t kFrontierPlanner = 2;  // fsm/missions/fe_mission.cpp's planner ids
constexpr std::uint32_t kHomePlanner = 3;

constexpr int kWidth = 200, kHeight = 120;

struct FeRig {
  algos::OccupancyGrid geometry;
  WorldSnapshot snap;
  FeMission mission;
  test::FakePort port;
  MissionInput input;
  Pose2 pose;
  double t_s = 0.0;
  bool grid_edited = true;

  explicit FeRig(const FeMissionOptions& options = FeMissionOptions{},
                 const ExplorationOptions& exploration = ExplorationOptions{}) {
    algos::OccupancyOptions go;
    go.resolution_m = 0.05;
    REQUIRE(geometry.reserve(go, kWidth, kHeight, Point2{-5.0, -3.0}));
    REQUIRE(snap.grid.reserve(go, kWidth, kHeight, Point2{-5.0, -3.0}));
    for (int y = 0; y < kHeight; ++y)
      for (int x = 0; x < kWidth; ++x) {
        const bool wall = x == 0 || y == 0 || x == kWidth - 1 || y == kHeight - 1;
        snap.grid.set_log_odds({x, y}, wall ? 2.0f : -2.0f);
      }
    REQUIRE(mission.reserve(exploration, options, geometry));
  }
  // Inner cells in columns [x0, x1) unknown or free; column c spans x = -5 + 0.05 c m.
  void set_columns(int x0, int x1, bool unknown) {
    for (int y = 1; y < kHeight - 1; ++y)
      for (int x = x0; x < x1; ++x) snap.grid.set_log_odds({x, y}, unknown ? 0.0f : -2.0f);
    grid_edited = true;
  }
  void tick(double dt_s = 0.1) {
    t_s += dt_s;
    test::script_tick(t_s, pose, grid_edited, snap, input, port);
    mission.tick(input, port);
  }
  // Ticks until a new plan is sent or `ticks` pass; true when one was.
  bool tick_until_plan(int ticks) {
    const std::size_t before = port.plans.size();
    for (int i = 0; i < ticks && port.plans.size() == before; ++i) tick();
    return port.plans.size() > before;
  }
  void reach() { test::reach_plan(port, pose); }
  std::string state() const { return mission.machine().name_of(mission.machine().current_state()); }
};
}  // namespace

TEST_CASE("FE: look around, the best frontier, a failed goal blacklisted, the other, home, done") {
  FeRig rig;
  // Two unknown bands, east x >= 3 m and west x < -4 m. Viewpoints lie 0.5-2 m from a frontier
  // (ViewpointOptions' preferred band), so the east one is about 1.5 m nearer the robot, which
  // faces east: the cheaper goal (path length plus turning) is east.
  rig.set_columns(160, kWidth - 1, true);
  rig.set_columns(1, 20, true);

  // Tick 1: a full turn in place before anything else (look_around, the frontier planner).
  rig.tick();
  CHECK(rig.state() == "look_around");
  CHECK(rig.mission.state() == MissionState::running);
  // FE's keyframes all belong to discovery: it has no refinement.
  CHECK(rig.mission.keyframe_phase() == algos::KeyframePhase::discovery);
  REQUIRE(rig.port.plans.size() == 1);
  CHECK(rig.port.last().kind == PlanKind::rotate_full_turn);
  CHECK(rig.port.last().rotation_rad == Approx(2.0 * kPi));
  CHECK(rig.port.last().planner_id == kFrontierPlanner);
  CHECK(rig.mission.statistics().look_arounds == 1);
  // Still turning: nothing new.
  rig.tick();
  CHECK(rig.port.plans.size() == 1);

  // The turn ends: exploring; an evaluation (sliced over ticks) sends a path to a viewpoint that
  // sees the east frontier: within 2 m of x = 3 m, facing east.
  rig.reach();
  REQUIRE(rig.tick_until_plan(50));
  CHECK(rig.state() == "exploring");
  CHECK(rig.port.last().kind == PlanKind::follow_path);
  CHECK(rig.port.last().planner_id == kFrontierPlanner);
  REQUIRE(rig.mission.has_goal());
  const Pose2 east = rig.mission.goal().pose;
  INFO("east goal " << east.x << " " << east.y << " " << east.yaw);
  CHECK(east.x > 1.0);
  CHECK(east.x < 3.0);
  CHECK(std::cos(east.yaw) > 0.0);
  CHECK(distance(rig.port.last().path.back(), east.position()) < 0.05);
  CHECK(rig.mission.goal_statistics().goals == 1);

  // The motion planner fails on the way: the viewpoint is blacklisted (blacklist_radius_m 0.5
  // around it) and the next evaluation picks the west frontier's.
  rig.port.end(MotionOutcome::failed_blocked);
  REQUIRE(rig.tick_until_plan(50));
  CHECK(rig.mission.goal_statistics().goals_failed == 1);
  CHECK(rig.mission.goal_statistics().blacklisted == 1);
  CHECK(rig.state() == "exploring");
  REQUIRE(rig.mission.has_goal());
  const Pose2 west = rig.mission.goal().pose;
  INFO("west goal " << west.x << " " << west.y << " " << west.yaw);
  CHECK(west.x < -2.0);
  CHECK(west.x > -4.0);
  CHECK(rig.mission.explorer().blacklist().contains(east.position()));
  CHECK(std::cos(west.yaw) < 0.0);

  // Reached; the map is complete meanwhile: no frontier left, discovery ends and the robot is
  // sent home (the home planner, a path ending at the start).
  rig.set_columns(1, 20, false);
  rig.set_columns(160, kWidth - 1, false);
  rig.reach();
  REQUIRE(rig.tick_until_plan(50));
  CHECK(rig.state() == "return_home");
  CHECK(std::string(rig.mission.exploration_end()) ==
        "exploration complete: no reachable frontier");
  CHECK(rig.port.last().kind == PlanKind::follow_path);
  CHECK(rig.port.last().planner_id == kHomePlanner);
  CHECK(distance(rig.port.last().path.back(), {0.0, 0.0}) < 0.05);
  CHECK(rig.mission.state() == MissionState::running);

  rig.reach();
  rig.tick();
  CHECK(rig.state() == "done");
  CHECK(rig.mission.state() == MissionState::succeeded);
  CHECK(std::string(rig.mission.termination()) == "returned home");
  CHECK(rig.mission.goal_statistics().goals_reached == 1);
}

TEST_CASE("FE: a way home the motion planner cannot follow fails the mission after the attempts") {
  FeMissionOptions options;
  options.initial_look_around = false;
  ExplorationOptions exploration;
  exploration.max_home_attempts = 2;
  FeRig rig(options, exploration);  // no unknown cell: no frontier at all
  rig.pose = {1.0, 1.0, 0.0};
  REQUIRE(rig.tick_until_plan(50));
  CHECK(rig.state() == "return_home");
  CHECK(rig.port.last().planner_id == kHomePlanner);
  // Each failed plan home is planned again on the next fresh snapshot, up to max_home_attempts.
  rig.port.end(MotionOutcome::failed_blocked);
  REQUIRE(rig.tick_until_plan(50));
  CHECK(rig.port.last().planner_id == kHomePlanner);
  CHECK(rig.mission.state() == MissionState::running);
  rig.port.end(MotionOutcome::failed_blocked);
  for (int i = 0; i < 20 && rig.mission.state() == MissionState::running; ++i) rig.tick();
  CHECK(rig.state() == "failed");
  CHECK(rig.mission.state() == MissionState::failed);
  CHECK(std::string(rig.mission.termination()) ==
        "return home failed: the motion planner could not follow the path home");
  CHECK(rig.mission.statistics().home_attempts == 3);
}

TEST_CASE("FE: a goal plan that ends after discovery does not count as the way home") {
  // Discovery can end while a goal plan still runs (the exploration time limit: a run's duration
  // sets it); the home plan then takes a tick or more to make, and the goal plan may end
  // meanwhile. That end is the goal's, not home's: FE goes on planning home and is done only when
  // home is reached.
  FeMissionOptions options;
  options.max_exploration_s = 5.0;
  FeRig rig(options);
  rig.set_columns(160, kWidth - 1, true);
  rig.tick();
  rig.reach();  // the look-around
  REQUIRE(rig.tick_until_plan(50));
  REQUIRE(rig.state() == "exploring");
  const std::uint32_t goal_plan = rig.port.last().plan_id;
  for (int i = 0; i < 100 && rig.state() == "exploring"; ++i) rig.tick();
  REQUIRE(rig.state() == "return_home");
  CHECK(std::string(rig.mission.exploration_end()) == "exploration time limit");
  REQUIRE(rig.port.last().plan_id == goal_plan);  // the home plan is not sent yet
  rig.reach();                                    // the goal plan ends, reached
  REQUIRE(rig.tick_until_plan(50));
  CHECK(rig.state() == "return_home");
  CHECK(rig.mission.state() == MissionState::running);
  CHECK(rig.port.last().planner_id == kHomePlanner);
  CHECK(distance(rig.port.last().path.back(), {0.0, 0.0}) < 0.05);
  rig.reach();
  rig.tick();
  CHECK(rig.state() == "done");
  CHECK(std::string(rig.mission.termination()) == "returned home");
}
