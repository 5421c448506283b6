#pragma once
// What watches a sae-sim run from outside the engine: the frame recorder (--save-frames), the
// recorder of trajectories, keyframe truth, collisions and calibration checkpoints, the
// relocalisation test's hold mission and its probe. Tool code: they read the simulator's truth,
// which never reaches the engine.
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "engine/engine.hpp"
#include "fsm/missions/mission.hpp"
#include "hal/stereo_camera.hpp"
#include "platform/sim/sim_backend.hpp"
#include "tools/common/png.hpp"
#include "tools/common/scoring.hpp"

namespace sae::tools::sae_sim {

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
    const algos::MapRelocaliser& relocaliser = engine_.relocaliser();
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

}  // namespace sae::tools::sae_sim
