// Faults injected by the simulator (platform/sim/fault_model.hpp) in short simulated runs of the
// engine on a scripted tour: each fault's engine counter against the number injected (known from
// the settings, or from the simulator's own count for the random ones), the sensor watchdog
// stopping the base within its period and resuming after, and the fault-free run counting nothing.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "tests/engine_fixture.hpp"

using namespace sae;

namespace {

// Records the true speed at every tick (the watchdog tests read when the base stopped).
struct SpeedLog final : engine::TickObserver {
  const sim::SimBackend* sim = nullptr;
  std::vector<double> time_s, speed_m_s;
  void after_tick(hal::TimeNs now_ns) override {
    time_s.push_back(hal::to_seconds(now_ns));
    speed_m_s.push_back(std::fabs(sim->true_speed_m_s()) + std::fabs(sim->true_yaw_rate_rad_s()));
  }
};

// One run: world 1, run seed 5, drift 1, the engine's run() (so the clock's sleeps, and its
// jumps, are the HAL's), for `duration_s` of simulated time.
struct FaultRun {
  test::SimulatedRobot robot;
  SpeedLog log;
  FaultRun(const sim::FaultOptions& faults, double duration_s,
           const engine::EngineOptions& options = engine::EngineOptions{}) {
    REQUIRE(robot.build(1, 5, 1.0, options, faults));
    log.sim = &robot.sim;
    robot.engine->run(duration_s, &log);
  }
  const engine::EngineCounters& counters() const { return robot.engine->counters(); }
  const sim::FaultCounters& injected() const { return robot.sim.fault_counters(); }
  // Largest motion (|v| + |w|) over ticks in [from_s, to_s).
  double max_motion(double from_s, double to_s) const {
    double m = 0.0;
    for (std::size_t i = 0; i < log.time_s.size(); ++i)
      if (log.time_s[i] >= from_s && log.time_s[i] < to_s) m = std::max(m, log.speed_m_s[i]);
    return m;
  }
};

}  // namespace

TEST_CASE("a fault-free run injects and detects nothing") {
  FaultRun run(sim::FaultOptions{}, 90.0);
  const engine::EngineCounters& c = run.counters();
  CHECK(c.camera_frames_missing == 0);
  CHECK(c.imu_samples_rejected == 0);
  CHECK(c.depth_dropouts == 0);
  CHECK(c.depth_frames_max_range == 0);
  CHECK(c.wheel_slip_detected == 0);
  CHECK(c.clock_jumps == 0);
  CHECK(c.watchdog_stops == 0);
  CHECK(run.injected().stereo_frames_dropped == 0);
  CHECK(run.injected().imu_spikes == 0);
  CHECK(run.robot.sim.distance_travelled_m() > 10.0);
}

TEST_CASE("camera: lost captures and a 5 s blackout are each counted as a missing frame") {
  sim::FaultOptions faults;
  faults.stereo_drop_probability = 0.2;
  faults.stereo_fault = {30.0, 35.0};
  FaultRun run(faults, 90.0);
  const sim::FaultCounters& f = run.injected();
  INFO("dropped " << f.stereo_frames_dropped << ", blackout reads " << f.stereo_fault_reads
                  << ", keyframes " << run.robot.engine->keyframes().size());
  // The engine reads the camera once per keyframe, so every injected loss is one keyframe.
  CHECK(f.stereo_frames_dropped > 5);
  CHECK(f.stereo_fault_reads > 0);
  CHECK(run.counters().camera_frames_missing == f.stereo_frames_dropped + f.stereo_fault_reads);
  CHECK(run.counters().stereo_faults == f.stereo_fault_reads);
  CHECK(run.robot.engine->visual().counters().missing_frames ==
        run.counters().camera_frames_missing);
}

TEST_CASE("IMU: spikes and a saturated window are rejected sample by sample") {
  sim::FaultOptions faults;
  faults.imu_spike_probability = 0.01;
  faults.imu_saturation = {20.0, 25.0};
  FaultRun run(faults, 60.0);
  const sim::FaultCounters& f = run.injected();
  // 100 Hz for 60 s: about 60 spikes (binomial, sigma ~8); every spike (20 rad/s) is clipped at
  // the 8.7 rad/s rail. The window holds samples at 20.00, 20.01, ..., 24.99 s: 500.
  CHECK(f.imu_spikes >= 30);
  CHECK(f.imu_spikes <= 90);
  const std::uint64_t window_samples = 500;
  const std::uint64_t spikes_in_window_upper = f.imu_spikes;  // a spike inside is the rail anyway
  CHECK(f.imu_samples_saturated >= window_samples);
  CHECK(f.imu_samples_saturated <= window_samples + spikes_in_window_upper);
  CHECK(run.counters().imu_samples_rejected == f.imu_samples_saturated);
  CHECK(run.counters().imu_samples_saturated == f.imu_samples_saturated);
  // The heading came from the encoders meanwhile: it stays within a few degrees of the truth.
  const Pose2 truth = run.robot.sim.true_start_pose().between(run.robot.sim.true_pose());
  CHECK(std::fabs(wrap_angle(run.robot.engine->pose().yaw - truth.yaw)) < 5.0 * kPi / 180.0);
}

TEST_CASE("a slipping wheel is detected against the gyro and its distance corrected") {
  sim::FaultOptions faults;
  faults.wheel_slip = {20.0, 50.0};
  faults.wheel_slip_factor = 2.0;
  engine::EngineOptions unguarded;
  // Detection off (per tick and summed): the slip goes through.
  unguarded.dead_reckoning.wheel_slip_turn_rad = 0.0;
  unguarded.dead_reckoning.wheel_slip_window_turn_rad = 0.0;
  FaultRun guarded_run(faults, 60.0);
  FaultRun unguarded_run(faults, 60.0, unguarded);
  const auto distance_error = [](const FaultRun& r) {
    return std::fabs(r.robot.engine->distance_m() - r.robot.sim.distance_travelled_m());
  };
  INFO("slip steps " << guarded_run.injected().wheel_slip_steps << ", detected "
                     << guarded_run.counters().wheel_slip_detected << "; distance error "
                     << distance_error(guarded_run) << " m guarded, "
                     << distance_error(unguarded_run) << " m unguarded");
  // 30 s at 200 Hz: at most 6000 slipping steps, 300 ticks.
  CHECK(guarded_run.injected().wheel_slip_steps > 1000);
  CHECK(guarded_run.injected().wheel_slip_steps <= 6000);
  CHECK(guarded_run.counters().wheel_slip_detected > 50);
  // The summed rule can flag up to its 10-update window after the slip ends.
  CHECK(guarded_run.counters().wheel_slip_detected <= 300 + 10);
  CHECK(unguarded_run.counters().wheel_slip_detected == 0);
  // One wheel counting double adds half of its travel to the distance: metres over 30 s.
  CHECK(distance_error(unguarded_run) > 1.0);
  CHECK(distance_error(guarded_run) < 0.5 * distance_error(unguarded_run));
}

TEST_CASE("depth: max-range bursts are never integrated, dropouts are counted") {
  sim::FaultOptions faults;
  faults.depth_max_range = {20.0, 22.0};
  faults.depth_max_range_probability = 0.05;
  faults.depth_dropout_probability = 0.05;
  FaultRun run(faults, 60.0);
  const sim::FaultCounters& f = run.injected();
  INFO("max-range frames " << f.depth_max_range_frames << ", dropouts " << f.depth_dropout_frames
                           << "; detected " << run.counters().depth_frames_max_range << ", "
                           << run.counters().depth_dropouts);
  // The engine reads every depth frame (10 Hz frames, 10 Hz ticks); the last frame of the run
  // may come after the last tick. The window alone holds 20 frames.
  CHECK(f.depth_max_range_frames >= 20);
  CHECK(run.counters().depth_frames_max_range <= f.depth_max_range_frames);
  CHECK(run.counters().depth_frames_max_range + 1 >= f.depth_max_range_frames);
  // A frame with no return is a dropout only where the last frame saw walls well inside the
  // range from about the same pose (a real scene can return nothing): never more than injected.
  CHECK(f.depth_dropout_frames > 10);
  CHECK(run.counters().depth_dropouts <= f.depth_dropout_frames);
  CHECK(run.counters().depth_dropouts * 2 >= f.depth_dropout_frames);
}

TEST_CASE("watchdog: a silent depth sensor stops the base within its period, driving resumes") {
  sim::FaultOptions faults;
  faults.depth_fault = {20.0, 25.0};
  FaultRun run(faults, 45.0);
  const double watchdog_s = engine::EngineOptions{}.sensor_watchdog_s;
  // Stopped: the watchdog's period, one tick, then braking from at most 0.3 m/s at 0.5 m/s^2
  // and 1 rad/s at 2 rad/s^2 (0.6 s), one more tick.
  const double stopped_by_s = 20.0 + watchdog_s + 0.1 + 0.6 + 0.1;
  CHECK(run.max_motion(19.0, 20.0) > 0.05);  // it was driving
  CHECK(run.max_motion(stopped_by_s, 25.0) == 0.0);
  CHECK(run.max_motion(25.0, 35.0) > 0.05);  // and drives again
  CHECK(run.counters().watchdog_stops == 1);
  CHECK(run.counters().watchdog_recoveries == 1);
  CHECK(run.counters().depth_faults == run.injected().depth_fault_reads);
  CHECK(run.injected().depth_fault_reads == 50);  // one read a tick, 5 s at 10 Hz
}

TEST_CASE("watchdog: a silent IMU stops the base too") {
  sim::FaultOptions faults;
  faults.imu_dropout = {20.0, 22.0};
  FaultRun run(faults, 35.0);
  CHECK(run.max_motion(20.0 + 0.5 + 0.8, 22.0) == 0.0);
  CHECK(run.max_motion(22.0, 32.0) > 0.05);
  CHECK(run.counters().watchdog_stops == 1);
  CHECK(run.counters().watchdog_recoveries == 1);
  CHECK(run.injected().imu_samples_dropped == 200);  // 2 s at 100 Hz
}

TEST_CASE("clock jumps: each is counted once, with the periods it skipped") {
  sim::FaultOptions faults;
  faults.clock_jump = {20.0, 30.0};
  faults.clock_jump_every_s = 1.0;
  faults.clock_jump_s = 0.5;
  FaultRun run(faults, 45.0);
  // Jump times 20, 21, ..., 29 s: 10. Each sleep lands 0.5 s past its deadline, so the next tick
  // starts 0.6 s after the last: 5 periods skipped a jump.
  CHECK(run.injected().clock_jumps == 10);
  CHECK(run.counters().clock_jumps == 10);
  CHECK(run.counters().ticks_missed == 50);
  CHECK(run.robot.engine->statistics().overruns() == 0);  // the jumps were in the sleeps
}

TEST_CASE("kidnap: the base is set down 0.5 m aside, unseen by encoders and gyro") {
  sim::FaultOptions faults;
  faults.kidnap_at_s = 30.0;
  faults.kidnap_distance_m = 0.5;
  test::SimulatedRobot robot;
  REQUIRE(robot.build(1, 5, 0.0, engine::EngineOptions{}, faults));  // drift 0: only the kidnap
  robot.engine->run(29.9);
  const Pose2 before = robot.sim.true_start_pose().between(robot.sim.true_pose());
  const Pose2 believed_before = robot.engine->pose();
  robot.engine->run(0.2);
  const Pose2 after = robot.sim.true_start_pose().between(robot.sim.true_pose());
  const Pose2 believed_after = robot.engine->pose();
  CHECK(robot.sim.fault_counters().kidnaps == 1);
  // The truth moved ~0.5 m in 0.2 s (at most 0.06 m of it driving); the belief only drove.
  CHECK(std::hypot(after.x - before.x, after.y - before.y) > 0.44);
  CHECK(std::hypot(believed_after.x - believed_before.x, believed_after.y - believed_before.y) <
        0.07);
  robot.engine->run(30.0);  // and the engine goes on without a fault
  CHECK(robot.engine->state() != engine::EngineState::unconfigured);
}

TEST_CASE("wrong loop-closure candidates handed to verification are all rejected") {
  engine::EngineOptions options;
  options.visual.test_wrong_candidate_fraction = 1.0;  // every candidate swapped
  test::SimulatedRobot robot;
  REQUIRE(robot.build(1, 3, 1.5, options));
  std::vector<Point2> laps = robot.tour;  // twice: the second lap revisits (test_engine_visual)
  laps.insert(laps.end(), robot.tour.begin(), robot.tour.end());
  REQUIRE(robot.route.set_route(laps.data(), laps.size()));
  robot.engine->run(700.0);
  const algos::VisualCounters& v = robot.engine->visual().counters();
  INFO("verifications " << v.verifications << ", swapped " << v.test_wrong_candidates
                        << ", accepted " << v.accepted);
  CHECK(v.test_wrong_candidates >= 3);
  CHECK(v.test_wrong_candidates + 1 >= v.verifications);  // all but a search with 1 eligible
  CHECK(v.test_wrong_candidates_accepted == 0);
}
