// Fuzzes the SAE mission with arbitrary snapshot and motion-outcome sequences. Byte layout:
//   byte 0: option variant; bytes 1..36: the 24 x 24 grid at 0.1 m as 2 x 2 blocks, 2 bits each
//   (0 unknown, 1 free, 2 occupied, 3 free); then 6-byte tick records:
//   a: bit0 new keyframe, bit1 end the current plan, bit2 pause, bit3 resume, bit4 loop closure,
//      bit5 NaN pose, bit6 flip one cell, bit7 time jump of 60 s
//   b: outcome (mod 9) for bit1; c, d: keyframe / robot position; e: view score (0: -1);
//   f: uncertainty (bit7 NaN, else (f & 127) / 100 m^2) and the cell index for bit6.
// Invariants, abort() on violation: a valid leaf state after every tick, at most one plan per
// tick, no follow_path waypoint in an occupied cell of that tick's snapshot, no handler errors,
// counters consistent (plans sent, capacities, loop-closure books), terminal states explained.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include "fsm/missions/sae_mission.hpp"
#include "fuzz/fuzz_grid.hpp"
#include "tests/alloc/quiet_port.hpp"

using namespace sae;
using namespace sae::fsm;

using sae::fuzz::require;

namespace {
constexpr int kSide = 24;
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 37) return 0;
  SaeOptions options;
  ExplorationOptions exploration;
  options.max_keyframes = 128;
  options.max_lighthouses = 1 + data[0] % 4;
  options.max_keyframes_per_lighthouse = 1 + data[0] % 8;
  options.alc.lighthouse_spacing_m = 0.3 + 0.1 * (data[0] % 5);
  options.alc.T0_s = 5.0 + (data[0] >> 4);
  options.max_consecutive_motion_failures = 2 + data[0] % 6;
  options.max_step_attempts = 1 + (data[0] >> 5);
  options.transition_log_capacity = 16;
  exploration.explorer.max_path_points = 256;
  options.alc.view_score_threshold = 200;

  algos::OccupancyOptions go;
  go.resolution_m = 0.1;
  algos::OccupancyGrid geometry;
  WorldSnapshot snap;
  if (!geometry.reserve(go, kSide, kSide, Point2{-1.2, -1.2}) ||
      !snap.grid.reserve(go, kSide, kSide, Point2{-1.2, -1.2}))
    std::abort();
  for (int y = 0; y < kSide; ++y)
    for (int x = 0; x < kSide; ++x) {
      const int block = (y / 2) * (kSide / 2) + x / 2;
      const unsigned code = (data[1 + block / 4] >> (2 * (block % 4))) & 3u;
      snap.grid.set_log_odds({x, y}, fuzz::cell_log_odds(code));
    }
  snap.keyframes.reserve_capacity(options.max_keyframes);

  SaeMission mission;
  if (!mission.reserve(exploration, options, geometry)) std::abort();
  test::QuietPort port;
  // Beyond the mission's plans (exploration.explorer.max_path_points waypoints at most), so the
  // last plan sent is always copied whole.
  port.last.reserve(4096);
  MissionInput input;
  Pose2 pose;
  double t_s = 0.0;
  std::uint32_t next_id = 0;
  std::uint64_t ticks = 0;

  for (std::size_t at = 37; at + 6 <= size && ticks < 400; at += 6, ++ticks) {
    const std::uint8_t a = data[at], b = data[at + 1], c = data[at + 2], d = data[at + 3],
                       e = data[at + 4], f = data[at + 5];
    const Point2 where{-1.1 + 2.2 * c / 255.0, -1.1 + 2.2 * d / 255.0};
    if (a & 1) {
      SnapshotKeyframe k;
      k.id = next_id++;
      k.pose = {where.x, where.y, 0.0};
      k.view_score = e == 0 ? -1 : 4 * e;
      snap.keyframes.push_back(k);  // refused at capacity, like the engine
    }
    if ((a & 2) && port.status.outcome == algos::MotionOutcome::active) {
      const auto outcome = static_cast<algos::MotionOutcome>(b % 9);
      if (outcome == algos::MotionOutcome::reached &&
          port.status.kind == algos::PlanKind::follow_path) {
        pose.x = where.x;  // the robot ends somewhere: not necessarily at the goal
        pose.y = where.y;
      }
      port.end(outcome);
    }
    if (a & 4) mission.pause();
    if (a & 8) mission.resume();
    if (a & 16) ++snap.loop_closures;
    if (a & 64) {
      const int cell = f % (kSide * kSide);
      const algos::CellIndex ci{cell % kSide, cell / kSide};
      snap.grid.set_log_odds(ci, snap.grid.log_odds(ci) > 0.0f ? -2.0f : 2.0f);
      snap.changed.include(ci);  // the snapshot contract: changed cells are reported
    }
    snap.relative_position_variance_m2 =
        (f & 128) ? std::numeric_limits<double>::quiet_NaN() : (f & 127) / 100.0;
    snap.uncertainty_reference_id = 0;
    t_s += (a & 128) ? 60.0 : 0.1;
    ++snap.sequence;
    snap.stamp_ns = hal::from_seconds(t_s);
    input.now_ns = snap.stamp_ns;
    input.pose = pose;
    if (a & 32) input.pose.x = std::numeric_limits<double>::quiet_NaN();
    snap.robot_pose = input.pose;
    input.snapshot = &snap;
    input.snapshot_is_new = true;
    input.motion = &port.status;
    const std::uint64_t plans_before = port.plans;

    mission.tick(input, port);
    snap.changed = algos::CellBox{};

    const StateId s = mission.current_state();
    require(s < SaeMission::kStateCount);
    require(mission.machine().handler_error_count() == 0);
    // The machine rests in a leaf (states with substates always drill down to one).
    require(s != SaeMission::kDiscovery && s != SaeMission::kLhAlc && s != SaeMission::kFe &&
            s != SaeMission::kReturnHome && s != SaeMission::kRefinement &&
            s != SaeMission::kFinalReturn && s != SaeMission::kFault);
    require(port.plans - plans_before <= 1);
    if (port.plans > plans_before && port.last.kind == algos::PlanKind::follow_path) {
      require(!port.last.path.empty());
      for (const Point2& p : port.last.path) {
        require(std::isfinite(p.x) && std::isfinite(p.y));
        require(snap.grid.state_or_unknown(snap.grid.cell_at(p)) != algos::CellState::occupied);
      }
    }
    const SaeStatistics& st = mission.statistics();
    require(st.plans_sent == port.plans);
    require(mission.lighthouses().size() <= options.max_lighthouses);
    for (std::size_t i = 0; i < mission.lighthouses().size(); ++i) {
      const Lighthouse& l = mission.lighthouses()[i];
      require(l.keyframe_count <= options.max_keyframes_per_lighthouse);
      require(l.revisits_with_loop_closure <= l.revisits);
    }
    const AlcStatistics& alc = mission.alc_statistics();
    require(alc.with_loop_closure <= alc.revisits_completed);
    require(alc.revisits_completed <= alc.timer + alc.uncertainty);
    require(mission.transition_count() <= options.transition_log_capacity);
    require(st.discovery.keyframes <= snap.keyframes.size());
    if (mission.state() != MissionState::running) require(mission.termination()[0] != '\0');
    if (mission.state() == MissionState::failed)
      require(mission.machine().is_in(SaeMission::kFault));
  }
#ifdef SAE_FUZZ_VERBOSE
  std::fprintf(stderr,
               "ticks %llu state %s plans %llu lighthouses %zu transitions %zu termination '%s'\n",
               static_cast<unsigned long long>(ticks), mission.state_name(mission.current_state()),
               static_cast<unsigned long long>(port.plans), mission.lighthouses().size(),
               mission.transition_count(), mission.termination());
#endif
  return 0;
}
