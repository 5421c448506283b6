// sae-run --record without the hardware: the simulator drives the QCS605 backend's fake devices,
// the run is recorded through the recording HAL exactly as sae-run does (its ring size and
// metadata come from the same functions), and sae-replay replays the log on the desk to the same
// output hash, tick by tick.
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <sstream>

#include "engine/engine.hpp"
#include "fsm/missions/fe_mission.hpp"
#include "fsm/missions/sae_mission.hpp"
#include "platform/qcs605/backend.hpp"
#include "platform/replay/log_reader.hpp"
#include "platform/replay/recording_hal.hpp"
#include "platform/sim/sim_backend.hpp"
#include "platform/sim/world.hpp"
#include "tests/qcs605/simulated_board.hpp"
#include "tests/support.hpp"
#include "tools/common/settings.hpp"
#include "tools/sae-run/device_log.hpp"

using namespace sae;

TEST_CASE("a run on the QCS605 backend recorded as sae-run --record replays bit for bit") {
  sim::World world;
  REQUIRE(sim::generate_home(1, sim::HomeGeneratorOptions{}, world));
  sim::SimBackend sim;
  REQUIRE(sim.init(world, sim::SimOptions{}, 4));
  test::SimulatedBoard simulated(sim);
  qcs605::Qcs605Backend backend(simulated.kernel);
  const Status opened = backend.open(simulated.board);
  INFO(opened.message());
  REQUIRE(opened);

  // As sae-run sets up an SAE run.
  const double duration_s = 45.0;
  engine::EngineOptions options;
  const fsm::MissionOptions mission_options;
  fsm::SaeMission sae_mission;
  fsm::FeMission fe_mission;
  fsm::Mission* mission = nullptr;
  REQUIRE(tools::reserve_exploration_mission("sae", options.map, mission_options,
                                             simulated.board.base.limits.footprint_radius_m,
                                             duration_s, sae_mission, fe_mission, mission));
  replay::RecordingHal recording(backend.hal());
  REQUIRE(recording.reserve(tools::device_recording_options(simulated.board)));
  engine::Engine engine(recording.hal(), *mission);
  engine.add_external_reservation("recording ring", recording.ring().capacity_bytes());
  REQUIRE(engine.configure(options));
  const std::string dir = test::temporary_dir("qcs605-recording");
  const std::string path = dir + "/device.log";
  REQUIRE(recording.open(path, tools::device_log_metadata(options, "sae", mission_options,
                                                          simulated.board, duration_s)));
  engine.start();
  replay::RecordingObserver observer(recording, engine, nullptr);
  engine.run(duration_s, &observer);
  REQUIRE(observer.status);
  REQUIRE(recording.close());
  backend.close();
  CHECK(recording.ring().dropped_records() == 0);
  // The run read every kind of device: depth, IMU, odometry, and stereo pairs for keyframes.
  CHECK(engine.counters().depth_frames > 100);
  CHECK(engine.counters().imu_samples > 1000);
  CHECK(backend.stereo_counters().pairs > 0);
  CHECK(sim.distance_travelled_m() > 0.5);

  // The log says where it comes from: the QCS605 backend and the board, every key.
  std::ifstream in(path, std::ios::binary);
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                  std::istreambuf_iterator<char>());
  replay::LogReader log;
  const Status read = log.open(std::move(bytes), path);
  INFO(read.message());
  REQUIRE(read);
  CHECK(log.metadata().run.backend == "qcs605");
  CHECK_THAT(log.metadata().run.board, Catch::Contains("board.name = simulated\n") &&
                                           Catch::Contains("depth.device = /sim/depth\n"));
  CHECK(log.metadata().mission.strategy == "sae");
  CHECK(log.metadata().devices.depth.intrinsics.width_px ==
        simulated.board.depth.info.intrinsics.width_px);
  CHECK(log.complete_ticks() == engine.tick_end().tick);

  // Replayed on the desk by the tool, without the devices: the same hash at the same tick.
  const std::string output = dir + "/replay.txt";
  const int status = std::system(
      (test::tools_dir() + "/sae-replay " + path + " --quiet > " + output + " 2>&1").c_str());
  std::ifstream replayed(output);
  std::stringstream text;
  text << replayed.rdbuf();
  char expected[96];
  std::snprintf(expected, sizeof expected, "OK %" PRIu64 " ticks, output_hash %016" PRIx64 "\n",
                engine.tick_end().tick, engine.tick_end().output_hash);
  CHECK(text.str() == expected);
  CHECK(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
}
