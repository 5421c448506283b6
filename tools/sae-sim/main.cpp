// sae-sim: runs the engine on the desktop simulator over one world and writes the map picture,
// the ROS map, both trajectories and summary.json.
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "algos/slam/graph_io.hpp"
#include "engine/engine.hpp"
#include "fsm/fe_mission.hpp"
#include "fsm/navigate_mission.hpp"
#include "fsm/route_mission.hpp"
#include "fsm/sae_mission.hpp"
#include "hal/core/input_file.hpp"
#include "platform/replay/recording_hal.hpp"
#include "platform/sim/sim_backend.hpp"
#include "platform/sim/world.hpp"
#include "tools/common/exit_codes.hpp"
#include "tools/common/fault_summary.hpp"
#include "tools/common/map_origin.hpp"
#include "tools/common/outputs.hpp"
#include "tools/common/png.hpp"
#include "tools/common/preflight.hpp"
#include "tools/common/route.hpp"
#include "tools/common/scoring.hpp"
#include "tools/common/settings.hpp"
#include "tools/common/success_rule.hpp"
#include "tools/common/version.hpp"
#include "tools/sae-sim/navigation.hpp"

namespace {

using namespace sae;

const char* kUsage =
    "usage: sae-sim [--world FILE | --generate SEED] [--seed N] [--drift SCALE] [--duration-s S]\n"
    "               [--strategy sae|fe|route|navigate] [--config FILE] [--set KEY=VALUE]... [--out "
    "DIR] "
    "[--quiet]\n"
    "       sae-sim --list-settings\n"
    "  --world FILE     ROS map_server YAML or HouseExpo JSON (default: the generated home, seed "
    "1)\n"
    "  --generate SEED  a procedurally generated home\n"
    "  --seed N         run seed: every random source of the simulation derives from it (default "
    "1)\n"
    "  --drift SCALE    multiplies every odometry and gyro noise (0 = perfect, 1 = default)\n"
    "  --duration-s S   simulated time limit (default 7200)\n"
    "  --out DIR        output folder (default out/sim)\n"
    "  --save-map FILE  write the finished map (grid, keyframes, pose graph, features) to FILE\n"
    "  --load-map FILE  start localised in a saved map and relocalise every keyframe against it\n"
    "  --save-frames DIR  write every stereo pair the engine reads (one per keyframe) as PNG\n"
    "  --textures KIND  wall textures: automatic (rooms of generated homes, else seeded per wall\n"
    "                   segment; default), seeded, rich, medium or bare everywhere\n"
    "  --relocalise-poses N  with --load-map: instead of exploring, set the robot down at N\n"
    "                   poses fixed by the world and count the relocalisations "
    "(relocalisation.png)\n"
    "  --strategy navigate  with --load-map: drive through the world's fixed poses (the\n"
    "                   relocalisation test's) on the saved map, relocalising every keyframe\n"
    "                   (guided by the predicted pose) and correcting the pose, then home\n"
    "                   (summary.json \"navigation\", relocalisation_heatmap.png)\n"
    "  --navigate-poses N  poses of --strategy navigate (default 50)\n"
    "  --record FILE    write every HAL read and each tick's end to a replay log (sae-replay)\n"
    "  --version        the version and the source tree it was built from\n"
    "Exit status: 0 the run ended and its outputs are written (whatever the mission's outcome),\n"
    "2 bad arguments or input (the message names the file and line, offset or key), 3 an output\n"
    "that cannot be written (checked before the run; outputs written before the error stay).\n";

struct Arguments {
  std::string world;
  bool generate = false;
  std::uint64_t generate_seed = 1;
  std::uint64_t seed = 1;
  double drift = 1.0;
  double duration_s = 7200.0;
  std::string strategy = "sae";
  std::string config;
  std::vector<std::string> settings;
  std::string out = "out/sim";
  std::string save_map;
  std::string save_frames;
  sim::TextureAssignment textures = sim::TextureAssignment::automatic;
  std::string load_map;
  std::string record;
  std::uint64_t relocalise_poses = 0;
  std::uint64_t navigate_poses = 50;
  bool quiet = false;
  bool list_settings = false;
};

bool parse_u64(const char* text, std::uint64_t& out) {
  if (!text || !*text || *text == '-') return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtoull(text, &end, 10);
  return *end == '\0' && errno == 0;
}
bool parse_double(const char* text, double& out) {
  if (!text || !*text) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtod(text, &end);
  return *end == '\0' && errno == 0 && std::isfinite(out);
}

Status parse_arguments(int argc, char** argv, Arguments& a) {
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    const auto need = [&](const char* what) -> const char* {
      if (i + 1 >= argc) return nullptr;
      (void)what;
      return argv[++i];
    };
    if (flag == "--world") {
      const char* v = need("FILE");
      if (!v) return Status::error("--world needs a file");
      a.world = v;
    } else if (flag == "--generate") {
      if (!parse_u64(need("SEED"), a.generate_seed))
        return Status::error("--generate needs a non-negative whole number");
      a.generate = true;
    } else if (flag == "--seed") {
      if (!parse_u64(need("N"), a.seed))
        return Status::error("--seed needs a non-negative whole number");
    } else if (flag == "--drift") {
      if (!parse_double(need("SCALE"), a.drift) || a.drift < 0.0 || a.drift > 100.0)
        return Status::error("--drift needs a number in [0, 100]");
    } else if (flag == "--duration-s") {
      if (!parse_double(need("S"), a.duration_s) || a.duration_s <= 0.0 || a.duration_s > 1e6)
        return Status::error("--duration-s needs a number of seconds in (0, 1e6]");
    } else if (flag == "--strategy") {
      const char* v = need("NAME");
      if (!v) return Status::error("--strategy needs a name");
      a.strategy = v;
      if (a.strategy != "route" && a.strategy != "fe" && a.strategy != "sae" &&
          a.strategy != "navigate")
        return Status::error("--strategy '" + a.strategy +
                             "' is unknown (known: sae, fe, route, navigate)");
    } else if (flag == "--save-map") {
      const char* v = need("FILE");
      if (!v) return Status::error("--save-map needs a file");
      a.save_map = v;
    } else if (flag == "--save-frames") {
      const char* v = need("DIR");
      if (!v) return Status::error("--save-frames needs a folder");
      a.save_frames = v;
    } else if (flag == "--textures") {
      const char* v = need("KIND");
      const std::string kind = v ? v : "";
      if (kind == "automatic")
        a.textures = sim::TextureAssignment::automatic;
      else if (kind == "seeded")
        a.textures = sim::TextureAssignment::seeded;
      else if (kind == "rich")
        a.textures = sim::TextureAssignment::all_rich;
      else if (kind == "medium")
        a.textures = sim::TextureAssignment::all_medium;
      else if (kind == "bare")
        a.textures = sim::TextureAssignment::all_bare;
      else
        return Status::error("--textures needs automatic, seeded, rich, medium or bare");
    } else if (flag == "--load-map") {
      const char* v = need("FILE");
      if (!v) return Status::error("--load-map needs a file");
      a.load_map = v;
    } else if (flag == "--relocalise-poses") {
      if (!parse_u64(need("N"), a.relocalise_poses) || a.relocalise_poses < 1 ||
          a.relocalise_poses > 10000)
        return Status::error("--relocalise-poses needs a pose count in [1, 10000]");
    } else if (flag == "--navigate-poses") {
      if (!parse_u64(need("N"), a.navigate_poses) || a.navigate_poses > 1000)
        return Status::error("--navigate-poses needs a pose count in [0, 1000]");
    } else if (flag == "--record") {
      const char* v = need("FILE");
      if (!v) return Status::error("--record needs a file");
      a.record = v;
    } else if (flag == "--config") {
      const char* v = need("FILE");
      if (!v) return Status::error("--config needs a file");
      a.config = v;
    } else if (flag == "--set") {
      const char* v = need("KEY=VALUE");
      if (!v || !std::strchr(v, '=')) return Status::error("--set needs KEY=VALUE");
      a.settings.push_back(v);
    } else if (flag == "--out") {
      const char* v = need("DIR");
      if (!v) return Status::error("--out needs a folder");
      a.out = v;
    } else if (flag == "--quiet") {
      a.quiet = true;
    } else if (flag == "--list-settings") {
      a.list_settings = true;
    } else if (flag == "--help" || flag == "-h") {
      std::fputs(kUsage, stdout);
      std::exit(tools::kExitOk);
    } else if (flag == "--version") {
      tools::print_version("sae-sim");
      std::exit(tools::kExitOk);
    } else {
      return Status::error("unknown argument '" + flag + "'");
    }
  }
  if (a.generate && !a.world.empty())
    return Status::error("give either --world or --generate, not both");
  if (!a.record.empty() && !a.load_map.empty())
    return Status::error(
        "--record cannot record a run with --load-map (the log does not hold the map)");
  if (a.strategy == "navigate" && a.load_map.empty())
    return Status::error("--strategy navigate needs --load-map (the map to navigate on)");
  if (a.strategy == "navigate" && a.relocalise_poses > 0)
    return Status::error("give either --strategy navigate or --relocalise-poses, not both");
  if (a.relocalise_poses > 0 && a.load_map.empty())
    return Status::error("--relocalise-poses needs --load-map (the map to relocalise in)");
  return Status::ok();
}

// The whole process's peak resident memory: the engine and, beside it, the simulator (world,
// renderer, ray caster), OpenCV and the C++ runtime, the tool's trajectories and outputs.
std::uint64_t peak_memory_bytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<std::uint64_t>(usage.ru_maxrss) * 1024u;
}

// Resident memory now (Linux /proc/self/statm), 0 when unknown.
std::uint64_t resident_memory_bytes() {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (!f) return 0;
  unsigned long long size_pages = 0, resident_pages = 0;
  const int n = std::fscanf(f, "%llu %llu", &size_pages, &resident_pages);
  std::fclose(f);
  return n == 2 ? resident_pages * static_cast<std::uint64_t>(sysconf(_SC_PAGESIZE)) : 0;
}

// A camera between the engine and the simulated one that also writes each delivered pair to
// <dir>/left_NNNNNN.png and right_NNNNNN.png (a debugging aid of the tool, outside the engine).
class FrameRecorder final : public hal::StereoCamera {
 public:
  FrameRecorder(hal::StereoCamera& camera, std::string dir)
      : camera_(camera), dir_(std::move(dir)) {}
  hal::StereoCameraInfo info() const override { return camera_.info(); }
  hal::ReadResult read(hal::StereoFrame& frame) override {
    const hal::ReadResult result = camera_.read(frame);
    if (result != hal::ReadResult::new_data || !status) return result;
    char name[64];
    for (int side = 0; side < 2; ++side) {
      const std::vector<std::uint8_t>& grey = side == 0 ? frame.left : frame.right;
      rgb_.resize(grey.size() * 3);
      for (std::size_t i = 0; i < grey.size(); ++i)
        rgb_[3 * i] = rgb_[3 * i + 1] = rgb_[3 * i + 2] = grey[i];
      std::snprintf(name, sizeof name, "/%s_%06u.png", side == 0 ? "left" : "right", frames_);
      status = tools::write_png_rgb(dir_ + name, rgb_.data(), frame.width_px, frame.height_px);
      if (!status) return result;
    }
    ++frames_;
    return result;
  }
  Status status = Status::ok();  // the first write error, reported after the run

 private:
  hal::StereoCamera& camera_;
  std::string dir_;
  std::vector<std::uint8_t> rgb_;
  std::uint32_t frames_ = 0;
};

class Recorder final : public engine::TickObserver {
 public:
  Recorder(const engine::Engine& engine, const sim::SimBackend& sim, double duration_s, bool quiet)
      : engine_(engine), sim_(sim), duration_s_(duration_s), quiet_(quiet) {
    const auto ticks = static_cast<std::size_t>(duration_s * 10.0) + 16;
    stamps.reserve(ticks);
    believed.reserve(ticks);
    truth.reserve(ticks);
    collision_events.reserve(kCollisionEventsKept);
  }
  void after_tick(hal::TimeNs now_ns) override {
    stamps.push_back(now_ns);
    believed.push_back(engine_.pose());
    truth.push_back(sim_.true_pose());
    // Keyframes are taken inside the tick, at this tick's truth pose.
    while (keyframe_truth.size() < engine_.keyframes().size()) {
      keyframe_truth.push_back(sim_.true_start_pose().inverse().compose(sim_.true_pose()));
      keyframe_distance_m.push_back(engine_.distance_m());
    }
    // The calibration estimate against the truth at fixed distances driven (the target is
    // stated at 30 m).
    while (calibration_checkpoint_ < kCalibrationCheckpoints &&
           engine_.distance_m() >= kCalibrationCheckpointM[calibration_checkpoint_]) {
      const algos::OdometryCalibration e = engine_.odometry_calibrator().estimate();
      const double truth_mean = 0.5 * (sim_.left_wheel_scale() + sim_.right_wheel_scale());
      calibration_at_distance.push_back(
          {kCalibrationCheckpointM[calibration_checkpoint_],
           0.5 * (e.left_wheel_scale + e.right_wheel_scale) / truth_mean - 1.0,
           engine_.odometry_calibrator().distance_scale_sigma()});
      ++calibration_checkpoint_;
    }
    const double t = hal::to_seconds(now_ns);
    // Each new contact is kept with where it happened, so that a collision can be found on the
    // map and classified without rerunning.
    if (sim_.collisions() > collisions_seen_) {
      collisions_seen_ = sim_.collisions();
      if (collision_events.size() < kCollisionEventsKept) {
        const Pose2 truth_in_map = sim_.true_start_pose().inverse().compose(sim_.true_pose());
        collision_events.push_back({t, truth_in_map, engine_.pose()});
      }
    }
    if (!quiet_ && t >= next_report_s_) {
      std::fprintf(stderr,
                   "[sae-sim] t=%6.0f s of at most %.0f s  distance=%6.1f m  keyframes=%zu  "
                   "collisions=%" PRIu64 "\n",
                   t, duration_s_, sim_.distance_travelled_m(), engine_.keyframes().size(),
                   sim_.collisions());
      next_report_s_ += 60.0;
    }
  }
  struct CollisionEvent {
    double time_s;
    Pose2 truth;     // map frame
    Pose2 believed;  // what the engine thought at that tick
  };
  static constexpr std::size_t kCollisionEventsKept = 16;
  struct CalibrationCheckpoint {
    double distance_m;
    double wheel_scale_error;
    double wheel_scale_sigma;
  };
  static constexpr std::size_t kCalibrationCheckpoints = 5;
  static constexpr double kCalibrationCheckpointM[kCalibrationCheckpoints] = {10.0, 30.0, 60.0,
                                                                              100.0, 200.0};
  std::vector<CalibrationCheckpoint> calibration_at_distance;
  std::vector<CollisionEvent> collision_events;
  std::vector<hal::TimeNs> stamps;
  std::vector<Pose2> believed;
  std::vector<Pose2> truth;
  std::vector<Pose2> keyframe_truth;  // map frame (the true start pose)
  std::vector<double> keyframe_distance_m;

 private:
  const engine::Engine& engine_;
  const sim::SimBackend& sim_;
  double duration_s_;
  bool quiet_;
  double next_report_s_ = 0.0;
  std::uint64_t collisions_seen_ = 0;
  std::size_t calibration_checkpoint_ = 0;
};

// The relocalisation test's mission: the robot stands where it is put (no plan, zero commands).
class HoldMission final : public fsm::Mission {
 public:
  const char* name() const override { return "hold"; }
  std::size_t bytes_required() const override { return 0; }
  void tick(const fsm::MissionInput&, fsm::MotionPort&) override {}
  fsm::MissionState state() const override { return fsm::MissionState::running; }
  const char* termination() const override { return ""; }
};

// Post-exploration relocalisation (the paper's Fig. 7): sets the robot down at each test pose in
// turn (a kidnapping on the simulator: the engine's odometry does not see it), asks the engine for
// a keyframe there and waits for that keyframe's query against the loaded map to end, then stops
// the engine after the last pose. Only the simulator is moved; the engine relocalises by itself.
class RelocalisationProbe final : public engine::TickObserver {
 public:
  struct Outcome {
    Pose2 truth;  // map frame
    bool queried = false;
    bool relocalised = false;
    bool wrong = false;
    Pose2 estimate;
    std::string note;
  };
  RelocalisationProbe(engine::Engine& engine, sim::SimBackend& sim, Recorder& recorder,
                      const std::vector<Pose2>& poses_world)
      : engine_(engine), sim_(sim), recorder_(recorder), poses_(poses_world) {
    outcomes.resize(poses_.size());
  }
  void after_tick(hal::TimeNs now_ns) override {
    recorder_.after_tick(now_ns);
    if (engine_.state() != engine::EngineState::running) return;  // calibrating first
    const engine::MapRelocaliser& relocaliser = engine_.relocaliser();
    switch (phase_) {
      case Phase::place: {
        if (next_ >= poses_.size()) {
          engine_.stop();
          return;
        }
        const Status s = sim_.teleport(poses_[next_]);
        outcomes[next_].truth = sim_.true_start_pose().inverse().compose(poses_[next_]);
        if (!s) {
          outcomes[next_].note = s.message();
          ++next_;
          return;
        }
        phase_ = Phase::settle;
        ticks_ = 0;
        return;
      }
      case Phase::settle:
        // Fresh depth and camera frames at the new place before the keyframe.
        if (++ticks_ < kSettleTicks) return;
        keyframes_before_ = engine_.keyframes().size();
        queries_before_ = relocaliser.counters().queries;
        events_before_ = relocaliser.events().size();
        engine_.request_keyframe();
        phase_ = Phase::query;
        ticks_ = 0;
        return;
      case Phase::query: {
        ++ticks_;
        Outcome& o = outcomes[next_];
        const bool keyframe_taken = engine_.keyframes().size() > keyframes_before_;
        const bool started = relocaliser.counters().queries > queries_before_;
        if (keyframe_taken && !started && ticks_ > kSettleTicks) {
          o.note = "no query: the keyframe had too few stereo features";
        } else if (started && !relocaliser.busy()) {
          o.queried = true;
          if (relocaliser.events().size() > events_before_) {
            o.relocalised = true;
            o.estimate = relocaliser.events()[relocaliser.events().size() - 1].pose;
            o.wrong = tools::pose_is_wrong(o.estimate, o.truth);
          }
        } else if (ticks_ < kQueryTimeoutTicks) {
          return;
        } else {
          o.note = "query did not end in time";
        }
        ++next_;
        phase_ = Phase::place;
        return;
      }
    }
  }
  std::vector<Outcome> outcomes;

 private:
  enum class Phase { place, settle, query };
  static constexpr int kSettleTicks = 5;
  static constexpr int kQueryTimeoutTicks = 20000;
  engine::Engine& engine_;
  sim::SimBackend& sim_;
  Recorder& recorder_;
  std::vector<Pose2> poses_;
  Phase phase_ = Phase::place;
  std::size_t next_ = 0;
  int ticks_ = 0;
  std::size_t keyframes_before_ = 0, events_before_ = 0;
  std::uint64_t queries_before_ = 0;
};

// Loop-closure quality against ground truth: an accepted closure is false when its relative
// pose is off from the true one by more than 0.3 m or 10 degrees. Recall: of the keyframes that
// truly revisit an earlier, verifiable view (within 0.5 m and 20 degrees, at least the front-end's
// path separation back), the share that closed a loop (closures are spaced by
// keyframes_between_closures, so recall counts attempts, not every keyframe).
void write_visual_summary(tools::JsonWriter& json, const engine::Engine& engine,
                          const std::vector<Pose2>& truth, const std::vector<double>& distance_m) {
  const engine::VisualFrontEnd& visual = engine.visual();
  const engine::VisualCounters& c = visual.counters();
  std::uint64_t false_closures = 0;
  double worst_m = 0.0, worst_rad = 0.0;
  std::vector<char> closed(truth.size(), 0);
  for (const engine::VisualLoopClosure& closure : visual.closures()) {
    if (closure.from >= truth.size() || closure.to >= truth.size()) continue;
    const Pose2 error = truth[closure.from].between(truth[closure.to]).between(closure.measurement);
    const double e_m = std::hypot(error.x, error.y), e_rad = std::fabs(wrap_angle(error.yaw));
    worst_m = std::max(worst_m, e_m);
    worst_rad = std::max(worst_rad, e_rad);
    if (tools::pose_is_wrong(closure.measurement, truth[closure.from].between(truth[closure.to])))
      ++false_closures;
    closed[closure.to] = 1;
  }
  std::vector<char> stored(truth.size(), 0);
  for (std::size_t slot = 0; slot < visual.store().size(); ++slot)
    if (visual.slot_keyframe(slot) < stored.size()) stored[visual.slot_keyframe(slot)] = 1;
  std::uint64_t revisits = 0, revisits_closed = 0;
  const double separation_m = visual.options().min_path_separation_m;
  for (std::size_t k = 0; k < truth.size() && k < distance_m.size(); ++k) {
    if (!stored[k]) continue;
    bool revisit = false;
    for (std::size_t j = 0; j < k && !revisit; ++j) {
      if (!stored[j] || distance_m[k] - distance_m[j] < separation_m) continue;
      const Pose2 d = truth[j].between(truth[k]);
      revisit = std::hypot(d.x, d.y) <= 0.5 && std::fabs(wrap_angle(d.yaw)) <= 20.0 * kPi / 180.0;
    }
    if (!revisit) continue;
    ++revisits;
    revisits_closed += closed[k] ? 1 : 0;
  }
  // Odometry edges (wheel, fused with visual odometry where it verified) against the true
  // relative motion: the bias shows as a mean, the noise as an RMS.
  double yaw_sum = 0.0, yaw_sq = 0.0, along_sum = 0.0, along_sq = 0.0;
  std::uint64_t edges = 0;
  const auto& graph = engine.slam().graph();
  for (std::size_t e = 0; e < graph.edge_count(); ++e) {
    const auto& edge = graph.edge(e);
    if (edge.kind != algos::slam::EdgeKind::odometry) continue;
    const auto from = static_cast<std::size_t>(edge.from), to = static_cast<std::size_t>(edge.to);
    if (from >= truth.size() || to >= truth.size()) continue;
    const Pose2 t = truth[from].between(truth[to]);
    const double yaw_error = wrap_angle(edge.measurement.yaw - t.yaw);
    const double along_error =
        std::hypot(edge.measurement.x, edge.measurement.y) - std::hypot(t.x, t.y);
    yaw_sum += yaw_error;
    yaw_sq += yaw_error * yaw_error;
    along_sum += along_error;
    along_sq += along_error * along_error;
    ++edges;
  }
  const double n_edges = std::max<double>(1.0, static_cast<double>(edges));
  std::vector<double> scores;
  for (std::size_t k = 0; k < engine.keyframes().size(); ++k)
    if (visual.view_score(k) >= 0) scores.push_back(visual.view_score(k));
  std::sort(scores.begin(), scores.end());
  const auto quantile = [&scores](double q) {
    return scores.empty() ? 0.0 : scores[static_cast<std::size_t>(q * (scores.size() - 1))];
  };
  json.value("loop_closures_visual", c.accepted)
      .value("loop_closures_false", false_closures)
      .value("loop_closure_worst_error_m", worst_m)
      .value("loop_closure_worst_error_deg", worst_rad * 180.0 / kPi)
      .value("loop_closure_revisit_keyframes", revisits)
      .value("loop_closure_revisit_keyframes_closed", revisits_closed)
      .value("loop_closure_recall",
             revisits == 0 ? 0.0 : static_cast<double>(revisits_closed) / revisits)
      .begin_object("odometry_edge_error")
      .value("edges", edges)
      .value("yaw_mean_deg", yaw_sum / n_edges * 180.0 / kPi)
      .value("yaw_rms_deg", std::sqrt(yaw_sq / n_edges) * 180.0 / kPi)
      .value("length_mean_m", along_sum / n_edges)
      .value("length_rms_m", std::sqrt(along_sq / n_edges))
      .end_object()
      .begin_object("view_score")
      .value("keyframes_scored", static_cast<std::uint64_t>(scores.size()))
      .value("min", quantile(0.0))
      .value("median", quantile(0.5))
      .value("p90", quantile(0.9))
      .value("max", quantile(1.0))
      .end_object()
      .begin_object("visual")
      .value("frames", c.frames)
      .value("missing_frames", c.missing_frames)
      .value("bad_frames", c.bad_frames)
      .value("stored_keyframes", c.stored)
      .value("store_full", c.store_full)
      .value("culled", c.culled)
      .value("attempts", c.attempts)
      .value("candidates_found", c.candidates_found)
      .value("verifications", c.verifications)
      .value("rejected_geometry", c.rejected_geometry)
      .value("rejected_consistency", c.rejected_consistency)
      .value("rejected_uncertain", c.rejected_uncertain)
      .value("accepted", c.accepted)
      .value("skipped_busy", c.skipped_busy)
      .value("searches_skipped_behind", c.searches_skipped_behind)
      .value("pipeline_slices", c.slices)
      .value("max_latency_ticks", c.max_latency_ticks)
      .end_object();
}

// Relocalisations against a loaded map: a relocalisation is false when the pose it gives is off
// from the truth (both in the map frame anchored at the home start) by more than 0.3 m or 10
// degrees.
void write_relocalisation_summary(tools::JsonWriter& json, const engine::Engine& engine,
                                  const std::vector<Pose2>& truth, bool map_loaded) {
  const engine::MapRelocaliser& r = engine.relocaliser();
  std::uint64_t false_relocalisations = 0;
  double worst_error_m = 0.0, worst_error_rad = 0.0;
  for (const engine::RelocalisationEvent& event : r.events()) {
    if (event.keyframe >= truth.size()) continue;
    const Pose2 error = truth[event.keyframe].between(event.pose);
    worst_error_m = std::max(worst_error_m, std::hypot(error.x, error.y));
    worst_error_rad = std::max(worst_error_rad, std::fabs(wrap_angle(error.yaw)));
    if (tools::pose_is_wrong(event.pose, truth[event.keyframe])) ++false_relocalisations;
  }
  json.value("map_loaded", map_loaded)
      .value("relocalisations", r.counters().relocalised)
      .value("relocalisations_false", false_relocalisations)
      .value("relocalisation_queries", r.counters().queries)
      .value("relocalisation_failures", r.counters().failed)
      .value("relocalisation_rejected_uncertain", r.counters().rejected_uncertain)
      .value("relocalisation_worst_error_m", worst_error_m)
      .value("relocalisation_worst_error_deg", worst_error_rad * 180.0 / kPi);
  // The first false ones, to tell a wrong match (few inliers, large sigma) from a wrong map pose.
  json.begin_array("relocalisation_false_events");
  std::size_t listed = 0;
  for (const engine::RelocalisationEvent& event : r.events()) {
    if (event.keyframe >= truth.size() || listed == 16) continue;
    if (!tools::pose_is_wrong(event.pose, truth[event.keyframe])) continue;
    const Pose2 error = truth[event.keyframe].between(event.pose);
    json.begin_object()
        .value("keyframe", static_cast<std::uint64_t>(event.keyframe))
        .value("saved_keyframe", static_cast<std::uint64_t>(event.saved_keyframe))
        .value("inliers", static_cast<std::uint64_t>(event.inliers))
        .value("sigma_m", event.sigma_m)
        .value("sigma_deg", event.sigma_rad * 180.0 / kPi)
        .value("error_m", std::hypot(error.x, error.y))
        .value("error_deg", wrap_angle(error.yaw) * 180.0 / kPi)
        .end_object();
    ++listed;
  }
  json.end_array();
}

void write_phase(tools::JsonWriter& json, const char* name, const fsm::SaePhaseStatistics& phase) {
  json.begin_object(name)
      .value("keyframes", phase.keyframes)
      .value("loop_closures", phase.loop_closures)
      .value("time_s", phase.time_s)
      .value("ended", phase.ended)
      .end_object();
}

void write_goal_statistics(tools::JsonWriter& json, const fsm::GoalLoopStatistics& st) {
  json.value("goals", st.goals)
      .value("goal_switches", st.goal_switches)
      .value("goals_reached", st.goals_reached)
      .value("goals_failed", st.goals_failed)
      .value("blacklisted", st.blacklisted)
      .value("evaluations", st.evaluations);
}

void write_sae_summary(tools::JsonWriter& json, const fsm::SaeMission& sae) {
  const fsm::SaeStatistics& st = sae.statistics();
  const fsm::AlcStatistics& alc = sae.alc_statistics();
  const fsm::LighthouseRegistry& lighthouses = sae.lighthouses();
  json.value("exploration_time_s", st.exploration_time_with_ggs_s)
      .value("exploration_time_without_ggs_s", st.exploration_time_without_ggs_s);
  write_goal_statistics(json, sae.goal_statistics());
  json.value("ggs_legs", st.ggs_legs)
      .value("ggs_legs_skipped", st.ggs_legs_skipped)
      .value("steps_abandoned", st.steps_abandoned)
      .value("plans_sent", st.plans_sent)
      .value("motion_failures", st.motion_failures)
      .value("planning_failures", st.planning_failures)
      .value("final_state", std::string(sae.state_name(sae.current_state())))
      .value("lighthouse_count", static_cast<std::uint64_t>(lighthouses.size()));
  json.begin_array("lighthouses");
  for (std::size_t i = 0; i < lighthouses.size(); ++i) {
    const fsm::Lighthouse& l = lighthouses[i];
    json.begin_object()
        .value("id", static_cast<std::uint64_t>(l.id))
        .value("x_m", l.position.x)
        .value("y_m", l.position.y)
        .value("keyframes", static_cast<std::uint64_t>(l.keyframe_count))
        .value("revisits", static_cast<std::uint64_t>(l.revisits))
        .value("revisits_with_loop_closure",
               static_cast<std::uint64_t>(l.revisits_with_loop_closure));
    json.begin_array("connections");
    for (const auto& c : lighthouses.connections())
      if (c.from == l.id || c.to == l.id)
        json.value(nullptr, static_cast<std::uint64_t>(c.from == l.id ? c.to : c.from));
    json.end_array().end_object();
  }
  json.end_array();
  json.begin_object("alc")
      .value("timer", alc.timer)
      .value("uncertainty", alc.uncertainty)
      .value("with_loop_closure", alc.with_loop_closure)
      .value("revisits_completed", alc.revisits_completed)
      .value("view_score_triggers", alc.view_score_triggers)
      .value("connect_visits", alc.connect_visits)
      .value("connect_with_loop_closure", alc.connect_with_loop_closure)
      .end_object();
  json.begin_array("transitions");
  for (std::size_t i = 0; i < sae.transition_count(); ++i) {
    const fsm::SaeTransition& t = sae.transition(i);
    char line[256];
    std::snprintf(line, sizeof line, "%.1f s %s -> %s: %s", hal::to_seconds(t.time_ns),
                  sae.state_name(t.from), sae.state_name(t.to), t.reason);
    json.value(nullptr, std::string(line));
  }
  json.end_array();
  json.value("transitions_dropped", sae.transitions_dropped());
  json.begin_object("phases");
  write_phase(json, "discovery", st.discovery);
  write_phase(json, "refinement", st.refinement);
  json.end_object();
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

}  // namespace

int main(int argc, char** argv) {
  Arguments args;
  Status s = parse_arguments(argc, argv, args);
  if (!s) {
    std::fprintf(stderr, "sae-sim: %s\n%s", s.message().c_str(), kUsage);
    return tools::kExitBadInput;
  }
  engine::EngineOptions options;
  fsm::SaeOptions sae_options;
  sim::FaultOptions fault_options;  // sim.faults.* settings (tools/common/fault_summary.hpp)
  s = tools::take_fault_settings(args.settings, fault_options);
  if (!s) return fail(s);
  s = tools::apply_run_settings(args.config, args.settings, options, sae_options);
  if (!s) return fail(s);
  if (args.list_settings) {
    std::fputs(tools::run_setting_keys(options, sae_options).c_str(), stdout);
    std::fputs(sim::fault_setting_keys(fault_options).c_str(), stdout);
    return 0;
  }

  sim::World world;
  std::string world_name;
  if (!args.world.empty()) {
    s = sim::load_world(args.world, world);
    world_name = args.world;
  } else {
    s = sim::generate_home(args.generate_seed, sim::HomeGeneratorOptions{}, world);
    world_name = "generated:" + std::to_string(args.generate_seed);
  }
  if (!s) return fail(s.with_context("world " + (args.world.empty() ? world_name : args.world)));

  sim::SimOptions sim_options;
  sim_options.drift_scale = args.drift;
  sim_options.stereo.renderer.texture_assignment = args.textures;
  sim_options.faults = fault_options;
  sim::SimBackend sim;
  s = sim.init(world, sim_options, args.seed);
  if (!s) return fail(s.with_context("simulator"));

  // The mission: frontier exploration, or a scripted tour of the true world.
  fsm::RouteMission route;
  fsm::FeMission fe;
  fsm::SaeMission sae_mission;
  HoldMission hold;
  fsm::NavigateMission navigate;
  std::vector<Pose2> navigate_goals;
  fsm::Mission* mission = nullptr;
  std::vector<Point2> tour;
  if (args.relocalise_poses > 0) {
    // The robot only stands where it is set down; closures between teleported keyframes would
    // join places the odometry never connected.
    mission = &hold;
    options.visual.loop_closure_enabled = false;
    args.strategy = "relocalise";
  } else if (args.strategy == "navigate") {
    // Localisation against the saved map: guided relocalisation of every keyframe, applied to the
    // pose; the live loop closures are off (a relocalisation is the closure here, and an
    // optimisation of the live graph would undo the correction).
    options.relocalisation.guided_search = true;
    options.relocalisation.correct_pose = true;
    options.visual.loop_closure_enabled = false;
    fsm::NavigateOptions nav;
    nav.explorer = sae_options.explorer;
    nav.explorer.costmap.footprint_radius_m = sim_options.robot.footprint_radius_m;
    algos::OccupancyGrid geometry;
    s = geometry.reserve(options.map);
    if (s) s = navigate.reserve(nav, geometry);
    if (!s) return fail(s.with_context("navigate mission"));
    // The relocalisation test's poses (world frame) in the map frame: the run starts at home.
    const tools::ExplorableArea goal_area =
        tools::explorable_area(sim.world(), tools::CoverageOptions{});
    for (const Pose2& p : tools::fixed_test_poses(sim.world(), goal_area,
                                                  static_cast<std::size_t>(args.navigate_poses),
                                                  sim_options.robot.footprint_radius_m + 0.15))
      navigate_goals.push_back(sim.true_start_pose().inverse().compose(p));
    s = navigate.set_goals(navigate_goals.data(), navigate_goals.size());
    if (!s) return fail(s);
    mission = &navigate;
  } else if (args.strategy == "route") {
    s = route.reserve(fsm::RouteOptions{});
    if (!s) return fail(s);
    tour = tools::scripted_tour(sim.world(), tools::TourOptions{});
    if (tour.size() < 2)
      return fail(Status::error("world " + world_name + ": no route from the start pose"));
    s = route.set_route(tour.data(), tour.size());
    if (!s) return fail(s);
    mission = &route;
  } else {
    sae_options.max_discovery_s = std::min(sae_options.max_discovery_s, args.duration_s);
    s = tools::reserve_exploration_mission(args.strategy, options.map, sae_options,
                                           sim_options.robot.footprint_radius_m, args.duration_s,
                                           sae_mission, fe, mission);
    if (!s) return fail(s);
  }

  hal::Hal devices = sim.hal();
  std::unique_ptr<FrameRecorder> frame_recorder;
  if (!args.save_frames.empty()) {
    s = tools::prepare_output_folder(args.save_frames, "--save-frames");
    if (!s) return fail_output(s);
    frame_recorder = std::make_unique<FrameRecorder>(devices.stereo, args.save_frames);
  }
  const hal::Hal tool_devices = frame_recorder ? hal::Hal{devices.clock, devices.depth, devices.imu,
                                                          devices.drive, *frame_recorder}
                                               : devices;
  // --record: every HAL call goes through the recorder's ring (in the engine's memory budget).
  std::unique_ptr<replay::RecordingHal> recording;
  if (!args.record.empty()) {
    recording = std::make_unique<replay::RecordingHal>(tool_devices);
    s = recording->reserve(replay::RecordingOptions{});
    if (!s) return fail(s.with_context("--record"));
  }
  engine::Engine engine(recording ? recording->hal() : tool_devices, *mission);
  if (recording)
    engine.add_external_reservation("recording ring", recording->ring().capacity_bytes());
  // What the saved map and the engine's configuration make resident (every reservation is
  // touched at start-up; the tick loop allocates nothing): the engine's own memory, apart from
  // the simulator's and the tool's.
  const std::uint64_t resident_before_engine = resident_memory_bytes();
  // The saved map lives as long as the engine (start-up: reserved and read before the run).
  engine::LoadedMap saved_map;
  if (!args.load_map.empty()) {
    // The file is read once; the map reserves what it holds (within the configured capacities)
    // and the file's bytes are freed before the run.
    std::vector<std::uint8_t> bytes;
    s = read_input_file(args.load_map, engine::kMaxSavedMapBytes, bytes);
    if (!s) return fail(s.with_context("--load-map"));
    s = saved_map.reserve(engine::loaded_map_capacities(options, bytes.data(), bytes.size()));
    if (!s) return fail(s.with_context("--load-map"));
    s = engine::load_map_bytes(bytes.data(), bytes.size(), args.load_map, saved_map);
    // A map of another world, build or settings is refused, not relocalised in.
    if (s)
      s = tools::check_saved_map_origin(saved_map.origin(),
                                        tools::saved_map_origin(sim.world(), world_name, options),
                                        args.load_map);
    if (!s) return fail(s.with_context("--load-map"));
    std::vector<std::uint8_t>().swap(bytes);
    engine.set_saved_map(&saved_map);
  }
  s = engine.configure(options);
  const std::uint64_t engine_resident_bytes = resident_memory_bytes() > resident_before_engine
                                                  ? resident_memory_bytes() - resident_before_engine
                                                  : 0;
  if (!s) return fail(s.with_context("engine configuration"));
  if (recording) {
    replay::LogMetadata metadata;
    metadata.build = replay::this_build();
    metadata.config.engine_config = engine::config_text(options);
    metadata.mission.strategy = args.strategy;
    if (args.strategy == "sae") metadata.mission.settings = fsm::sae_setting_text(sae_options);
    metadata.mission.footprint_radius_m = sim_options.robot.footprint_radius_m;
    metadata.mission.time_limit_s = args.duration_s;
    metadata.mission.waypoints = tour;
    metadata.run.seed = args.seed;
    metadata.run.world = world_name;
    metadata.run.backend = "sim";
    metadata.run.drift = args.drift;
    metadata.run.duration_s = args.duration_s;
    s = recording->open(args.record, metadata);
    if (!s) return fail_output(s.with_context("--record"));
  }

  // Every output is checked before the run, so that none is lost to an error found at its end.
  s = tools::prepare_output_folder(args.out, "--out");
  if (s && !args.save_map.empty()) s = tools::check_output_file(args.save_map, "--save-map");
  if (!s) return fail_output(s);

  if (!args.quiet)
    std::fprintf(stderr,
                 "[sae-sim] world %s (%.0f m2 free), seed %" PRIu64 ", drift %.2f, strategy %s\n",
                 world_name.c_str(), sim.world().free_area_m2(), args.seed, args.drift,
                 args.strategy.c_str());
  Recorder recorder(engine, sim, args.duration_s, args.quiet);
  Status recorded;  // a failed recording fails the run after the run's own outputs are written
  engine.start();
  // The true explorable area: scoring after the run, and the relocalisation test's poses.
  const tools::ExplorableArea area = tools::explorable_area(sim.world(), tools::CoverageOptions{});
  std::unique_ptr<RelocalisationProbe> probe;
  std::unique_ptr<tools::NavigationObserver> navigation;
  if (args.relocalise_poses > 0) {
    const std::vector<Pose2> poses =
        tools::fixed_test_poses(sim.world(), area, static_cast<std::size_t>(args.relocalise_poses),
                                sim_options.robot.footprint_radius_m + 0.15);
    probe = std::make_unique<RelocalisationProbe>(engine, sim, recorder, poses);
    // Enough simulated time for every query to see the whole saved map (one window per tick),
    // whatever --duration-s says.
    const double per_pose_s =
        0.1 * (static_cast<double>(
                   saved_map.features().size() /
                       std::max<std::size_t>(options.relocalisation.saved_keyframes_per_tick, 1) +
                   1) +
               40.0);
    engine.run(30.0 + per_pose_s * static_cast<double>(poses.size()), probe.get());
  } else if (args.strategy == "navigate") {
    navigation = std::make_unique<tools::NavigationObserver>(engine, sim, navigate, recorder,
                                                             navigate_goals);
    engine.run(args.duration_s, navigation.get());
  } else if (recording) {
    replay::RecordingObserver recording_observer(*recording, engine, &recorder);
    engine.run(args.duration_s, &recording_observer);
    recorded = recording_observer.status;
    if (recorded) recorded = recording->close();
  } else {
    engine.run(args.duration_s, &recorder);
  }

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
  for (const auto& p : tour) overlay.planned_path.push_back(p);
  if (args.strategy == "fe") {
    const auto& detector = fe.explorer().detector();
    for (std::size_t f = 0; f < detector.frontier_count(); ++f)
      for (std::size_t k = 0; k < detector.frontier(f).cell_count; ++k)
        overlay.frontier_cells.push_back(
            engine.map().center_of(detector.frontier_cell(detector.frontier(f), k)));
    for (const auto& v : fe.explorer().viewpoints().viewpoints())
      if (v.status == algos::ViewpointStatus::valid) overlay.viewpoints.push_back(v.pose);
    overlay.has_goal = fe.has_goal();
    overlay.goal = fe.goal().pose;
    for (const auto& p : engine.active_plan().path) overlay.planned_path.push_back(p);
  }
  if (args.strategy == "sae") {
    const auto& lighthouses = sae_mission.lighthouses();
    for (std::size_t i = 0; i < lighthouses.size(); ++i)
      overlay.lighthouses.push_back(lighthouses[i].position);
    for (const auto& c : lighthouses.connections())
      overlay.lighthouse_connections.push_back({c.from, c.to});
    for (const auto& v : sae_mission.ggs().vertices()) overlay.hull.push_back(v.hull_point);
    for (const auto& p : sae_mission.ggs().route()) overlay.ggs_route.push_back(p);
    const auto& detector = sae_mission.explorer().detector();
    for (std::size_t f = 0; f < detector.frontier_count(); ++f)
      for (std::size_t k = 0; k < detector.frontier(f).cell_count; ++k)
        overlay.frontier_cells.push_back(
            engine.map().center_of(detector.frontier_cell(detector.frontier(f), k)));
    for (const auto& p : engine.active_plan().path) overlay.planned_path.push_back(p);
  }
  if (probe) {
    // The relocalisation picture: the saved map (left) and the truth (right) with every test pose
    // coloured by its outcome. The teleported robot's own trajectory means nothing here.
    tools::MapOverlay poses;
    for (const auto& o : probe->outcomes)
      poses.test_poses.push_back({o.truth, !o.relocalised ? tools::MapOverlay::PoseOutcome::failed
                                           : o.wrong      ? tools::MapOverlay::PoseOutcome::wrong
                                                     : tools::MapOverlay::PoseOutcome::correct});
    s = tools::write_map_png(dir + "relocalisation.png", saved_map.grid(), {}, sim.world(), {},
                             poses);
    if (!s) return fail_output(s);
  }
  if (navigation) {
    std::vector<Pose2> route_map;
    route_map.reserve(recorder.truth.size());
    for (const auto& p : recorder.truth)
      route_map.push_back(sim.true_start_pose().inverse().compose(p));
    s = tools::write_relocalisation_heatmap(dir + "relocalisation_heatmap.png", saved_map.grid(),
                                            route_map, engine.relocaliser(),
                                            recorder.keyframe_truth, recorder.keyframe_distance_m);
    if (!s) return fail_output(s);
  }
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
  if (args.strategy == "fe") {
    const std::string end = fe.exploration_end();
    mission_completed = mission_completed && end.rfind("exploration complete", 0) == 0;
    termination =
        (end.empty() ? std::string("time limit during exploration") : end) + "; " + termination;
  }
  if (args.strategy == "sae") {
    mission_completed = mission_completed && sae_mission.statistics().refinement.ended;
  }
  if (args.strategy == "navigate") {
    mission_completed = mission_completed && navigate.statistics().home_reached;
  }
  const Pose2 home_error = sim.true_start_pose().between(sim.true_pose());
  tools::RunOutcome outcome;
  outcome.mission_completed = mission_completed;
  outcome.return_home_error_m = std::hypot(home_error.x, home_error.y);
  outcome.coverage = coverage;
  outcome.map_accuracy = accuracy;
  const tools::SuccessVerdict verdict = tools::judge_success(outcome, tools::SuccessRule{});
  tools::JsonWriter json;
  json.begin_object()
      .value("world", world_name)
      .value("seed", args.seed)
      .value("strategy", args.strategy)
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
    const double true_mean = 0.5 * (sim.left_wheel_scale() + sim.right_wheel_scale());
    const double estimated_mean = 0.5 * (estimate.left_wheel_scale + estimate.right_wheel_scale);
    json.begin_object("odometry_calibration")
        .value("enabled", engine.options().odometry_calibration.enabled)
        .value("wheel_scale_left", estimate.left_wheel_scale)
        .value("wheel_scale_right", estimate.right_wheel_scale)
        .value("track_width_scale", estimate.track_width_scale)
        .value("gyro_scale", estimate.gyro_scale)
        .value("wheel_scale_sigma", calibrator.distance_scale_sigma())
        .value("wheel_difference_sigma", calibrator.wheel_difference_sigma())
        .value("gyro_scale_sigma", calibrator.gyro_scale_sigma())
        .value("applied_wheel_scale_left", applied.left_wheel_scale)
        .value("applied_wheel_scale_right", applied.right_wheel_scale)
        .value("applied_track_width_scale", applied.track_width_scale)
        .value("applied_gyro_scale", applied.gyro_scale)
        .value("true_wheel_scale_left", sim.left_wheel_scale())
        .value("true_wheel_scale_right", sim.right_wheel_scale())
        .value("true_track_width_scale", sim.track_width_scale())
        .value("true_gyro_scale", sim.gyro_scale())
        .value("wheel_scale_error", estimated_mean / true_mean - 1.0)
        .value("gyro_scale_error", estimate.gyro_scale / sim.gyro_scale() - 1.0)
        .value("matches", calibrator.matches())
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
  if (probe) {
    std::uint64_t correct = 0, wrong = 0, failed = 0, no_query = 0;
    for (const auto& o : probe->outcomes) {
      if (!o.queried) ++no_query;
      if (o.relocalised && !o.wrong) ++correct;
      if (o.relocalised && o.wrong) ++wrong;
      if (!o.relocalised) ++failed;
    }
    json.begin_object("relocalisation_test")
        .value("poses", static_cast<std::uint64_t>(probe->outcomes.size()))
        .value("correct", correct)
        .value("wrong", wrong)
        .value("failed", failed)
        .value("without_query", no_query);
    json.begin_array("outcomes");
    for (const auto& o : probe->outcomes) {
      json.begin_object()
          .value("x_m", o.truth.x)
          .value("y_m", o.truth.y)
          .value("yaw_rad", o.truth.yaw)
          .value("outcome", !o.relocalised ? "failed"
                            : o.wrong      ? "wrong"
                                           : "correct");
      if (o.relocalised)
        json.value("estimate_x_m", o.estimate.x)
            .value("estimate_y_m", o.estimate.y)
            .value("estimate_yaw_rad", o.estimate.yaw);
      if (!o.note.empty()) json.value("note", o.note);
      json.end_object();
    }
    json.end_array().end_object();
  }
  if (args.strategy == "fe") {
    json.value("exploration_time_s", fe.statistics().exploration_time_s);
    write_goal_statistics(json, fe.goal_statistics());
  }
  if (args.strategy == "sae") write_sae_summary(json, sae_mission);
  if (navigation)
    tools::write_navigation_summary(json, engine, saved_map, navigate, *navigation,
                                    recorder.keyframe_truth, recorder.keyframe_distance_m,
                                    outcome.return_home_error_m, sim.collisions(),
                                    1.0 / options.control_rate_hz);
  if (args.strategy == "sae" || args.strategy == "fe") {
    // How much of the explorer's per-search capacities the run used.
    const fsm::FrontierExplorer& explorer =
        args.strategy == "sae" ? sae_mission.explorer() : fe.explorer();
    json.begin_object("planner")
        .value("open_list_peak", static_cast<std::uint64_t>(explorer.planner().peak_open_entries()))
        .value("open_list_capacity",
               static_cast<std::uint64_t>(explorer.planner().open_list_capacity()))
        .end_object();
  }
  tools::write_tick_statistics(json, engine.statistics());
  json.value("tick_overruns", engine.statistics().overruns())
      .value("memory_reserved_bytes", static_cast<std::uint64_t>(engine.budget().total_bytes()))
      .value("memory_budget_bytes", static_cast<std::uint64_t>(engine.budget().budget_bytes()))
      .value("peak_memory_bytes", peak_memory_bytes())
      .value("engine_resident_bytes", engine_resident_bytes)
      .value("output_hash", std::string(hash))
      .end_object();
  s = json.write(dir + "summary.json");
  if (!s) return fail_output(s);
  if (!args.quiet) std::fputs(json.text().c_str(), stdout);
  // The optional outputs last: an error in one of them leaves the run's own outputs written.
  if (!recorded) return fail_output(recorded.with_context("--record"));
  if (frame_recorder && !frame_recorder->status)
    return fail_output(frame_recorder->status.with_context("--save-frames"));
  if (!args.save_map.empty()) {
    engine::SavedMapView view;
    view.grid = &engine.map();
    view.keyframes = &engine.keyframes();
    view.graph = &engine.slam().graph();
    view.features = &engine.visual().store();
    s = engine::save_map(view, args.save_map,
                         tools::saved_map_origin(sim.world(), world_name, options));
    if (!s) return fail_output(s.with_context("--save-map"));
  }
  return tools::kExitOk;
}
