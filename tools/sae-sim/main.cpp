// sae-sim: runs the engine on the desktop simulator over one world and writes the map picture,
// the ROS map, both trajectories and summary.json. The command line is arguments.cpp, what
// differs between the strategies strategies.cpp; here the run is set up, run and scored.
#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "algos/map_file/loaded_map.hpp"
#include "algos/map_file/saved_map.hpp"
#include "algos/slam/graph_io.hpp"
#include "engine/engine.hpp"
#include "engine/loaded_map_capacities.hpp"
#include "platform/replay/recording_hal.hpp"
#include "platform/sim/sim_backend.hpp"
#include "platform/sim/world.hpp"
#include "tools/common/command_line.hpp"
#include "tools/common/exit_codes.hpp"
#include "tools/common/fault_summary.hpp"
#include "tools/common/map_origin.hpp"
#include "tools/common/outputs.hpp"
#include "tools/common/preflight.hpp"
#include "tools/common/process_memory.hpp"
#include "tools/common/scoring.hpp"
#include "tools/common/settings.hpp"
#include "tools/common/success_rule.hpp"
#include "tools/sae-sim/arguments.hpp"
#include "tools/sae-sim/run_observers.hpp"
#include "tools/sae-sim/run_summary.hpp"
#include "tools/sae-sim/strategies.hpp"

namespace {

using namespace sae;
using namespace sae::tools::sae_sim;

// An odometry calibration's four scales, each key after `prefix` ("applied_wheel_scale_left").
void write_calibration_scales(tools::JsonWriter& json, const std::string& prefix,
                              const algos::OdometryCalibration& scales) {
  json.value((prefix + "wheel_scale_left").c_str(), scales.left_wheel_scale)
      .value((prefix + "wheel_scale_right").c_str(), scales.right_wheel_scale)
      .value((prefix + "track_width_scale").c_str(), scales.track_width_scale)
      .value((prefix + "gyro_scale").c_str(), scales.gyro_scale);
}

int fail(const Status& s) {
  std::fprintf(stderr, "sae-sim: %s\n", s.message().c_str());
  return tools::kExitBadInput;
}
// An output that cannot be written.
int fail_output(const Status& s) {
  fail(s);
  return tools::kExitRunError;
}

// Everything a run holds, alive from its set-up to its last output.
struct Run {
  engine::EngineOptions options;
  fsm::MissionOptions mission_options;
  sim::World world;
  std::string world_name;
  sim::SimOptions sim_options;
  sim::SimBackend sim;
  std::unique_ptr<Strategy> strategy;
  std::unique_ptr<FrameRecorder> frame_recorder;
  // --record: every HAL call goes through the recorder's ring (in the engine's memory budget).
  std::unique_ptr<replay::RecordingHal> recording;
  // The saved map lives as long as the engine (start-up: reserved and read before the run).
  algos::map_file::LoadedMap saved_map;
  std::unique_ptr<engine::Engine> engine;
  std::uint64_t engine_resident_bytes = 0;
};

// Reads --load-map into run.saved_map and hands it to the engine; a map of another world, build
// or settings is refused, not relocalised in.
Status load_saved_map(const Arguments& args, Run& run) {
  // The map reserves what the file holds (within the configured capacities) and is read from the
  // file a piece at a time: no copy of the file sits beside it (issue 13's --load-map peak).
  algos::map_file::LoadedMapCapacities capacities;
  Status s = algos::map_file::fitted_capacities(engine::loaded_map_capacities(run.options),
                                                args.load_map, capacities);
  if (!s) return s;
  s = run.saved_map.reserve(capacities);
  if (!s) return s;
  s = algos::map_file::load_map(args.load_map, run.saved_map);
  if (s)
    s = tools::check_saved_map_origin(
        run.saved_map.origin(),
        tools::saved_map_origin(run.sim.world(), run.world_name, run.options), args.load_map);
  if (!s) return s;
  run.engine->set_saved_map(&run.saved_map);
  return Status::ok();
}

// The set-up after the settings: world, simulator, the strategy's mission, the devices, the
// engine with its saved map and configuration, the replay log, and every output checked before
// the run (so that none is lost to an error found at its end). kExitOk or the error's status.
int set_up_run(const Arguments& args, sim::FaultOptions fault_options, Run& run) {
  Status s;
  if (!args.world.empty()) {
    s = sim::load_world(args.world, run.world);
    run.world_name = args.world;
  } else {
    s = sim::generate_home(args.generate_seed, sim::HomeGeneratorOptions{}, run.world);
    run.world_name = "generated:" + std::to_string(args.generate_seed);
  }
  if (!s) return fail(s.with_context("world " + run.world_name));

  run.sim_options.drift_scale = args.drift;
  run.sim_options.stereo.renderer.texture_assignment = args.textures;
  run.sim_options.faults = fault_options;
  s = run.sim.init(run.world, run.sim_options, args.seed);
  if (!s) return fail(s.with_context("simulator"));

  run.strategy = make_strategy(args);
  StrategySetup setup{run.options,        run.mission_options, run.sim,
                      run.sim_options,    run.world_name,      args.duration_s,
                      args.navigate_poses};
  s = run.strategy->set_up(setup);
  if (!s) return fail(s);

  hal::Hal devices = run.sim.hal();
  if (!args.save_frames.empty()) {
    s = tools::prepare_output_folder(args.save_frames, "--save-frames");
    if (!s) return fail_output(s);
    run.frame_recorder = std::make_unique<FrameRecorder>(devices.stereo, args.save_frames);
  }
  const hal::Hal tool_devices =
      run.frame_recorder
          ? hal::Hal{devices.clock, devices.depth, devices.imu, devices.drive, *run.frame_recorder}
          : devices;
  if (!args.record.empty()) {
    run.recording = std::make_unique<replay::RecordingHal>(tool_devices);
    s = run.recording->reserve(replay::RecordingOptions{});
    if (!s) return fail(s.with_context("--record"));
  }
  run.engine = std::make_unique<engine::Engine>(run.recording ? run.recording->hal() : tool_devices,
                                                run.strategy->mission());
  engine::Engine& engine = *run.engine;
  if (run.recording)
    engine.add_external_reservation("recording ring", run.recording->ring().capacity_bytes());
  // What the saved map and the engine's configuration make resident (every reservation is
  // touched at start-up; the tick loop allocates nothing): the engine's own memory, apart from
  // the simulator's and the tool's.
  const std::uint64_t resident_before_engine = tools::resident_memory_bytes();
  if (!args.load_map.empty()) {
    s = load_saved_map(args, run);
    if (!s) return fail(s.with_context("--load-map"));
  }
  s = engine.configure(run.options);
  run.engine_resident_bytes = tools::resident_memory_bytes() > resident_before_engine
                                  ? tools::resident_memory_bytes() - resident_before_engine
                                  : 0;
  if (!s) return fail(s.with_context("engine configuration"));
  if (run.recording) {
    replay::LogMetadata metadata;
    metadata.build = replay::this_build();
    metadata.config.engine_config = engine::config_text(run.options);
    metadata.mission.strategy = run.strategy->name();
    metadata.mission.settings = run.strategy->mission_settings();
    metadata.mission.footprint_radius_m = run.sim_options.robot.footprint_radius_m;
    metadata.mission.time_limit_s = args.duration_s;
    metadata.mission.waypoints = run.strategy->waypoints();
    metadata.run.seed = args.seed;
    metadata.run.world = run.world_name;
    metadata.run.backend = "sim";
    metadata.run.drift = args.drift;
    metadata.run.duration_s = args.duration_s;
    s = run.recording->open(args.record, metadata);
    if (!s) return fail_output(s.with_context("--record"));
  }

  s = tools::prepare_output_folder(args.out, "--out");
  if (s && !args.save_map.empty()) s = tools::check_output_file(args.save_map, "--save-map");
  if (!s) return fail_output(s);
  return tools::kExitOk;
}

// The run, its scoring against the truth and every output. kExitOk or the error's status.
int run_and_write(const Arguments& args, Run& run) {
  engine::Engine& engine = *run.engine;
  sim::SimBackend& sim = run.sim;
  const engine::EngineOptions& options = run.options;
  const algos::map_file::LoadedMap& saved_map = run.saved_map;
  const std::string& world_name = run.world_name;
  Strategy& strategy = *run.strategy;
  Status s;
  if (!args.quiet)
    std::fprintf(
        stderr, "[sae-sim] world %s (%.0f m2 free), seed %" PRIu64 ", drift %.2f, strategy %s\n",
        world_name.c_str(), sim.world().free_area_m2(), args.seed, args.drift, strategy.name());
  Recorder recorder(engine, sim, args.duration_s, args.quiet);
  engine.start();
  // The true explorable area: scoring after the run, and the relocalisation test's poses.
  const tools::ExplorableArea area = tools::explorable_area(sim.world(), tools::CoverageOptions{});
  RunContext context{engine,
                     sim,
                     run.sim_options,
                     options,
                     recorder,
                     area,
                     saved_map,
                     args.duration_s,
                     run.recording.get()};
  // A failed recording fails the run after the run's own outputs are written.
  const Status recorded = strategy.run(context);

  const double coverage = tools::coverage(sim.world(), area, engine.map());
  const double accuracy = tools::map_accuracy(sim.world(), engine.map(), 2);
  // ATE of the final estimate (the keyframe poses after every correction) against the truth;
  // the online error is what the robot believed while it drove.
  std::vector<Pose2> keyframe_estimate;
  for (std::size_t i = 0; i < engine.keyframes().size(); ++i)
    keyframe_estimate.push_back(engine.keyframes()[i].pose);
  const double ate = tools::ate_rmse_m(keyframe_estimate, recorder.keyframe_truth, Pose2{});
  // The best-fit similarity from the final keyframe positions to the true ones: what the map and
  // the trajectory are worth up to a uniform scale (a wheel-scale bias), a rotation and an offset.
  // Reported beside the raw figures; success reads the raw ones.
  std::vector<Point2> keyframe_positions, keyframe_true_positions;
  std::vector<hal::TimeNs> keyframe_stamps;
  const std::size_t scored_keyframes =
      std::min(keyframe_estimate.size(), recorder.keyframe_truth.size());
  for (std::size_t i = 0; i < scored_keyframes; ++i) {
    keyframe_positions.push_back(keyframe_estimate[i].position());
    keyframe_true_positions.push_back(recorder.keyframe_truth[i].position());
    keyframe_stamps.push_back(engine.keyframes()[i].stamp_ns);
  }
  const tools::Similarity2 alignment =
      tools::fit_similarity(keyframe_positions, keyframe_true_positions);
  const double ate_aligned =
      tools::rms_error_m(keyframe_positions, keyframe_true_positions, alignment);
  const double accuracy_aligned =
      tools::map_accuracy_aligned(sim.world(), engine.map(), 2, alignment);
  const double online_error =
      tools::ate_rmse_m(recorder.believed, recorder.truth, sim.true_start_pose());

  const std::string dir = args.out + "/";
  tools::MapOverlay overlay;
  overlay.false_occupied = tools::false_occupied_cells(sim.world(), engine.map(), 2);
  for (std::size_t i = 0; i < engine.keyframes().size(); ++i)
    overlay.keyframes.push_back(engine.keyframes()[i].pose.position());
  for (const auto& p : strategy.waypoints()) overlay.planned_path.push_back(p);
  strategy.add_to_overlay(engine, overlay);
  const Pose2 home_error = sim.true_start_pose().between(sim.true_pose());
  const RunResult result{engine,
                         sim,
                         recorder,
                         saved_map,
                         std::hypot(home_error.x, home_error.y),
                         1.0 / options.control_rate_hz};
  s = strategy.write_pictures(dir, result);
  if (!s) return fail_output(s);
  for (const Status& w :
       {tools::write_map_png(dir + "map.png", engine.map(), recorder.believed, sim.world(),
                             recorder.truth, overlay),
        tools::write_ros_map(engine.map(), dir + "map.pgm", dir + "map.yaml"),
        tools::write_tum(dir + "trajectory.tum", recorder.stamps, recorder.believed)}) {
    if (!w) return fail_output(w);
  }
  // The true trajectory in the map frame (the true start pose), so both files compare directly.
  std::vector<Pose2> truth_map;
  truth_map.reserve(recorder.truth.size());
  for (const auto& p : recorder.truth)
    truth_map.push_back(sim.true_start_pose().inverse().compose(p));
  s = tools::write_tum(dir + "trajectory_gt.tum", recorder.stamps, truth_map);
  if (!s) return fail_output(s);
  // The final, optimised keyframe poses and the true poses at the same keyframes (map frame, the
  // keyframes' own stamps): `evo_ape tum keyframes_gt.tum keyframes_optimised.tum` gives
  // ate_rmse_m, with `--align --correct_scale` ate_rmse_aligned_m.
  s = tools::write_tum(dir + "keyframes_optimised.tum", keyframe_stamps,
                       std::vector<Pose2>(keyframe_estimate.begin(),
                                          keyframe_estimate.begin() +
                                              static_cast<std::ptrdiff_t>(scored_keyframes)));
  if (s) s = tools::write_tum(dir + "keyframes_gt.tum", keyframe_stamps, recorder.keyframe_truth);
  // The back-end's pose graph as it ended (g2o), so sae-pgo can check the engine's optimum
  // against the rotation-first start's.
  if (s) s = algos::slam::write_g2o(dir + "pose_graph.g2o", engine.slam().graph());
  if (!s) return fail_output(s);
  char hash[32];
  std::snprintf(hash, sizeof hash, "%016" PRIx64, engine.output_hash());
  bool mission_completed = engine.mission().state() == fsm::MissionState::succeeded;
  std::string termination =
      engine.mission().termination()[0] ? engine.mission().termination() : "time limit";
  strategy.judge_end(mission_completed, termination);
  tools::RunOutcome outcome;
  outcome.mission_completed = mission_completed;
  outcome.return_home_error_m = result.return_home_error_m;
  outcome.coverage = coverage;
  outcome.map_accuracy = accuracy;
  const tools::SuccessVerdict verdict = tools::judge_success(outcome, tools::SuccessRule{});
  tools::JsonWriter json;
  json.begin_object()
      .value("world", world_name)
      .value("seed", args.seed)
      .value("strategy", std::string(strategy.name()))
      .value("drift", args.drift)
      .value("success", verdict.success)
      .value("failure_reason", verdict.failure_reason)
      .value("mission_completed", mission_completed)
      .value("termination", termination)
      .value("world_start_x_m", sim.true_start_pose().x)
      .value("world_start_y_m", sim.true_start_pose().y)
      .value("world_start_yaw_rad", sim.true_start_pose().yaw)
      .value("sim_time_s", hal::to_seconds(sim.now_ns()))
      .value("ticks", static_cast<std::uint64_t>(engine.statistics().ticks()))
      .value("distance_m", sim.distance_travelled_m())
      .value("explorable_area_m2", area.area_m2)
      .value("coverage", coverage)
      .value("map_accuracy", accuracy)
      .value("map_accuracy_aligned", accuracy_aligned)
      .value("ate_rmse_m", ate)
      .value("ate_rmse_aligned_m", ate_aligned)
      .value("alignment_scale", alignment.scale)
      .value("alignment_yaw_rad", alignment.yaw)
      .value("online_pose_rmse_m", online_error)
      .value("collisions", sim.collisions());
  json.begin_array("collision_events");
  for (const auto& c : recorder.collision_events)
    json.begin_object()
        .value("time_s", c.time_s)
        .value("x_m", c.truth.x)
        .value("y_m", c.truth.y)
        .value("yaw_rad", c.truth.yaw)
        .value("believed_x_m", c.believed.x)
        .value("believed_y_m", c.believed.y)
        .end_object();
  json.end_array()
      .value("path_length_m", sim.distance_travelled_m())
      .value("return_home_error_m", outcome.return_home_error_m)
      .value("return_home_yaw_error_rad", std::fabs(home_error.yaw))
      .value("keyframes", static_cast<std::uint64_t>(engine.keyframes().size()))
      .value("loop_closures", engine.slam().loop_closures())
      .value("scan_constraints", engine.slam().scan_constraints())
      .value("map_rebuilds", engine.slam().rebuilds())
      .value("gyro_bias_updates",
             static_cast<std::uint64_t>(engine.dead_reckoning().bias_updates()))
      .value("zero_velocity_holds", engine.counters().zero_velocity_holds)
      .value("zero_velocity_holds_timed_out", engine.counters().zero_velocity_holds_timed_out)
      .value("keyframes_refused_capacity", engine.counters().keyframes_refused_capacity);
  // The engine's odometry calibration next to the simulator's true values (read from the sim
  // backend here, never by the engine). Scales are encoder (gyro) units per true unit.
  {
    const algos::OdometryCalibrator& calibrator = engine.odometry_calibrator();
    const algos::OdometryCalibration estimate = calibrator.estimate();
    const algos::OdometryCalibration& applied = calibrator.calibration();
    algos::OdometryCalibration truth;
    truth.left_wheel_scale = sim.left_wheel_scale();
    truth.right_wheel_scale = sim.right_wheel_scale();
    truth.track_width_scale = sim.track_width_scale();
    truth.gyro_scale = sim.gyro_scale();
    const double true_mean = 0.5 * (truth.left_wheel_scale + truth.right_wheel_scale);
    const double estimated_mean = 0.5 * (estimate.left_wheel_scale + estimate.right_wheel_scale);
    json.begin_object("odometry_calibration")
        .value("enabled", engine.options().odometry_calibration.enabled);
    write_calibration_scales(json, "", estimate);
    json.value("wheel_scale_sigma", calibrator.distance_scale_sigma())
        .value("wheel_difference_sigma", calibrator.wheel_difference_sigma())
        .value("gyro_scale_sigma", calibrator.gyro_scale_sigma());
    write_calibration_scales(json, "applied_", applied);
    write_calibration_scales(json, "true_", truth);
    json.value("wheel_scale_error", estimated_mean / true_mean - 1.0)
        .value("gyro_scale_error", estimate.gyro_scale / truth.gyro_scale - 1.0)
        .value("matches", calibrator.matches())
        .value("constraints_offered", calibrator.constraints())
        .value("matches_rejected", calibrator.matches_rejected())
        .value("updates", calibrator.distance_updates())
        .value("gyro_updates", calibrator.gyro_updates())
        .value("wheel_updates", calibrator.wheel_updates())
        .value("outliers", calibrator.outliers())
        .value("degenerate_directions", calibrator.degenerate_directions())
        .value("keyframes_skipped", calibrator.keyframes_skipped())
        .value("distance_m_at_first_converged", calibrator.distance_m_at_first_converged());
    json.begin_array("at_distance");
    for (const auto& c : recorder.calibration_at_distance)
      json.begin_object()
          .value("distance_m", c.distance_m)
          .value("wheel_scale_error", c.wheel_scale_error)
          .value("wheel_scale_sigma", c.wheel_scale_sigma)
          .end_object();
    json.end_array().end_object();
  }
  // The back-end's capacities and how much of them the run used.
  json.begin_object("slam")
      .value("graph_nodes", static_cast<std::uint64_t>(engine.slam().graph().node_count()))
      .value("graph_edges", static_cast<std::uint64_t>(engine.slam().graph().edge_count()))
      .value("factor_blocks", static_cast<std::uint64_t>(engine.slam().factor_blocks()))
      .value("factor_block_capacity",
             static_cast<std::uint64_t>(engine.slam().factor_block_capacity()))
      .value("refused_edges", engine.slam().refused_edges())
      .value("failed_optimisations", engine.slam().failed_optimisations())
      .value("restarts_tried", engine.slam().restarts_tried())
      .value("restarts_kept", engine.slam().restarts_kept())
      .end_object();
  write_visual_summary(json, engine, recorder.keyframe_truth, recorder.keyframe_distance_m);
  tools::write_fault_summary(json, sim, engine);
  write_relocalisation_summary(json, engine, recorder.keyframe_truth, !args.load_map.empty());
  strategy.write_summary(json, result);
  tools::write_tick_statistics(json, engine.statistics());
  json.value("tick_overruns", engine.statistics().overruns())
      .value("memory_reserved_bytes", static_cast<std::uint64_t>(engine.budget().total_bytes()))
      .value("memory_budget_bytes", static_cast<std::uint64_t>(engine.budget().budget_bytes()))
      // The whole process's: the engine and, beside it, the simulator (world, renderer, ray
      // caster), OpenCV and the C++ runtime, the tool's trajectories and outputs.
      .value("peak_memory_bytes", tools::peak_memory_bytes())
      .value("engine_resident_bytes", run.engine_resident_bytes)
      .value("output_hash", std::string(hash))
      .end_object();
  s = json.write(dir + "summary.json");
  if (!s) return fail_output(s);
  if (!args.quiet) std::fputs(json.text().c_str(), stdout);
  // The optional outputs last: an error in one of them leaves the run's own outputs written.
  if (!recorded) return fail_output(recorded.with_context("--record"));
  if (run.frame_recorder && !run.frame_recorder->status)
    return fail_output(run.frame_recorder->status.with_context("--save-frames"));
  if (!args.save_map.empty()) {
    algos::map_file::SavedMapView view;
    view.grid = &engine.map();
    view.keyframes = &engine.keyframes();
    view.graph = &engine.slam().graph();
    view.features = &engine.visual().store();
    s = algos::map_file::save_map(view, args.save_map,
                                  tools::saved_map_origin(sim.world(), world_name, options));
    if (!s) return fail_output(s.with_context("--save-map"));
  }
  return tools::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  Arguments args;
  Status s = parse_arguments(argc, argv, args);
  if (!s) return tools::refuse_command_line("sae-sim", s, kUsage);
  Run run;
  sim::FaultOptions fault_options;  // the simulator's sim.faults.* keys, beside the run's
  tools::ToolSettings faults;
  faults.declare = [&fault_options](SettingsScope root) {
    fault_options.declare_settings(root.scope("sim").scope("faults"));
  };
  faults.validate = [&fault_options] { return fault_options.validate(); };
  if (const std::optional<int> exit_status =
          tools::settle_run_settings("sae-sim", args.config, args.settings, args.list_settings,
                                     run.options, run.mission_options, faults))
    return *exit_status;
  const int set_up = set_up_run(args, fault_options, run);
  if (set_up != tools::kExitOk) return set_up;
  return run_and_write(args, run);
}
