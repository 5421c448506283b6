// The visual front-end inside the engine, scored against simulator ground truth: view scores
// reach the snapshot, visual loop closures are true and lower the final trajectory error, a saved
// map loads into a new run that relocalises against it, and bad saved maps are refused.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "algos/map_file/loaded_map.hpp"
#include "algos/map_file/saved_map.hpp"
#include "fsm/missions/sae_options.hpp"
#include "tests/engine_fixture.hpp"
#include "tests/refusal_check.hpp"
#include "tests/support.hpp"
#include "tools/common/scoring.hpp"

using namespace sae;

namespace {

struct Run {
  std::vector<Pose2> keyframe_truth;  // map frame
  double final_ate_m = 0.0;
  std::size_t closures = 0;
  std::size_t false_closures = 0;
  std::size_t scored_keyframes = 0;
  std::size_t pending_keyframes = 0;  // still in the visual pipeline when the run stopped
};

void drive(test::SimulatedRobot& robot, double duration_s, Run& run) {
  robot.engine->start();
  for (int tick = 0; tick < static_cast<int>(duration_s * 10); ++tick) {
    robot.engine->tick();
    while (run.keyframe_truth.size() < robot.engine->keyframes().size())
      run.keyframe_truth.push_back(robot.sim.true_start_pose().between(robot.sim.true_pose()));
    robot.sim.advance_to(robot.sim.now_ns() + hal::from_seconds(0.1));
  }
}

Run tour(bool loop_closure, double duration_s) {
  test::SimulatedRobot robot;
  engine::EngineOptions options;
  options.visual.loop_closure_enabled = loop_closure;
  REQUIRE(robot.build(1, 3, 1.5, options));
  // The tour twice: the second lap sees the same places from the same directions (a view seen
  // from the opposite direction shows other features and cannot close a loop).
  std::vector<Point2> laps = robot.tour;
  laps.insert(laps.end(), robot.tour.begin(), robot.tour.end());
  REQUIRE(robot.route.set_route(laps.data(), laps.size()));
  Run run;
  drive(robot, duration_s, run);
  const auto& keyframes = robot.engine->keyframes();
  double sum = 0.0;
  for (std::size_t i = 0; i < keyframes.size(); ++i) {
    sum += std::pow(keyframes[i].pose.x - run.keyframe_truth[i].x, 2) +
           std::pow(keyframes[i].pose.y - run.keyframe_truth[i].y, 2);
    if (robot.engine->visual().view_score(i) >= 0) ++run.scored_keyframes;
    if (robot.engine->visual().view_score(i) == fsm::kViewScorePending) ++run.pending_keyframes;
  }
  run.final_ate_m = std::sqrt(sum / static_cast<double>(keyframes.size()));
  for (const auto& closure : robot.engine->visual().closures()) {
    ++run.closures;
    const Pose2 truth = run.keyframe_truth[closure.from].between(run.keyframe_truth[closure.to]);
    if (tools::pose_is_wrong(closure.measurement, truth)) ++run.false_closures;
  }
  // The snapshot carries the view scores the SAE planners read.
  const auto& snapshot = robot.engine->snapshot();
  std::size_t scored = 0;
  for (std::size_t i = 0; i < snapshot.keyframes.size(); ++i)
    if (snapshot.keyframes[i].view_score >= 0) ++scored;
  CHECK(scored + 8 >= snapshot.keyframes.size());  // the last few may postdate the snapshot
  return run;
}

}  // namespace

TEST_CASE("visual loop closures on a scripted tour are true and lower the final trajectory error") {
  const Run open_loop = tour(false, 700.0);
  const Run closed = tour(true, 700.0);
  INFO("open loop ATE " << open_loop.final_ate_m << " m; with visual closures "
                        << closed.final_ate_m << " m (" << closed.closures << " closures, "
                        << closed.false_closures << " false)");
  CHECK(open_loop.closures == 0);
  CHECK(closed.closures >= 3);
  CHECK(closed.false_closures == 0);
  CHECK(closed.final_ate_m < open_loop.final_ate_m);
  // Every keyframe is scored but those the pipeline still held when the run stopped: at most
  // one per capture slot, the newest ones.
  CHECK(closed.scored_keyframes + closed.pending_keyframes == closed.keyframe_truth.size());
  CHECK(closed.pending_keyframes <= algos::VisualOptions{}.capture_slots);
}

namespace {

// The SAE mission's first act, a turn in place at home, then optionally a drive along a path and
// a second turn where it ends: plans sent one after another, each once the last is reached.
class TurnsAndTravel final : public fsm::Mission {
 public:
  TurnsAndTravel(double first_turn_rad, const std::vector<Point2>& travel, double second_turn_rad)
      : first_turn_rad_(first_turn_rad), travel_(travel), second_turn_rad_(second_turn_rad) {
    plan_.reserve(travel_.size());
  }
  const char* name() const override { return "turns and travel"; }
  std::size_t bytes_required() const override { return 0; }
  void tick(const fsm::MissionInput& input, fsm::MotionPort& motion) override {
    if (input.motion == nullptr || state_ != fsm::MissionState::running) return;
    algos::MotionOutcome outcome;
    if (plan_.plan_id != 0) {
      if (!fsm::motion_plan_ended(*input.motion, plan_.plan_id, outcome)) return;
      if (outcome != algos::MotionOutcome::reached) {
        state_ = fsm::MissionState::failed;
        return;
      }
    }
    const std::uint32_t step = plan_.plan_id;  // plans done so far
    if (step == 0 || (step == 2 && !travel_.empty())) {
      plan_.kind = algos::PlanKind::rotate_full_turn;
      plan_.path.clear();
      plan_.rotation_rad = step == 0 ? first_turn_rad_ : second_turn_rad_;
      plan_.rotation_rate_rad_s = fsm::SaeOptions{}.rotation_rate_rad_s;
    } else if (step == 1 && !travel_.empty()) {
      plan_.kind = algos::PlanKind::follow_path;
      plan_.path.clear();
      for (const Point2& p : travel_) plan_.path.push_back(p);
    } else {
      state_ = fsm::MissionState::succeeded;
      return;
    }
    plan_.plan_id = step + 1;
    motion.send(plan_);
  }
  fsm::MissionState state() const override { return state_; }
  const char* termination() const override { return ""; }
  std::uint32_t plans_sent() const { return plan_.plan_id; }

 private:
  double first_turn_rad_;
  std::vector<Point2> travel_;
  double second_turn_rad_;
  algos::Plan plan_;
  fsm::MissionState state_ = fsm::MissionState::running;
};

struct TurnRun {
  std::size_t keyframes = 0;
  std::size_t closures = 0;
  std::size_t false_closures = 0;
  double home_turn_heading_error_rad = 0.0;  // optimised, at the home turn's last keyframe
  double gyro_scale = 1.0;                   // the simulator's, for the expected open-loop error
  double closest_pair_rotation_rad = 0.0;    // the least true turning between a closure's keyframes
  std::size_t closures_within_second_turn = 0;  // both after the home turn, at one place
};

// Within one travel keyframe's spacing of each other (0.4 m at the travel's end).
constexpr double kSamePlaceM = 0.5;
// The separation the simulator's full set was run with (visual.min_turn_separation_rad, the
// default).
constexpr double kTurnSeparationRad = 5.5;

// Generated home 1, drift 3: two turns at home, then (travel_m > 0) the scripted tour's first
// travel_m metres and one turn there; then 20 s standing for the pipeline and the optimiser.
// Each tick the robot's true pose is recorded for every new keyframe.
TurnRun turns(double min_turn_separation_rad, std::uint64_t run_seed, double travel_m = 0.0,
              double min_path_separation_m = algos::VisualOptions{}.min_path_separation_m) {
  test::SimulatedRobot robot;
  engine::EngineOptions options;
  options.visual.min_turn_separation_rad = min_turn_separation_rad;
  options.visual.min_path_separation_m = min_path_separation_m;
  REQUIRE(robot.build(1, run_seed, 3.0, options));
  const double home_turn_rad = fsm::SaeOptions{}.home_rotation_rad();
  std::vector<Point2> travel;
  for (double length_m = 0.0; travel.size() < robot.tour.size() && length_m < travel_m;) {
    if (!travel.empty())
      length_m += std::hypot(robot.tour[travel.size()].x - travel.back().x,
                             robot.tour[travel.size()].y - travel.back().y);
    travel.push_back(robot.tour[travel.size()]);
  }
  TurnsAndTravel mission(home_turn_rad, travel, 2.0 * kPi);
  robot.engine = std::make_unique<engine::Engine>(robot.sim.hal(), mission);
  REQUIRE(robot.engine->configure(options));
  robot.engine->start();
  std::vector<Pose2> truth;  // per keyframe, map frame
  std::size_t home_turn_keyframes = 0;
  int standing_ticks = 0;
  for (int tick = 0; tick < 6000 && standing_ticks < 200; ++tick) {
    // The truth of a keyframe is the pose at the tick that took it, before the clock moves on.
    robot.engine->tick();
    while (truth.size() < robot.engine->keyframes().size())
      truth.push_back(robot.sim.true_start_pose().between(robot.sim.true_pose()));
    robot.sim.advance_to(robot.sim.now_ns() + hal::from_seconds(0.1));
    if (mission.plans_sent() <= 1) home_turn_keyframes = truth.size();
    if (mission.state() != fsm::MissionState::running) ++standing_ticks;
  }
  REQUIRE(mission.state() == fsm::MissionState::succeeded);
  TurnRun out;
  out.gyro_scale = robot.sim.gyro_scale();
  const auto& keyframes = robot.engine->keyframes();
  out.keyframes = keyframes.size();
  REQUIRE(home_turn_keyframes >= 2);
  const std::size_t last_of_turn = home_turn_keyframes - 1;
  out.home_turn_heading_error_rad =
      std::abs(wrap_angle(keyframes[last_of_turn].pose.yaw - truth[last_of_turn].yaw));
  // The true rotation turned up to each keyframe, unwrapped (keyframes are well under pi apart).
  std::vector<double> turned_rad(out.keyframes, 0.0);
  for (std::size_t i = 1; i < out.keyframes; ++i)
    turned_rad[i] = turned_rad[i - 1] + wrap_angle(truth[i].yaw - truth[i - 1].yaw);
  out.closest_pair_rotation_rad = 1e9;
  for (const auto& closure : robot.engine->visual().closures()) {
    ++out.closures;
    const Pose2 relative = truth[closure.from].between(truth[closure.to]);
    if (tools::pose_is_wrong(closure.measurement, relative)) ++out.false_closures;
    out.closest_pair_rotation_rad = std::min(
        out.closest_pair_rotation_rad, std::abs(turned_rad[closure.to] - turned_rad[closure.from]));
    // A closure of the second turn with itself: both keyframes after the home turn, at one place
    // (the travel's last keyframe stands next to where the turn is made).
    if (closure.from >= home_turn_keyframes && std::hypot(relative.x, relative.y) < kSamePlaceM)
      ++out.closures_within_second_turn;
  }
  return out;
}

}  // namespace

TEST_CASE("the turn at home closes with its own start and takes the gyro's error out") {
  // A turn in place travels no distance, so by distance alone (min_turn_separation_rad = 0) no
  // keyframe of the home turn is ever a candidate for another, and the gyro's error over the
  // turn stays in every later heading. With candidates also eligible after 5.5 rad of turning
  // while none is far enough back along the path, the end of the turn closes with its start.
  const std::uint64_t run_seed = GENERATE(1, 3, 4);
  const TurnRun distance_only = turns(0.0, run_seed);
  const TurnRun by_turn = turns(kTurnSeparationRad, run_seed);
  const double scale_error_rad =
      std::abs(distance_only.gyro_scale - 1.0) * fsm::SaeOptions{}.home_rotation_rad();
  INFO("seed " << run_seed << ", gyro scale " << distance_only.gyro_scale << " (" << scale_error_rad
               << " rad over the turn): heading error at its end "
               << distance_only.home_turn_heading_error_rad << " rad by distance only, "
               << by_turn.home_turn_heading_error_rad << " rad by turn, with " << by_turn.closures
               << " closures (" << by_turn.false_closures << " false) of " << by_turn.keyframes
               << " keyframes");
  CHECK(algos::VisualOptions{}.min_turn_separation_rad == kTurnSeparationRad);  // on by default
  CHECK(distance_only.closures == 0);
  if (run_seed == 1) {
    // Seed 1 draws a gyro scale error of -1.2 % (drift 3): 0.15 rad over two turns, far above
    // what the bias leaves after the engine's standstill estimate, so the open-loop run shows
    // the scale's error.
    REQUIRE(scale_error_rad > 0.1);
    CHECK(distance_only.home_turn_heading_error_rad > 0.7 * scale_error_rad);
    CHECK(distance_only.home_turn_heading_error_rad < 1.3 * scale_error_rad);
  }
  CHECK(by_turn.closures >= 1);
  CHECK(by_turn.false_closures == 0);
  // Closures pair keyframes one turn apart; the ones after the last closure keep part of the
  // error, and the optimiser weighs the closures against the odometry: at least a 70 % cut.
  CHECK(by_turn.home_turn_heading_error_rad < 0.3 * distance_only.home_turn_heading_error_rad);
  if (run_seed == 1)
    CHECK(by_turn.home_turn_heading_error_rad < 0.15 * distance_only.home_turn_heading_error_rad);
  // Every closure joins keyframes at least 5.5 rad of turning apart (true rotation; the
  // odometry's differs from it by the gyro's error, under 0.2 rad here).
  CHECK(by_turn.closest_pair_rotation_rad > 5.3);
}

TEST_CASE("a turn after travelling closes with older keyframes only, never with itself") {
  // Once keyframes lie min_path_separation_m back along the path, only they are candidates: a
  // lighthouse's own earlier keyframes, one full turn back, are not (they would take the
  // verifications from the older ones). 6 m of the tour, then one turn.
  const TurnRun run = turns(kTurnSeparationRad, 1, 6.0);
  INFO(run.closures << " closures (" << run.false_closures << " false), "
                    << run.closures_within_second_turn << " within the second turn");
  CHECK(run.closures >= 1);  // the home turn's, at least
  CHECK(run.false_closures == 0);
  CHECK(run.closures_within_second_turn == 0);
  // The check can see it: with no keyframe ever far enough back along the path
  // (min_path_separation_m 1000 m), turning decides every time, and the same turn closes with
  // itself.
  const TurnRun turning_always = turns(kTurnSeparationRad, 1, 6.0, 1000.0);
  CHECK(turning_always.closures_within_second_turn >= 1);
  CHECK(turning_always.false_closures == 0);
}

namespace {
// The simulator's camera with every pair's stamp moved `age_s` into the past, as a camera queue
// that stopped delivering its newest frame hands out older ones.
class AgedStereo final : public hal::StereoCamera {
 public:
  AgedStereo(hal::StereoCamera& camera, double age_s)
      : camera_(camera), age_ns_(hal::from_seconds(age_s)) {}
  hal::StereoCameraInfo info() const override { return camera_.info(); }
  hal::ReadResult read(hal::StereoFrame& frame) override {
    const hal::ReadResult result = camera_.read(frame);
    if (result == hal::ReadResult::new_data) frame.stamp_ns -= age_ns_;
    return result;
  }

 private:
  hal::StereoCamera& camera_;
  hal::TimeNs age_ns_;
};

struct AgedRun {
  std::uint64_t stale = 0, missing = 0, frames = 0;
  std::size_t keyframes = 0;
};

// The scripted tour for 20 s with the camera's pairs `age_s` old.
AgedRun aged_pairs(double age_s) {
  test::SimulatedRobot robot;
  REQUIRE(robot.build(1, 1, 0.0));
  const hal::Hal real = robot.sim.hal();
  AgedStereo aged(real.stereo, age_s);
  engine::Engine engine(hal::Hal{real.clock, real.depth, real.imu, real.drive, aged}, robot.route);
  REQUIRE(engine.configure(engine::EngineOptions{}));
  engine.start();
  for (int tick = 0; tick < 200; ++tick) robot.step(engine);
  return {engine.counters().camera_pairs_stale, engine.counters().camera_frames_missing,
          engine.visual().counters().frames, engine.keyframes().size()};
}
}  // namespace

TEST_CASE("a stereo pair from another time than its keyframe is not used") {
  // The simulator's camera runs at 10 Hz and visual.max_pair_age_frames is 1.5: a pair may be
  // 0.15 s from its keyframe's tick.
  REQUIRE(algos::VisualOptions{}.max_pair_age_frames == 1.5);
  REQUIRE(sim::SimOptions{}.stereo.frame_rate_hz == 10.0);
  const AgedRun fresh = aged_pairs(0.0), within = aged_pairs(0.14), stale = aged_pairs(0.16);
  INFO(fresh.keyframes << " keyframes; pairs used fresh " << fresh.frames << ", 0.14 s old "
                       << within.frames << ", 0.16 s old " << stale.frames);
  REQUIRE(fresh.keyframes >= 10);
  CHECK(fresh.missing == 0);
  CHECK(fresh.stale == 0);
  CHECK(fresh.frames == fresh.keyframes);
  CHECK(within.stale == 0);
  CHECK(within.frames == within.keyframes);
  // Every pair read, none used: the keyframes keep no view (and make no closure).
  CHECK(stale.missing == 0);
  CHECK(stale.stale == stale.keyframes);
  CHECK(stale.frames == 0);
}

TEST_CASE("shared features: a descriptor within max_hamming bits of any stored one, counted once") {
  algos::KeyframeFeatures a, b;
  a.reserve(4);
  b.reserve(3);
  const auto descriptor_with_bits = [](int bits) {
    algos::Descriptor d;
    for (int i = 0; i < bits; ++i)
      d.bytes[i / 8] = static_cast<std::uint8_t>(d.bytes[i / 8] | (1u << (i % 8)));
    return d;
  };
  // b: 0, 40 and 200 bits set (prefixes); a: 10, 41, 90 and 120 bits. Distances of a's to b's
  // nearest: 10 (to 0), 1 (to 40), 50 (to 40), 80 (to 40 or 200).
  for (int bits : {0, 40, 200}) REQUIRE(b.add(algos::Keypoint{}, descriptor_with_bits(bits)));
  for (int bits : {10, 41, 90, 120}) REQUIRE(a.add(algos::Keypoint{}, descriptor_with_bits(bits)));
  CHECK(algos::shared_features(a, b, 0) == 0);
  CHECK(algos::shared_features(a, b, 1) == 1);
  CHECK(algos::shared_features(a, b, 10) == 2);
  CHECK(algos::shared_features(a, b, 49) == 2);
  CHECK(algos::shared_features(a, b, 50) == 3);
  CHECK(algos::shared_features(a, b, 80) == 4);
  CHECK(algos::shared_features(b, a, 10) == 2);  // 0 -> 10, 40 -> 41; 200 is 80 from 120
}

TEST_CASE("keyframe culling: a second lap's keyframes add no view and are not stored") {
  // The scripted tour twice: on the second lap the stored keyframes of the first see the same
  // views, so culling stores far fewer keyframes; with cull_distance_m = 0 none is culled. Culling
  // from the start (cull_from_fraction 0) and from half a store as large as the unculled run
  // needs (the first half stored as without culling). A store of 16 slots fills: the rest is
  // counted in store_full.
  std::uint64_t stored_without = 0;
  for (const double cull_from_fraction : {-1.0, 0.0, 0.5}) {
    test::SimulatedRobot robot;
    engine::EngineOptions options;
    options.visual.cull_distance_m = cull_from_fraction < 0.0 ? 0.0 : 0.5;
    options.visual.cull_angle_rad = 0.6;
    options.visual.cull_shared_fraction = 0.3;
    options.visual.cull_from_fraction = std::max(0.0, cull_from_fraction);
    if (cull_from_fraction > 0.0) {
      options.visual.store_capacity_keyframes = static_cast<std::size_t>(stored_without);
      options.visual.min_store_capacity_keyframes = 1;
    }
    REQUIRE(robot.build(1, 3, 1.5, options));
    std::vector<Point2> laps = robot.tour;
    laps.insert(laps.end(), robot.tour.begin(), robot.tour.end());
    REQUIRE(robot.route.set_route(laps.data(), laps.size()));
    Run run;
    drive(robot, 500.0, run);
    const algos::VisualCounters& c = robot.engine->visual().counters();
    INFO("cull_from_fraction " << cull_from_fraction << ": " << c.stored << " stored, " << c.culled
                               << " culled of " << c.frames << " frames");
    CHECK(c.store_full == 0);
    CHECK(c.stored == robot.engine->visual().store().size());
    if (cull_from_fraction < 0.0) {
      CHECK(c.culled == 0);
      stored_without = c.stored;
    } else if (cull_from_fraction == 0.0) {
      CHECK(c.culled > 0);
      CHECK(c.stored + c.culled <= stored_without + stored_without / 10);
      CHECK(c.stored < stored_without * 3 / 4);
    } else {
      // Nothing is culled before half the slots are taken, then the second lap is.
      CHECK(c.culled > 0);
      CHECK(c.stored >= stored_without / 2);
      CHECK(c.stored < stored_without);
    }
  }
  test::SimulatedRobot robot;
  engine::EngineOptions options;
  options.visual.store_capacity_keyframes = 16;
  options.visual.min_store_capacity_keyframes = 16;
  REQUIRE(robot.build(1, 3, 1.5, options));
  Run run;
  drive(robot, 200.0, run);
  const algos::VisualCounters& c = robot.engine->visual().counters();
  CHECK(c.stored == 16);
  CHECK(robot.engine->visual().store().size() == 16);
  CHECK(c.store_full > 0);
  algos::VisualOptions bad;
  bad.cull_shared_fraction = 1.5;
  bad.cull_max_hamming = 300;
  bad.cull_from_fraction = -0.1;
  test::check_refusal_names(
      bad.validate(),
      {"visual.cull_shared_fraction", "visual.cull_from_fraction", "visual.cull_max_hamming"});
}

TEST_CASE("with a saved map the live store gets the slots the budget leaves; less is refused") {
  const std::string path = test::temporary_dir("saved-map-budget") + "/home.saemap";
  engine::EngineOptions options;
  std::size_t without_map_bytes = 0;
  {
    test::SimulatedRobot robot;
    REQUIRE(robot.build(1, 4, 1.0, options));
    Run run;
    drive(robot, 60.0, run);
    without_map_bytes = robot.engine->budget().total_bytes();
    REQUIRE(robot.engine->visual().store().size() > 10);
    REQUIRE(algos::map_file::save_map(robot.map_view(), path));
  }
  algos::map_file::LoadedMap map;
  REQUIRE(test::load_engine_map(path, options, map));
  const std::size_t slot_bytes = algos::VisualFrontEnd::bytes_per_store_slot(options.visual);
  // What the map adds: configured with a budget large enough for everything, the live store
  // keeps every configured slot.
  engine::EngineOptions roomy = options;
  roomy.memory_budget_bytes = 1u << 30;
  std::size_t map_bytes = 0;
  {
    test::SimulatedRobot robot;
    REQUIRE(robot.build(1, 9, 1.0, roomy, sim::FaultOptions{}, &map));
    const engine::Engine& e = *robot.engine;
    CHECK(e.visual().store().capacity() == options.visual.store_capacity_keyframes);
    map_bytes = e.budget().total_bytes() - without_map_bytes;
    CHECK(map_bytes > map.features().size() * slot_bytes);
  }
  // A budget 100.5 slots short of everything: the live store gives up 101 slots and fits.
  engine::EngineOptions tight = options;
  tight.memory_budget_bytes = without_map_bytes + map_bytes - 100 * slot_bytes - slot_bytes / 2;
  {
    test::SimulatedRobot robot;
    REQUIRE(robot.build(1, 9, 1.0, tight, sim::FaultOptions{}, &map));
    const engine::Engine& e = *robot.engine;
    CHECK(e.visual().store().capacity() == options.visual.store_capacity_keyframes - 101);
    CHECK(e.budget().total_bytes() <= tight.memory_budget_bytes);
    CHECK(e.budget().budget_bytes() - e.budget().total_bytes() < slot_bytes);
  }
  // Short by more than the store can give (it keeps visual.min_store_capacity_keyframes): refused
  // over budget, the table listing the saved map.
  engine::EngineOptions starved = options;
  starved.memory_budget_bytes =
      without_map_bytes + map_bytes -
      (options.visual.store_capacity_keyframes - options.visual.min_store_capacity_keyframes + 1) *
          slot_bytes;
  {
    test::SimulatedRobot robot;
    test::check_refusal_names(robot.build(1, 9, 1.0, starved, sim::FaultOptions{}, &map),
                              {"memory budget exceeded", "saved map"});
  }
  algos::VisualOptions bad;
  bad.min_store_capacity_keyframes = bad.store_capacity_keyframes + 1;
  test::check_refusal_names(bad.validate(), {"visual.min_store_capacity_keyframes"});
}

TEST_CASE("a saved map loads into a new run, which relocalises against it correctly") {
  const std::string path = test::temporary_dir("saved-map") + "/home.saemap";
  engine::EngineOptions options;
  // The saved run's keyframes: id, estimated pose (the saved map's frame) and true pose.
  struct SavedKeyframe {
    std::uint32_t id;
    Pose2 estimate, truth;
  };
  std::vector<SavedKeyframe> saved;
  {
    test::SimulatedRobot robot;
    REQUIRE(robot.build(1, 4, 1.0, options));
    Run run;
    drive(robot, 300.0, run);
    for (std::size_t i = 0; i < robot.engine->keyframes().size(); ++i)
      saved.push_back({robot.engine->keyframes()[i].id, robot.engine->keyframes()[i].pose,
                       run.keyframe_truth[i]});
    REQUIRE(robot.engine->visual().store().size() > 50);
    REQUIRE(algos::map_file::save_map(robot.map_view(), path));
  }
  algos::map_file::LoadedMap map;
  REQUIRE(test::load_engine_map(path, options, map));

  // Another run seed (other sensor noise and drift), the same home: every relocalisation must give
  // the true pose in the saved map's frame (anchored at the same home start). That frame is the
  // saved run's estimate, off the truth by its own SLAM error (0.4 m at the end of its 300 s with
  // drift), so the pose is checked against the matched saved keyframe's estimate composed with
  // the true motion from it to the live keyframe: the relocaliser's error alone.
  test::SimulatedRobot robot;
  REQUIRE(robot.build(1, 9, 1.0, options, sim::FaultOptions{}, &map));
  engine::Engine& relocalising = *robot.engine;
  // The live grid starts as the saved one.
  CHECK(relocalising.map().cells() == map.grid().cells());
  relocalising.start();
  std::vector<Pose2> truth;
  for (int tick = 0; tick < 2000; ++tick) {
    relocalising.tick();
    while (truth.size() < relocalising.keyframes().size())
      truth.push_back(robot.sim.true_start_pose().between(robot.sim.true_pose()));
    robot.sim.advance_to(robot.sim.now_ns() + hal::from_seconds(0.1));
  }
  const auto& r = relocalising.relocaliser();
  INFO(r.counters().queries << " queries, " << r.counters().relocalised << " relocalised, "
                            << r.counters().failed << " failed");
  CHECK(r.counters().relocalised >= 5);
  for (const auto& event : r.events()) {
    const SavedKeyframe* matched = nullptr;
    for (const SavedKeyframe& k : saved)
      if (k.id == event.saved_keyframe) matched = &k;
    REQUIRE(matched != nullptr);
    const Pose2 expected = matched->estimate.compose(matched->truth.between(truth[event.keyframe]));
    const Pose2 error = expected.between(event.pose);
    const Pose2 map_error = matched->truth.between(matched->estimate);
    INFO("live keyframe " << event.keyframe << ", saved keyframe " << event.saved_keyframe << ", "
                          << event.inliers << " inliers; the saved map is off the truth there by "
                          << std::hypot(map_error.x, map_error.y) << " m");
    CHECK(std::hypot(error.x, error.y) <= 0.3);
    CHECK(std::fabs(wrap_angle(error.yaw)) <= 10.0 * kPi / 180.0);
  }

  // The same run with an uncertainty bound no verified transform meets (0.1 mm): every match is
  // refused as too uncertain, the queries go on through the whole map and fail, none relocalises.
  {
    engine::EngineOptions strict = options;
    strict.relocalisation.max_sigma_m = 1e-4;
    test::SimulatedRobot robot3;
    REQUIRE(robot3.build(1, 9, 1.0, strict, sim::FaultOptions{}, &map));
    engine::Engine& refusing = *robot3.engine;
    refusing.start();
    for (int tick = 0; tick < 2000; ++tick) robot3.step(refusing);
    const auto& c = refusing.relocaliser().counters();
    CHECK(c.relocalised == 0);
    CHECK(c.rejected_uncertain > 0);
    CHECK(c.failed + 1 >= c.queries);  // the last query may still be running
  }

  // A map saved at another resolution does not fit this configuration: refused by name.
  engine::EngineOptions other = options;
  other.map.resolution_m = 0.1;
  test::SimulatedRobot robot2;
  test::check_refusal_names(robot2.build(1, 9, 1.0, other, sim::FaultOptions{}, &map),
                            {"saved map", "map.* settings"});
}
