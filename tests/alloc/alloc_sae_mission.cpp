// No heap allocation in SaeMission::tick() after reserve(): a counting global operator new (the
// EASTL test-allocator approach) around every tick of a full scripted run (home lighthouse, FE,
// a lighthouse with a connect visit, a timer revisit, return home, GGS both ways, final return,
// pause/resume and SafeStop). The same for FeMission::tick() through every FE state. Built only
// without sanitizers (tests/alloc/), with sae_counting_new.
#include <catch2/catch.hpp>

#include "engine/allocation_counter.hpp"
#include "fsm/missions/fe_mission.hpp"
#include "fsm/missions/sae_mission.hpp"
#include "tests/alloc/quiet_port.hpp"
#include "tests/mission_room.hpp"

using namespace sae;
using namespace sae::fsm;

namespace {
using sae::test::QuietPort;

// The running plan is reached; a follow_path puts the robot at its last waypoint.
void reach(QuietPort& port, Pose2& pose) {
  if (port.status.kind == algos::PlanKind::follow_path && !port.last.path.empty()) {
    pose.x = port.last.path.back().x;
    pose.y = port.last.path.back().y;
  }
  port.end(algos::MotionOutcome::reached);
}

// One scripted tick at `t_s`: the snapshot takes the next sequence number and that stamp, `input`
// points at it and the port with the robot at `pose`. Returns the allocations the tick made.
std::uint64_t counted_tick(Mission& mission, double t_s, const Pose2& pose, WorldSnapshot& snap,
                           MissionInput& input, QuietPort& port) {
  ++snap.sequence;
  snap.stamp_ns = hal::from_seconds(t_s);
  input.now_ns = snap.stamp_ns;
  input.pose = pose;
  input.snapshot = &snap;
  input.motion = &port.status;
  const std::uint64_t before = sae::engine::allocation_counts().allocations;
  mission.tick(input, port);
  return sae::engine::allocation_counts().allocations - before;
}
}  // namespace

TEST_CASE("SaeMission::tick does not allocate after reserve") {
  REQUIRE(sae::engine::allocation_counting_enabled());
  algos::OccupancyGrid geometry;
  WorldSnapshot snap;
  REQUIRE(sae::test::build_room(geometry, snap, 90));
  snap.keyframes.reserve_capacity(256);
  SaeOptions o;
  o.alc.view_score_threshold = 300;  // the keyframe at tick 30 scores 400 to qualify
  o.alc.lighthouse_spacing_m = 1.0;
  o.alc.T0_s = 30.0;
  o.max_keyframes = 256;
  o.max_discovery_s = 150.0;  // discovery ends on time (the scripted map never changes)
  ExplorationOptions exploration;
  exploration.goal_loop.unreachable_evaluations_to_end = 1000;
  SaeMission mission;
  REQUIRE(mission.reserve(exploration, o, geometry));
  QuietPort port;
  port.last.reserve(exploration.explorer.max_path_points);
  MissionInput input;
  Pose2 pose;
  std::uint32_t id = 0;
  double t_s = 0.0;
  std::uint64_t allocations = 0;
  int ticks = 0;
  const double corners[4][2] = {{-2, -2}, {2, -2}, {2, 2}, {-2, 2}};
  for (; ticks < 3000 && mission.state() == MissionState::running; ++ticks) {
    if (ticks % 3 == 0 && snap.keyframes.size() < 200) {
      SnapshotKeyframe k;
      k.id = id++;
      k.pose = pose;
      k.view_score = (ticks == 30) ? 400 : -1;
      if (ticks == 30) k.pose = {-2.0, 0.5, 0.0};  // 2 m from home: a new lighthouse
      if (ticks > 250 && ticks < 262) k.pose = {corners[ticks % 4][0], corners[ticks % 4][1], 0.0};
      snap.keyframes.push_back(k);
    }
    if (ticks % 4 == 3 && port.status.outcome == algos::MotionOutcome::active) reach(port, pose);
    if (ticks == 60) mission.pause();
    if (ticks == 70) mission.resume();
    if (ticks % 50 == 0) ++snap.loop_closures;
    t_s += 0.5;
    allocations += counted_tick(mission, t_s, pose, snap, input, port);
  }
  INFO("ticks " << ticks << ", final state " << mission.state_name(mission.current_state()));
  CHECK(mission.state() == MissionState::succeeded);
  CHECK(mission.statistics().ggs_legs > 0);
  CHECK(mission.lighthouses().size() == 2);
  CHECK(allocations == 0);
}

// Every FE state with its plans ending as scripted: the look-around, a goal that fails (its
// viewpoint blacklisted), the next goal reached, the map completed, the way home, Done. The
// engine-level tests (alloc_engine_tick, alloc_qcs605_end_to_end's FeRig) tick FE inside a
// simulated run that never reaches a failed goal or home within their few hundred ticks.
TEST_CASE("FeMission::tick does not allocate after reserve, through every state") {
  REQUIRE(sae::engine::allocation_counting_enabled());
  constexpr int kWidth = 200, kHeight = 120;  // 10 m x 6 m at 0.05 m, as in test_fe_mission
  algos::OccupancyOptions go;
  go.resolution_m = 0.05;
  algos::OccupancyGrid geometry;
  WorldSnapshot snap;
  REQUIRE(geometry.reserve(go, kWidth, kHeight, Point2{-5.0, -3.0}));
  REQUIRE(snap.grid.reserve(go, kWidth, kHeight, Point2{-5.0, -3.0}));
  const auto fill = [&](bool bands_unknown) {
    for (int y = 0; y < kHeight; ++y)
      for (int x = 0; x < kWidth; ++x) {
        const bool wall = x == 0 || y == 0 || x == kWidth - 1 || y == kHeight - 1;
        const bool band = x < 20 || x >= 160;  // unknown east of 3 m and west of -4 m
        snap.grid.set_log_odds({x, y}, wall ? 2.0f : (band && bands_unknown) ? 0.0f : -2.0f);
      }
    snap.changed = algos::CellBox{0, 0, kWidth - 1, kHeight - 1};
  };
  fill(true);
  const ExplorationOptions exploration;
  FeMission mission;
  REQUIRE(mission.reserve(exploration, FeMissionOptions{}, geometry));
  QuietPort port;
  port.last.reserve(exploration.explorer.max_path_points);
  MissionInput input;
  input.snapshot_is_new = true;  // every tick's snapshot is new (the mission only reads it)
  Pose2 pose;
  double t_s = 0.0;
  std::uint64_t allocations = 0;
  int ticks = 0;
  bool failed_one = false, completed = false;
  for (; ticks < 2000 && mission.state() == MissionState::running; ++ticks) {
    if (ticks % 4 == 3 && port.status.outcome == algos::MotionOutcome::active) {
      if (port.status.kind == algos::PlanKind::follow_path && !failed_one) {
        port.end(algos::MotionOutcome::failed_blocked);
        failed_one = true;
      } else {
        reach(port, pose);
      }
    }
    if (!completed && mission.goal_statistics().goals_reached > 0) {
      fill(false);
      completed = true;
    }
    t_s += 0.1;
    allocations += counted_tick(mission, t_s, pose, snap, input, port);
    snap.changed = algos::CellBox{};
  }
  INFO("ticks " << ticks << ", termination " << mission.termination());
  CHECK(mission.state() == MissionState::succeeded);
  CHECK(mission.statistics().look_arounds >= 1);
  CHECK(mission.goal_statistics().goals_failed == 1);
  CHECK(mission.goal_statistics().blacklisted >= 1);
  CHECK(mission.goal_statistics().goals_reached >= 1);
  CHECK(allocations == 0);
}
