// End to end: the simulator drives the QCS605 backend's fake devices (Z16 depth and GREY stereo
// on fake V4L2 nodes, IMU scans through an IIO FIFO, the motor MCU on a pty), the backend reads
// them, and the engine explores on it. With perfect odometry (drift 0) the engine's pose must
// follow the truth and its map must sit on the true walls: a wrong unit, sign, frame or stamp in
// any driver would show here.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "engine/engine.hpp"
#include "fsm/missions/fe_mission.hpp"
#include "platform/qcs605/backend.hpp"
#include "platform/sim/sim_backend.hpp"
#include "platform/sim/world.hpp"
#include "tests/qcs605/simulated_board.hpp"
#include "tools/common/scoring.hpp"

using namespace sae;

namespace {
// The true pose (map frame) of each keyframe, taken at the tick that made it.
class KeyframeTruth final : public engine::TickObserver {
 public:
  KeyframeTruth(const sim::SimBackend& sim, const engine::Engine& engine)
      : sim_(sim), engine_(engine) {}
  void after_tick(hal::TimeNs) override {
    while (truth.size() < engine_.keyframes().size())
      truth.push_back(sim_.true_start_pose().between(sim_.true_pose()));
  }
  std::vector<Pose2> truth;

 private:
  const sim::SimBackend& sim_;
  const engine::Engine& engine_;
};
}  // namespace

TEST_CASE("the engine explores on the QCS605 backend fed by the simulator") {
  sim::World world;
  REQUIRE(sim::generate_home(1, sim::HomeGeneratorOptions{}, world));
  sim::SimOptions sim_options;
  sim_options.drift_scale = 0.0;
  sim::SimBackend sim;
  REQUIRE(sim.init(world, sim_options, 1));
  test::SimulatedBoard simulated(sim);

  qcs605::Qcs605Backend backend(simulated.kernel);
  const Status opened = backend.open(simulated.board);
  INFO(opened.message());
  REQUIRE(opened);

  engine::EngineOptions options;
  algos::OccupancyGrid geometry;
  REQUIRE(geometry.reserve(options.map));
  fsm::ExplorationOptions exploration;
  exploration.explorer.costmap.footprint_radius_m = simulated.board.base.limits.footprint_radius_m;
  fsm::FeMission mission;
  REQUIRE(mission.reserve(exploration, fsm::FeMissionOptions{}, geometry));
  engine::Engine engine(backend.hal(), mission);
  REQUIRE(engine.configure(options));
  engine.start();
  const double duration_s = 90.0;
  KeyframeTruth keyframe_truth(sim, engine);
  engine.run(duration_s, &keyframe_truth);
  backend.close();

  // The devices delivered without loss or fault.
  INFO("depth delivered " << backend.depth_counters().delivered << ", stereo pairs "
                          << backend.stereo_counters().pairs << ", commands "
                          << simulated.commands_executed);
  CHECK(engine.counters().depth_faults == 0);
  CHECK(engine.counters().odometry_faults == 0);
  CHECK(engine.counters().stereo_faults == 0);
  CHECK(engine.counters().gyro_faults == 0);
  CHECK(engine.counters().depth_frames >
        0.8 * duration_s * simulated.board.depth.info.frame_rate_hz);
  CHECK(engine.counters().imu_samples > 0.9 * duration_s * simulated.board.imu.sample_rate_hz);
  CHECK(backend.depth_counters().dropped == 0);
  // The engine asks for a stereo pair only when it needs one (keyframes), so pairs delivered
  // count its reads, not the camera's frames.
  CHECK(backend.stereo_counters().pairs > 0);
  CHECK(backend.stereo_counters().worst_skew_ns == 0);
  CHECK(backend.stereo_counters().skew_rejected == 0);
  // Read only on keyframes, yet drained between ticks: no frame was lost for want of a buffer,
  // and every pair the engine read was the camera's newest, at its keyframe's time.
  CHECK(backend.stereo_left_counters().dropped == 0);
  CHECK(engine.counters().camera_frames_missing == 0);
  CHECK(engine.counters().camera_pairs_stale == 0);
  CHECK(backend.imu().counters().dropped_overflow == 0);
  CHECK(backend.drive().counters().silences == 0);
  CHECK(simulated.imu_write_failures == 0);
  CHECK(simulated.mcu_write_failures() == 0);
  CHECK(simulated.commands_executed > 0.9 * duration_s * 10.0);

  // The robot moved, and the engine knows where it is: the map frame is the true start pose.
  CHECK(sim.distance_travelled_m() > 3.0);
  const Pose2 truth = sim.true_start_pose().inverse().compose(sim.true_pose());
  const Pose2 believed = engine.pose();
  INFO("truth " << truth.x << " " << truth.y << " " << truth.yaw << ", believed " << believed.x
                << " " << believed.y << " " << believed.yaw);
  CHECK(std::hypot(truth.x - believed.x, truth.y - believed.y) < 0.10);
  CHECK(std::fabs(wrap_angle(truth.yaw - believed.yaw)) < 2.0 * kPi / 180.0);
  CHECK(engine.keyframes().size() >= 3);
  CHECK(engine.visual().counters().frames > 0);
  // The turn at home closes with its own start (visual.min_turn_separation_rad): with drift 0
  // every closure must measure the true relative pose. A pair older than its keyframe once made
  // this one 7.5 degrees wrong.
  REQUIRE(keyframe_truth.truth.size() == engine.keyframes().size());
  CHECK(engine.visual().closures().size() >= 1);
  for (const auto& closure : engine.visual().closures()) {
    const Pose2 relative =
        keyframe_truth.truth[closure.from].between(keyframe_truth.truth[closure.to]);
    INFO("closure " << closure.from << " -> " << closure.to << ": measured "
                    << closure.measurement.x << " " << closure.measurement.y << " "
                    << closure.measurement.yaw << ", true " << relative.x << " " << relative.y
                    << " " << relative.yaw);
    CHECK(std::hypot(closure.measurement.x - relative.x, closure.measurement.y - relative.y) <
          0.05);
    CHECK(std::fabs(wrap_angle(closure.measurement.yaw - relative.yaw)) < 0.02);
  }
  // Depth in metres along the right axis, mounted where the board says: the map's walls are on
  // the true walls.
  CHECK(tools::map_accuracy(sim.world(), engine.map(), 2) > 0.9);
  CHECK(sim.collisions() == 0);
}
