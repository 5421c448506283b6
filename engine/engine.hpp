#pragma once
// The deterministic tick engine. One thread, one tick: read the HAL, update perception (dead
// reckoning, scan, occupancy grid, keyframes), take the world snapshot at its rate, run the mission
// one step, turn the plan into one drive command. Everything is reserved in configure() against the
// declared memory budget; tick() never allocates.
#include <cstddef>
#include <cstdint>
#include <string>

#include "algos/estimation/dead_reckoning.hpp"
#include "algos/estimation/kidnap_detector.hpp"
#include "algos/estimation/odometry_calibrator.hpp"
#include "algos/map_file/loaded_map.hpp"
#include "algos/mapping/keyframe_store.hpp"
#include "algos/mapping/occupancy_grid.hpp"
#include "algos/mapping/scan.hpp"
#include "algos/mapping/scan_agreement.hpp"
#include "algos/motion/motion_planner.hpp"
#include "algos/perception/map_relocaliser.hpp"
#include "algos/perception/visual_frontend.hpp"
#include "algos/slam/slam_backend.hpp"
#include "engine/engine_options.hpp"
#include "engine/engine_types.hpp"
#include "engine/memory_budget.hpp"
#include "engine/output_hash.hpp"
#include "engine/tick_record.hpp"
#include "engine/tick_statistics.hpp"
#include "fsm/missions/mission.hpp"
#include "fsm/planners/world_snapshot.hpp"
#include "hal/hal.hpp"
#include "hal/support/fixed_vector.hpp"

namespace sae::engine {

class Engine : private fsm::MotionPort, private algos::LoopClosureSink {
 public:
  Engine(hal::Hal hal, fsm::Mission& mission);

  // A saved map to localise in (before configure(); nullptr: none). The run starts in its frame
  // (saved maps are anchored at the home start pose, where runs start), the live grid starts as
  // its grid, and every keyframe is relocalised against its keyframes by appearance alone (a
  // window per tick), which is counted. The map must outlive the engine.
  void set_saved_map(const algos::map_file::LoadedMap* map) { saved_map_ = map; }
  // Validates the options, lists every reservation against the budget (refusing a configuration
  // over budget with the full table) and reserves all storage.
  Status configure(const EngineOptions& options);
  // A reservation made outside the engine for it (before configure(); e.g. a recording HAL's
  // ring), listed and checked in the engine's memory budget with the engine's own.
  void add_external_reservation(const char* name, std::size_t bytes) {
    external_reservation_name_ = name;
    external_reservation_bytes_ = bytes;
  }
  const MemoryBudget& budget() const { return budget_; }

  // Commands. start(): calibrate the gyro standing still, then run the mission. pause(): hold
  // still (perception goes on; the active plan is cancelled and the mission replans on resume).
  void start();
  void pause();
  void resume();
  void stop();
  EngineState state() const { return state_; }

  // One tick at the current HAL time.
  void tick();
  // Ticks at the control rate until the mission ends, stop() is called or `max_duration_s` of HAL
  // time has passed. Sleeps to absolute deadlines and skips missed ticks (counted as overruns).
  void run(double max_duration_s, TickObserver* observer = nullptr);

  // Results and state for tools and tests.
  Pose2 pose() const { return pose_map_; }  // map frame
  const algos::OccupancyGrid& map() const { return grid_; }
  const algos::KeyframeStore& keyframes() const { return keyframes_; }
  const fsm::WorldSnapshot& snapshot() const { return snapshot_; }
  const algos::MotionStatus& motion_status() const { return motion_.status(); }
  const algos::Plan& active_plan() const { return motion_.plan(); }
  const algos::ScanGeometry& scan_geometry() const { return scan_geometry_; }
  const fsm::Mission& mission() const { return mission_; }
  const TickStatistics& statistics() const { return statistics_; }
  const EngineCounters& counters() const { return counters_; }
  std::uint64_t output_hash() const { return hash_.value(); }
  // The last tick's end: its number, states, command, output hash and sub-hashes (tick_record.hpp).
  const TickEnd& tick_end() const { return tick_end_; }
  hal::VelocityCommand last_command() const { return last_command_; }
  const algos::slam::SlamBackend& slam() const { return slam_; }
  const algos::VisualFrontEnd& visual() const { return visual_; }
  const algos::MapRelocaliser& relocaliser() const { return relocaliser_; }
  // Relocalisations applied to the live pose (relocalisation.correct_pose) and how far the last
  // one moved it.
  std::uint64_t relocalisation_corrections() const { return relocalisation_corrections_; }
  double last_relocalisation_jump_m() const { return last_relocalisation_jump_m_; }
  // The next depth frame becomes a keyframe whatever the keyframe policy says (a tool that sets
  // the robot down somewhere and asks where it is; with a loaded map the keyframe is relocalised).
  void request_keyframe() { keyframe_requested_ = true; }
  // A verified loop closure between two keyframes (indices into keyframes()): the pose of `to` in
  // the frame of `from`. The visual front-end calls this; tests may inject closures.
  algos::slam::LoopClosureResult add_loop_closure(std::size_t from, std::size_t to,
                                                  const Pose2& measurement,
                                                  const Eigen::Matrix3d& information);
  double distance_m() const { return dead_reckoning_.distance_m(); }
  const algos::DeadReckoning& dead_reckoning() const { return dead_reckoning_; }
  const algos::OdometryCalibrator& odometry_calibrator() const { return calibrator_; }
  const EngineOptions& options() const { return options_; }

 private:
  void send(const algos::Plan& plan) override;
  void cancel() override;
  void set_uncertainty_reference(std::uint32_t keyframe_id) override;
  bool add_visual_loop_closure(std::size_t from, std::size_t to, const Pose2& measurement,
                               const Eigen::Matrix3d& information) override;
  void update_perception(hal::TimeNs now_ns);
  void take_snapshot(hal::TimeNs now_ns, std::uint64_t& work_units);
  Status check_tick_budgets(const EngineOptions& options, std::size_t grid_cells,
                            std::size_t depth_pixels);
  void add_keyframe();
  void apply_relocalisation(const algos::RelocalisationEvent& event);
  // The new depth frame is neither a dropout nor a burst of max-range readings (counted).
  bool depth_frame_usable();
  // The sensor watchdog (EngineOptions::sensor_watchdog_s): starts and ends the hold.
  bool sensors_silent(hal::TimeNs now_ns) const;
  void update_watchdog(hal::TimeNs now_ns);
  // Thread CPU time now, and the time this tick has spent inside HAL reads so far: a stage's own
  // time is the difference of two such marks less the HAL time between them.
  struct Mark {
    double cpu_ms = 0.0;
    double hal_read_ms = 0.0;
  };
  Mark mark() const;
  // Charges the time since `from` (less the HAL reads) to `stage` and returns a new mark.
  Mark charge(TickStage stage, const Mark& from);
  // Runs a HAL read and books its time to the tick's HAL figure.
  template <typename Read>
  auto timed_read(Read&& read) -> decltype(read());
  Status configure_saved_map(const EngineOptions& options, const hal::StereoCameraInfo& camera);
  hal::VelocityCommand clamp(hal::VelocityCommand command) const;
  // The scheduled zero-velocity hold (engine.zero_velocity_period_s): starts and ends it.
  void update_zero_velocity_hold(hal::TimeNs now_ns);
  // One tick of braking toward standstill inside the base's acceleration limits.
  hal::VelocityCommand brake() const;
  // End of every tick: folds the sub-hashes and fills tick_end_ (tick_record.cpp).
  void record_tick_end(hal::TimeNs now_ns, hal::VelocityCommand command);

  hal::Hal hal_;
  fsm::Mission& mission_;
  EngineOptions options_;
  MemoryBudget budget_{0};
  algos::VisualOptions
      visual_options_;  // options.visual, with the live store sized for a saved map
  EngineState state_ = EngineState::unconfigured;
  hal::TimeNs finishing_since_ns_ = 0;
  bool zero_velocity_holding_ = false;
  hal::TimeNs zero_velocity_hold_start_ns_ = 0;
  hal::TimeNs last_bias_update_ns_ = -1;  // -1: not running yet
  std::size_t bias_updates_seen_ = 0;
  bool keyframe_requested_ = false;
  // Faults: the last tick's time, each sensor's last good data, the watchdog's hold.
  double depth_max_range_m_ = 0.0;  // the depth sensor's
  double depth_min_range_m_ = 0.0;
  hal::TimeNs last_tick_ns_ = -1;
  hal::TimeNs last_depth_ns_ = -1;
  hal::TimeNs last_odometry_ns_ = -1;
  hal::TimeNs last_imu_ns_ = -1;
  bool watchdog_holding_ = false;
  hal::TimeNs watchdog_start_ns_ = 0;
  double last_mid_returns_ = 0.0;  // returns of the last used frame well inside the range
  Pose2 last_returns_pose_;        // where that frame was taken
  hal::TimeNs period_ns_ = 0;
  hal::TimeNs max_pair_age_ns_ = 0;  // visual.max_pair_age_frames of the stereo camera's period
  hal::TimeNs snapshot_period_ns_ = 0;
  hal::TimeNs next_snapshot_ns_ = 0;
  bool first_tick_ = true;

  // Device buffers.
  hal::DepthFrame depth_frame_;
  FixedVector<hal::ImuSample> imu_batch_;
  hal::WheelOdometry odometry_;
  hal::BaseLimits limits_;

  // Perception.
  algos::DeadReckoning dead_reckoning_;
  algos::OdometryCalibrator calibrator_;
  algos::KidnapDetector kidnap_detector_;
  algos::ScanGeometry scan_geometry_;
  algos::ScanExtractor scan_extractor_;
  FixedVector<float> ranges_;
  bool have_scan_ = false;
  Pose2 scan_pose_;
  algos::OccupancyGrid grid_;
  algos::KeyframeStore keyframes_;
  algos::KeyframePolicy keyframe_policy_;
  algos::slam::SlamBackend slam_;
  algos::VisualFrontEnd visual_;
  const algos::map_file::LoadedMap* saved_map_ = nullptr;
  algos::MapRelocaliser relocaliser_;
  FixedVector<Pose2> saved_poses_;  // per saved feature slot: its keyframe's map pose
  std::uint64_t relocalisation_corrections_ = 0;
  double last_relocalisation_jump_m_ = 0.0;
  std::uint32_t uncertainty_reference_id_ = 0;
  Pose2 pose_map_;

  fsm::WorldSnapshot snapshot_;
  algos::MotionPlanner motion_;
  hal::VelocityCommand last_command_;

  TickStatistics statistics_;
  TickCost cost_;  // the tick in progress
  EngineCounters counters_;
  OutputHash hash_;

  // Record and replay (tick_record.cpp): sub-hashes and what they last saw.
  const char* external_reservation_name_ = "";
  std::size_t external_reservation_bytes_ = 0;
  TickEnd tick_end_;
  OutputHash perception_hash_, grid_hash_, slam_hash_, mission_hash_, motion_hash_;
  std::uint64_t hashed_depth_frames_ = 0;
  std::uint64_t hashed_snapshot_sequence_ = 0;
  std::uint64_t hashed_plans_sent_ = 0;
};

}  // namespace sae::engine
