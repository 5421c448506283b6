#pragma once
// Scripted world for the SAE mission tests: a hand-built snapshot (6 m x 6 m grid at 0.05 m,
// walls on the border, optionally an unknown band x > 1.5 m so that FE has a frontier), a keyframe
// list the test scripts, and a fake motion port that records plans and lets the test decide how
// each plan ends.
#include <cmath>
#include <vector>

#include "fsm/missions/sae_mission.hpp"
#include "tests/mission_room.hpp"

namespace sae::test {

struct FakePort : fsm::MotionPort {
  algos::MotionStatus status;
  std::vector<algos::Plan> plans;
  std::vector<std::uint32_t> references;
  int cancels = 0;

  void send(const algos::Plan& plan) override {
    if (status.outcome == algos::MotionOutcome::active) end(algos::MotionOutcome::preempted);
    status.plan_id = plan.plan_id;
    status.planner_id = plan.planner_id;
    status.kind = plan.kind;
    status.outcome = algos::MotionOutcome::active;
    plans.push_back(plan);
  }
  void cancel() override {
    ++cancels;
    if (status.outcome == algos::MotionOutcome::active) end(algos::MotionOutcome::cancelled);
  }
  void set_uncertainty_reference(std::uint32_t id) override { references.push_back(id); }
  // The current plan ends with `outcome`.
  void end(algos::MotionOutcome outcome) {
    status.outcome = outcome;
    status.previous.plan_id = status.plan_id;
    status.previous.planner_id = status.planner_id;
    status.previous.kind = status.kind;
    status.previous.outcome = outcome;
  }
  const algos::Plan& last() const { return plans.back(); }
};

// One scripted tick's input: the snapshot fresh and stamped now, the robot at `pose`; `edited`
// (the rig changed the grid without tracking which cells) marks the whole grid changed, so the
// planners' costmap is rebuilt in slices, and is cleared.
inline void script_tick(double t_s, const Pose2& pose, bool& edited, fsm::WorldSnapshot& snap,
                        fsm::MissionInput& input, FakePort& port) {
  ++snap.sequence;
  snap.changed = edited ? algos::CellBox{0, 0, snap.grid.width() - 1, snap.grid.height() - 1}
                        : algos::CellBox{};
  edited = false;
  snap.stamp_ns = hal::from_seconds(t_s);
  snap.robot_pose = pose;
  input.now_ns = snap.stamp_ns;
  input.pose = pose;
  input.snapshot = &snap;
  input.snapshot_is_new = true;
  input.motion = &port.status;
}

// The current plan is reached; a follow_path puts the robot at its last waypoint.
inline void reach_plan(FakePort& port, Pose2& pose) {
  if (port.status.kind == algos::PlanKind::follow_path && !port.last().path.empty()) {
    const Point2 p = port.last().path.back();
    pose.x = p.x;
    pose.y = p.y;
    if (port.last().final_yaw_rad) pose.yaw = *port.last().final_yaw_rad;
  }
  port.end(algos::MotionOutcome::reached);
}

struct SaeRig {
  algos::OccupancyGrid geometry;
  fsm::WorldSnapshot snap;
  fsm::SaeMission mission;
  FakePort port;
  fsm::MissionInput input;
  Pose2 pose;
  double t_s = 0.0;
  std::uint32_t next_keyframe = 0;
  std::size_t plans_before_tick = 0;

  static fsm::SaeOptions test_options() {
    fsm::SaeOptions o;
    o.alc.view_score_threshold = 300;  // the scripted keyframes score 400 and 500 to qualify
    o.alc.lighthouse_spacing_m = 1.0;
    o.alc.T0_s = 100.0;
    o.alc.gamma = 1.5;
    o.max_keyframes = 256;
    o.alc.uncertainty_threshold_m2 = 0.25;
    return o;
  }
  static fsm::ExplorationOptions test_exploration() {
    fsm::ExplorationOptions o;
    // The scripted transitions assume an evaluation ends in the tick that begins it; the first
    // (full) frontier detection of this 14 400-cell grid would otherwise take two slices
    // (test_sliced_planning covers the slices).
    o.explorer.frontier_cells_per_step = 1000000;
    return o;
  }

  explicit SaeRig(bool unknown_band = true, const fsm::SaeOptions& options = test_options(),
                  const fsm::ExplorationOptions& exploration = test_exploration()) {
    if (!build_room(geometry, snap, unknown_band ? 90 : kRoomNoUnknown)) throw 1;
    snap.keyframes.reserve_capacity(options.max_keyframes);
    if (!mission.reserve(exploration, options, geometry)) throw 3;
  }
  // Cells with x > 1.5 m (inside the walls) unknown, or all free.
  void set_band_unknown(bool unknown) {
    for (int y = 1; y < 119; ++y)
      for (int x = 90; x < 119; ++x) snap.grid.set_log_odds({x, y}, unknown ? 0.0f : -2.0f);
    grid_edited = true;
  }
  bool grid_edited = true;  // the next snapshot marks the whole grid changed
  void add_keyframe(double x, double y, std::int32_t score = -1) {
    fsm::SnapshotKeyframe k;
    k.id = next_keyframe++;
    k.pose = {x, y, 0.0};
    k.view_score = score;
    snap.keyframes.push_back(k);
  }
  // One 0.1 s tick with a fresh snapshot.
  void tick(double dt_s = 0.1) {
    t_s += dt_s;
    script_tick(t_s, pose, grid_edited, snap, input, port);
    plans_before_tick = port.plans.size();
    mission.tick(input, port);
  }
  std::size_t plans_this_tick() const { return port.plans.size() - plans_before_tick; }
  void reach() { reach_plan(port, pose); }
  // The home keyframe at the origin and the home lighthouse's turns: the mission then explores.
  void script_to_exploring() {
    add_keyframe(0, 0);
    tick();
    reach();
    tick();
  }
  // The home lighthouse's turns, then a keyframe scoring 400 at (1.2, 0.5): a new lighthouse
  // there, whose turn ends with the robot on its way back to connect to home (connect_travel).
  void script_to_connect_travel() {
    script_to_exploring();
    pose = {1.2, 0.5, 0.0};
    add_keyframe(1.2, 0.5, 400);
    tick();
    add_keyframe(1.2, 0.55);
    reach();
    tick();
  }
  fsm::StateId state() const { return mission.current_state(); }
  const char* name() const { return mission.state_name(mission.current_state()); }
};

}  // namespace sae::test
