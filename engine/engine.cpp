// The tick loop: read the HAL, perceive, keyframes, snapshot, mission, motion, one command, in
// that order, with the start-up that reserves every stage. Over 600 lines on purpose: it is the
// one place the data flow is written down in order; each stage's work is in its own class
// (visual_frontend, slam_backend, map_relocaliser, algos/*) and only called from here.
#include "engine/engine.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>

#include "engine/host_timer.hpp"
#include "hal/support/enum_name.hpp"

namespace sae::engine {

const char* to_string(EngineState state) {
  return enum_name(state, {"unconfigured", "ready", "calibrating", "running", "paused", "stopped",
                           "finishing", "finished"});
}

Engine::Engine(hal::Hal hal, fsm::Mission& mission) : hal_(hal), mission_(mission) {}

Status Engine::configure(const EngineOptions& options) {
  Status s = options.validate();
  if (!s) return s;
  options_ = options;
  const hal::DepthSensorInfo depth_info = hal_.depth.info();
  depth_max_range_m_ = depth_info.max_range_m;
  depth_min_range_m_ = depth_info.min_range_m;
  s = scan_geometry_.configure(depth_info, options.scan);
  if (!s) return s.with_context("depth sensor");
  limits_ = hal_.drive.limits();
  if (!(limits_.max_linear_m_s > 0.0) || !(limits_.max_angular_rad_s > 0.0) ||
      !(limits_.footprint_radius_m > 0.0) || !(limits_.wheel_base_m > 0.0))
    return Status::error("base drive: limits must be positive (max speeds, footprint, wheel base)");

  algos::DeadReckoningOptions dead_reckoning = options.dead_reckoning;
  dead_reckoning.wheel_base_m = limits_.wheel_base_m;
  if (!(dead_reckoning.gyro_full_scale_rad_s > 0.0))
    dead_reckoning.gyro_full_scale_rad_s = std::max(0.0, hal_.imu.info().gyro_full_scale_rad_s);
  s = dead_reckoning_.configure(dead_reckoning);
  if (!s) return s;
  s = kidnap_detector_.configure(options.kidnap);
  if (!s) return s;
  s = keyframe_policy_.configure(options.keyframe_policy);
  if (!s) return s;

  algos::MotionOptions motion_options = options.motion;
  motion_options.control_period_s = 1.0 / options.control_rate_hz;
  motion_options.max_linear_m_s = std::min(motion_options.max_linear_m_s, options.max_linear_m_s);
  motion_options.max_angular_rad_s =
      std::min(motion_options.max_angular_rad_s, options.max_angular_rad_s);
  motion_options.footprint_radius_m = limits_.footprint_radius_m;
  motion_options.max_scan_beams = std::max<std::size_t>(scan_geometry_.beam_count(), 1);

  // The memory budget: every reservation, listed before anything is allocated.
  const std::size_t beams = scan_geometry_.beam_count();
  const std::size_t grid_bytes = algos::OccupancyGrid::bytes_required(options.map);
  const std::size_t grid_cells = grid_bytes / sizeof(float);
  const std::size_t depth_pixels = static_cast<std::size_t>(depth_info.intrinsics.width_px) *
                                   static_cast<std::size_t>(depth_info.intrinsics.height_px);
  const hal::StereoCameraInfo camera = hal_.stereo.info();
  // With a saved map the live feature store keeps the slots the budget leaves after the map (at
  // most visual.store_capacity_keyframes, at least visual.min_store_capacity_keyframes; below
  // that the configuration is refused as over budget): the saved map already holds the home's
  // views, which the relocaliser matches, so a live store as large as an exploring run's is not
  // needed. Reached, it is store_full as in any run.
  visual_options_ = options.visual;
  const auto build_budget = [&] {
    budget_ = MemoryBudget(options.memory_budget_bytes);
    budget_.add("occupancy grid", grid_bytes);
    budget_.add("world snapshot",
                fsm::WorldSnapshot::bytes_required(grid_cells, options.keyframes.capacity));
    budget_.add("keyframes with scans",
                algos::KeyframeStore::bytes_required(options.keyframes, beams));
    budget_.add("depth frame", depth_pixels * sizeof(float));
    budget_.add("scan", 2 * beams * sizeof(float) + beams * 2 * sizeof(double));
    budget_.add("odometry calibration",
                algos::OdometryCalibrator::bytes_required(options.odometry_calibration, beams));
    budget_.add("imu batch", options.imu_batch_capacity * sizeof(hal::ImuSample));
    budget_.add("motion planner", algos::MotionPlanner::bytes_required(motion_options));
    budget_.add("mission", mission_.bytes_required());
    budget_.add("tick statistics", TickStatistics::bytes_required());
    budget_.add("slam back-end (graph, optimiser, rebuild grid)",
                algos::slam::SlamBackend::bytes_required(options.slam, options.keyframes.capacity,
                                                         grid_cells));
    budget_.add(
        "visual front-end (capture slots, ORB, feature store, loop closure)",
        algos::VisualFrontEnd::bytes_required(visual_options_, camera, options.keyframes.capacity));
    if (saved_map_ != nullptr) {
      budget_.add("saved map (held by the caller)",
                  algos::map_file::LoadedMap::bytes_required(saved_map_->capacities()));
      budget_.add("relocalisation",
                  algos::MapRelocaliser::bytes_required(
                      options.relocalisation,
                      static_cast<std::size_t>(options.visual.perception.features.max_features)) +
                      saved_map_->features().size() * sizeof(Pose2));
    }
    if (external_reservation_bytes_ > 0)
      budget_.add(external_reservation_name_, external_reservation_bytes_);
  };
  build_budget();
  if (saved_map_ != nullptr && budget_.total_bytes() > budget_.budget_bytes()) {
    const std::size_t over = budget_.total_bytes() - budget_.budget_bytes();
    const std::size_t slot_bytes = algos::VisualFrontEnd::bytes_per_store_slot(options.visual);
    const std::size_t fewer = (over + slot_bytes - 1) / slot_bytes;
    const std::size_t configured = options.visual.store_capacity_keyframes;
    if (configured > fewer && configured - fewer >= options.visual.min_store_capacity_keyframes) {
      visual_options_.store_capacity_keyframes = configured - fewer;
      build_budget();
    }
  }
  s = budget_.check();
  if (!s) return s;

  s = grid_.reserve(options.map);
  if (!s) return s;
  s = snapshot_.grid.reserve(options.map);
  if (!s) return s;
  snapshot_.keyframes.reserve_capacity(options.keyframes.capacity);
  s = keyframes_.reserve(options.keyframes, beams);
  if (!s) return s;
  depth_frame_.allocate(depth_info.intrinsics);
  s = scan_extractor_.reserve(scan_geometry_);
  if (!s) return s;
  ranges_.reserve_capacity(beams);
  ranges_.resize(beams, 0.0f);
  {
    FixedVector<double> bearings;
    bearings.reserve_capacity(std::max<std::size_t>(beams, 1));
    for (std::size_t b = 0; b < beams; ++b) bearings.push_back(scan_geometry_.bearing_rad(b));
    algos::OdometryCalibrationOptions calibration = options.odometry_calibration;
    if (beams < 2) calibration.enabled = false;
    s = calibrator_.configure(calibration, beams, bearings.data(), scan_geometry_.mount(),
                              limits_.wheel_base_m);
    if (!s && calibration.enabled) return s;
  }
  imu_batch_.reserve_capacity(options.imu_batch_capacity);
  imu_batch_.resize(options.imu_batch_capacity);
  s = motion_.reserve(motion_options);
  if (!s) return s;
  s = slam_.reserve(options.slam, options.keyframes.capacity, options.map);
  if (!s) return s;
  s = visual_.reserve(visual_options_, camera, options.keyframes.capacity);
  if (!s) return s.with_context("stereo camera");
  // The stale-pair rule needs the camera's period; without the camera nothing is read.
  if (options.visual.enabled) {
    if (!(camera.frame_rate_hz > 0.0) || !std::isfinite(camera.frame_rate_hz))
      return Status::error("stereo camera: frame_rate_hz " + std::to_string(camera.frame_rate_hz) +
                           " must be positive");
    max_pair_age_ns_ = hal::from_seconds(options.visual.max_pair_age_frames / camera.frame_rate_hz);
  }
  if (saved_map_ != nullptr) {
    s = configure_saved_map(options, camera);
    if (!s) return s;
  }
  s = statistics_.reserve();
  if (!s) return s;
  s = check_tick_budgets(options, grid_cells, depth_pixels);
  if (!s) return s;

  period_ns_ = hal::from_seconds(1.0 / options.control_rate_hz);
  last_tick_ns_ = last_depth_ns_ = last_odometry_ns_ = last_imu_ns_ = -1;
  watchdog_holding_ = false;
  last_mid_returns_ = 0.0;
  snapshot_period_ns_ = hal::from_seconds(1.0 / options.snapshot_rate_hz);
  state_ = EngineState::ready;
  first_tick_ = true;
  return Status::ok();
}

Status Engine::check_tick_budgets(const EngineOptions& options, std::size_t grid_cells,
                                  std::size_t depth_pixels) {
  // Each stage's most work in one tick, from its slice settings and capacities; a budget below
  // it could not hold, so the configuration is refused rather than overrun in the field. The
  // mission's planners (sliced by their own settings) and the visual pipeline (which slices
  // itself against its budget) have no such bound here.
  const std::size_t scan_cells =
      algos::integrate_scan_work_bound(scan_geometry_, grid_.resolution_m());
  std::array<std::uint64_t, kTickStageCount> bound{};
  bound[static_cast<std::size_t>(TickStage::perception)] =
      depth_pixels + scan_cells +
      (options.kidnap.enabled
           ? algos::scan_agreement_work_bound(scan_geometry_, options.scan_agreement)
           : 0);
  bound[static_cast<std::size_t>(TickStage::slam)] =
      options.slam.enabled ? algos::slam::SlamBackend::max_work_units_per_step(
                                 options.slam, options.keyframes.capacity, scan_cells)
                           : 0;
  bound[static_cast<std::size_t>(TickStage::relocaliser)] =
      saved_map_ != nullptr
          ? algos::MapRelocaliser::max_work_units_per_step(
                options.relocalisation,
                static_cast<std::size_t>(options.visual.perception.features.max_features))
          : 0;
  bound[static_cast<std::size_t>(TickStage::snapshot)] = grid_cells + options.keyframes.capacity;
  bound[static_cast<std::size_t>(TickStage::motion)] = motion_.max_work_units_per_update();
  bound[static_cast<std::size_t>(TickStage::calibration)] = calibrator_.max_work_units_per_step();
  const auto budgets = stage_budgets(options.tick_budget, options.visual.work_units_per_tick);
  ValidationReport report("tick budget");
  for (std::size_t i = 0; i < kTickStageCount; ++i) {
    const auto stage = static_cast<TickStage>(i);
    report.require(bound[i] <= budgets[i],
                   std::string(budget_key(stage)) + " = " + std::to_string(budgets[i]) +
                       " work units is below the " + to_string(stage) +
                       " stage's most work in one tick with these settings, " +
                       std::to_string(bound[i]));
  }
  if (Status s = report.status(); !s) return s;
  statistics_.set_budgets(budgets);
  return Status::ok();
}

Status Engine::configure_saved_map(const EngineOptions& options,
                                   const hal::StereoCameraInfo& camera) {
  const algos::map_file::LoadedMap& map = *saved_map_;
  if (!map.loaded()) return Status::error("saved map: nothing loaded");
  const algos::OccupancyGrid& saved = map.grid();
  if (saved.width() != grid_.width() || saved.height() != grid_.height() ||
      saved.options().resolution_m != grid_.options().resolution_m ||
      saved.origin().x != grid_.origin().x || saved.origin().y != grid_.origin().y)
    return Status::error("saved map: its grid (" + std::to_string(saved.width()) + " x " +
                         std::to_string(saved.height()) + " cells at " +
                         std::to_string(saved.options().resolution_m) +
                         " m) differs from this configuration's map (" +
                         std::to_string(grid_.width()) + " x " + std::to_string(grid_.height()) +
                         " cells at " + std::to_string(grid_.options().resolution_m) +
                         " m); use the same map.* settings");
  grid_.copy_cells_from(saved);
  grid_.mark_all_dirty();
  saved_poses_.reserve_capacity(map.features().size());
  for (std::size_t slot = 0; slot < map.features().size(); ++slot) {
    const std::uint32_t id = map.features().keyframe_id(slot);
    Pose2 pose;
    bool found = false;
    for (const algos::map_file::MapKeyframe& k : map.keyframes())
      if (k.id == id) {
        pose = k.pose;
        found = true;
        break;
      }
    if (!found)
      return Status::error("saved map: features of keyframe " + std::to_string(id) +
                           " have no keyframe pose");
    saved_poses_.push_back(pose);
  }
  return relocaliser_.reserve(
      options.relocalisation, options.visual.closure,
      static_cast<std::size_t>(options.visual.perception.features.max_features), camera.mount);
}

void Engine::start() {
  if (state_ == EngineState::ready)
    state_ = dead_reckoning_.calibrated() ? EngineState::running : EngineState::calibrating;
}
void Engine::pause() {
  if (state_ == EngineState::running || state_ == EngineState::calibrating) {
    motion_.cancel();
    state_ = EngineState::paused;
  }
}
void Engine::resume() {
  if (state_ == EngineState::paused)
    state_ = dead_reckoning_.calibrated() ? EngineState::running : EngineState::calibrating;
}
void Engine::stop() {
  if (state_ != EngineState::unconfigured) {
    motion_.cancel();
    state_ = EngineState::stopped;
  }
}

void Engine::send(const algos::Plan& plan) {
  ++counters_.plans_sent;
  motion_.set_plan(plan);
}
void Engine::cancel() { motion_.cancel(); }
algos::slam::LoopClosureResult Engine::add_loop_closure(std::size_t from, std::size_t to,
                                                        const Pose2& measurement,
                                                        const Eigen::Matrix3d& information) {
  return slam_.add_loop_closure(from, to, measurement, information);
}

bool Engine::add_visual_loop_closure(std::size_t from, std::size_t to, const Pose2& measurement,
                                     const Eigen::Matrix3d& information) {
  return options_.slam.enabled && slam_.add_loop_closure(from, to, measurement, information) ==
                                      algos::slam::LoopClosureResult::added;
}

void Engine::apply_relocalisation(const algos::RelocalisationEvent& event) {
  if (event.keyframe >= keyframes_.size()) return;
  // The relocalised keyframe's pose in the saved map fixes the map <- odometry correction, as an
  // optimisation after a loop closure does; the live pose moves with it.
  const Pose2 before = pose_map_;
  const Pose2 map_from_odometry =
      event.pose.compose(keyframes_[event.keyframe].odometry_pose.inverse());
  slam_.set_map_from_odometry(map_from_odometry);
  pose_map_ = map_from_odometry.compose(dead_reckoning_.pose());
  keyframes_[event.keyframe].pose = event.pose;
  ++relocalisation_corrections_;
  last_relocalisation_jump_m_ = length(pose_map_.x - before.x, pose_map_.y - before.y);
}

void Engine::set_uncertainty_reference(std::uint32_t keyframe_id) {
  uncertainty_reference_id_ = keyframe_id;
}

Engine::Mark Engine::mark() const { return {thread_cpu_time_ms(), cost_.hal_read_ms}; }

Engine::Mark Engine::charge(TickStage stage, const Mark& from) {
  const Mark now = mark();
  cost_.ms(stage) += (now.cpu_ms - from.cpu_ms) - (now.hal_read_ms - from.hal_read_ms);
  return now;
}

template <typename Read>
auto Engine::timed_read(Read&& read) -> decltype(read()) {
  const double start_ms = thread_cpu_time_ms();
  auto result = read();
  cost_.hal_read_ms += thread_cpu_time_ms() - start_ms;
  return result;
}

void Engine::update_perception(hal::TimeNs now_ns) {
  std::uint64_t& work_units = cost_.work(TickStage::perception);
  const std::size_t imu_count =
      timed_read([this] { return hal_.imu.read(imu_batch_.data(), imu_batch_.size()); });
  counters_.imu_samples += imu_count;
  if (imu_count > 0) last_imu_ns_ = now_ns;
  const hal::ReadResult odometry_result =
      timed_read([this] { return hal_.drive.read_odometry(odometry_); });
  if (odometry_result == hal::ReadResult::fault) ++counters_.odometry_faults;
  const bool odometry_valid = odometry_result == hal::ReadResult::new_data;
  if (odometry_valid) last_odometry_ns_ = now_ns;

  if (!dead_reckoning_.calibrated()) {
    dead_reckoning_.calibrate(imu_batch_.data(), imu_count);
    // Keep the encoder baseline current while standing still.
    dead_reckoning_.update(odometry_, odometry_valid, nullptr, 0);
  } else {
    const algos::DeadReckoningHealth health =
        dead_reckoning_.update(odometry_, odometry_valid, imu_batch_.data(), imu_count);
    if (health == algos::DeadReckoningHealth::gyro_fault) ++counters_.gyro_faults;
    if (health == algos::DeadReckoningHealth::encoder_fault) ++counters_.encoder_faults;
  }
  counters_.imu_samples_rejected = dead_reckoning_.gyro_samples_rejected();
  counters_.imu_samples_saturated = dead_reckoning_.gyro_samples_saturated();
  counters_.imu_spikes_rejected = dead_reckoning_.gyro_samples_spiking();
  counters_.wheel_slip_detected = dead_reckoning_.wheel_slips();
  pose_map_ = slam_.map_from_odometry().compose(dead_reckoning_.pose());

  const hal::ReadResult depth_result = timed_read([this] { return hal_.depth.read(depth_frame_); });
  if (depth_result == hal::ReadResult::fault) ++counters_.depth_faults;
  if (depth_result != hal::ReadResult::new_data) return;
  ++counters_.depth_frames;
  work_units += depth_frame_.depth_m.size();
  if (!depth_frame_usable()) return;
  last_depth_ns_ = now_ns;
  scan_extractor_.extract(scan_geometry_, depth_frame_, ranges_.data());
  if (options_.kidnap.enabled) {
    // Before the scan is integrated: does it still fit the map where the pose says it is taken?
    // Counted only; nothing acts on it yet (a false detection must not change a run).
    const algos::ScanAgreement agreement = algos::scan_agreement(
        grid_, scan_geometry_, pose_map_, ranges_.data(), options_.scan_agreement);
    work_units += agreement.work_units;
    if (kidnap_detector_.update(agreement.judged, agreement.contradicting))
      ++counters_.kidnaps_detected;
  }
  have_scan_ = true;
  scan_pose_ = pose_map_;
  work_units += algos::integrate_scan(grid_, scan_geometry_, pose_map_, ranges_.data());
  slam_.integrate_scan_into_rebuild(scan_geometry_, pose_map_, ranges_.data());
  if (keyframe_requested_ || keyframe_policy_.due(pose_map_, now_ns)) {
    keyframe_requested_ = false;
    algos::Keyframe k;
    k.id = static_cast<std::uint32_t>(keyframes_.size());
    k.stamp_ns = now_ns;
    k.pose = pose_map_;
    k.odometry_pose = dead_reckoning_.pose();
    k.phase = static_cast<std::uint8_t>(mission_.keyframe_phase());
    if (keyframes_.add(k, ranges_.data())) {
      keyframe_policy_.taken(pose_map_, now_ns);
      calibrator_.add_keyframe(
          ranges_.data(), dead_reckoning_.raw_pose(), dead_reckoning_.raw_left_wheel_m(),
          dead_reckoning_.raw_right_wheel_m(), dead_reckoning_.raw_distance_m());
      add_keyframe();
    } else
      ++counters_.keyframes_refused_capacity;
  }
}

bool Engine::depth_frame_usable() {
  // A burst of max-range readings says nothing about the scene (a real one never puts nearly
  // every pixel at exactly the limit) and, integrated, would clear free space through walls: it
  // is not used. A frame with no return at all can be real (everything beyond range, at grazing
  // incidence, or nearer than the minimum range when the base touches a wall), so it is a
  // dropout only when the last used frame saw enough returns from 0.5 m beyond the minimum range
  // to 1 m inside the maximum from about the same pose: such walls neither leave the range nor
  // come under its minimum while the base moves less than 0.2 m and turns less than 10 degrees.
  const float max_range = static_cast<float>(depth_max_range_m_);
  const float mid_low = static_cast<float>(depth_min_range_m_ + 0.5);
  const float mid_high = max_range - 1.0f;
  std::size_t returns = 0, at_max = 0, mid = 0;
  for (const float z : depth_frame_.depth_m) {
    if (!(z > 0.0f) || !std::isfinite(z)) continue;
    ++returns;
    if (max_range > 0.0f && z >= max_range) ++at_max;
    if (z >= mid_low && z <= mid_high) ++mid;
  }
  const double pixels = static_cast<double>(depth_frame_.depth_m.size());
  if (returns == 0 && last_mid_returns_ >= 0.2 * pixels) {
    const Pose2 moved = last_returns_pose_.between(pose_map_);
    if (length(moved.x, moved.y) < 0.2 && std::fabs(moved.yaw) < 10.0 * kPi / 180.0) {
      ++counters_.depth_dropouts;
      return false;
    }
  }
  if (returns > 0 &&
      static_cast<double>(at_max) >= options_.depth_max_range_reject_fraction * pixels) {
    ++counters_.depth_frames_max_range;
    return false;
  }
  last_mid_returns_ = static_cast<double>(mid);
  last_returns_pose_ = pose_map_;
  return true;
}

bool Engine::sensors_silent(hal::TimeNs now_ns) const {
  const hal::TimeNs limit = hal::from_seconds(options_.sensor_watchdog_s);
  const auto silent = [&](hal::TimeNs last) { return last < 0 || now_ns - last > limit; };
  return silent(last_depth_ns_) || silent(last_odometry_ns_) || silent(last_imu_ns_);
}

void Engine::update_watchdog(hal::TimeNs now_ns) {
  if (state_ != EngineState::running) {
    // Only a running base is watched; a silent sensor at start-up holds the calibration anyway.
    if (watchdog_holding_) motion_.hold_clock(now_ns - watchdog_start_ns_);
    watchdog_holding_ = false;
    return;
  }
  const bool silent = sensors_silent(now_ns);
  if (silent && !watchdog_holding_) {
    watchdog_holding_ = true;
    watchdog_start_ns_ = now_ns;
    ++counters_.watchdog_stops;
  } else if (!silent && watchdog_holding_) {
    watchdog_holding_ = false;
    motion_.hold_clock(now_ns - watchdog_start_ns_);
    ++counters_.watchdog_recoveries;
  }
  if (watchdog_holding_) ++counters_.watchdog_ticks;
}

void Engine::add_keyframe() {
  const std::size_t index = keyframes_.size() - 1;
  // The camera is read only on keyframes (the view score and loop closures need no other frames,
  // and the simulated camera renders only what is read), straight into the visual pipeline's
  // capture slot; its features follow a slice per tick in algos::VisualFrontEnd::step().
  hal::StereoFrame* slot = options_.visual.enabled ? visual_.capture_slot() : nullptr;
  const hal::ReadResult stereo_result =
      slot != nullptr ? timed_read([this, slot] { return hal_.stereo.read(*slot); })
                      : hal::ReadResult::no_new_data;
  if (stereo_result == hal::ReadResult::fault) ++counters_.stereo_faults;
  if (slot != nullptr && stereo_result != hal::ReadResult::new_data)
    ++counters_.camera_frames_missing;
  // The pair is placed at the keyframe's pose, which is the tick's: a pair from another time
  // (a camera queue that stopped delivering its newest frame) would put its view where it was
  // not taken, and a loop closure through it would be off by the motion in between.
  bool pair_usable = stereo_result == hal::ReadResult::new_data;
  if (pair_usable) {
    const hal::TimeNs stamp_ns = keyframes_[index].stamp_ns;
    const hal::TimeNs skew_ns =
        slot->stamp_ns > stamp_ns ? slot->stamp_ns - stamp_ns : stamp_ns - slot->stamp_ns;
    if (skew_ns > max_pair_age_ns_) {
      ++counters_.camera_pairs_stale;
      pair_usable = false;
    }
  }
  visual_.keyframe_taken(index, pair_usable, dead_reckoning_.distance_m(),
                         dead_reckoning_.rotation_rad());
  if (options_.slam.enabled) slam_.add_keyframe(keyframes_, index);
}

void Engine::take_snapshot(hal::TimeNs now_ns, std::uint64_t& work_units) {
  // Only the cells changed since the last snapshot are copied and folded into the hash.
  const algos::CellBox changed = grid_.dirty();
  snapshot_.grid.copy_cells_from(grid_, changed);
  snapshot_.changed = changed;
  grid_.clear_dirty();
  snapshot_.keyframes.clear();
  for (std::size_t i = 0; i < keyframes_.size(); ++i)
    snapshot_.keyframes.push_back({keyframes_[i].id, keyframes_[i].pose, visual_.view_score(i)});
  ++snapshot_.sequence;
  snapshot_.stamp_ns = now_ns;
  snapshot_.uncertainty_reference_id = uncertainty_reference_id_;
  snapshot_.relative_position_variance_m2 =
      keyframes_.size() == 0
          ? std::numeric_limits<double>::quiet_NaN()
          : slam_.relative_position_variance_m2(uncertainty_reference_id_, keyframes_.size() - 1);
  snapshot_.loop_closures = slam_.loop_closures();
  snapshot_.robot_pose = pose_map_;
  ++counters_.snapshots;
  hash_.add_u64(snapshot_.sequence);
  hash_.add_double(pose_map_.x);
  hash_.add_double(pose_map_.y);
  hash_.add_double(pose_map_.yaw);
  work_units += hash_.add_cells(snapshot_.grid, changed);
  work_units += keyframes_.size();
}

hal::VelocityCommand Engine::clamp(hal::VelocityCommand c) const {
  if (!std::isfinite(c.linear_m_s) || !std::isfinite(c.angular_rad_s)) return {};
  const double v = std::min(options_.max_linear_m_s, limits_.max_linear_m_s);
  const double w = std::min(options_.max_angular_rad_s, limits_.max_angular_rad_s);
  return {std::clamp(c.linear_m_s, -v, v), std::clamp(c.angular_rad_s, -w, w)};
}

hal::VelocityCommand Engine::brake() const {
  const double dt_s = hal::to_seconds(period_ns_);
  const auto toward_zero = [](double value, double step) {
    return value > step ? value - step : value < -step ? value + step : 0.0;
  };
  return {toward_zero(last_command_.linear_m_s, limits_.max_linear_accel_m_s2 * dt_s),
          toward_zero(last_command_.angular_rad_s, limits_.max_angular_accel_rad_s2 * dt_s)};
}

void Engine::update_zero_velocity_hold(hal::TimeNs now_ns) {
  if (state_ != EngineState::running) {
    if (zero_velocity_holding_) motion_.hold_clock(now_ns - zero_velocity_hold_start_ns_);
    zero_velocity_holding_ = false;
    return;
  }
  const std::size_t updates = dead_reckoning_.bias_updates();
  const bool updated = updates != bias_updates_seen_;
  bias_updates_seen_ = updates;
  if (last_bias_update_ns_ < 0 || updated) last_bias_update_ns_ = now_ns;
  if (zero_velocity_holding_) {
    const bool timed_out = now_ns - zero_velocity_hold_start_ns_ >=
                           hal::from_seconds(options_.zero_velocity_hold_max_s);
    if (!updated && !timed_out) return;
    if (!updated) {
      ++counters_.zero_velocity_holds_timed_out;
      last_bias_update_ns_ = now_ns;  // try again a period later, not on every tick
    }
    motion_.hold_clock(now_ns - zero_velocity_hold_start_ns_);
    zero_velocity_holding_ = false;
    return;
  }
  if (now_ns - last_bias_update_ns_ >= hal::from_seconds(options_.zero_velocity_period_s)) {
    zero_velocity_holding_ = true;
    zero_velocity_hold_start_ns_ = now_ns;
    ++counters_.zero_velocity_holds;
  }
}

void Engine::tick() {
  if (state_ == EngineState::unconfigured) return;
  cost_ = TickCost{};
  const Mark tick_start = mark();
  const hal::TimeNs now_ns = timed_read([this] { return hal_.clock.now_ns(); });
  if (last_tick_ns_ >= 0 && now_ns - last_tick_ns_ > period_ns_ + period_ns_ / 2) {
    // The clock jumped: the processor was away (or the tick before overran) for whole periods.
    ++counters_.clock_jumps;
    counters_.ticks_missed += static_cast<std::uint64_t>((now_ns - last_tick_ns_) / period_ns_ - 1);
  }
  last_tick_ns_ = now_ns;
  if (first_tick_) last_depth_ns_ = last_odometry_ns_ = last_imu_ns_ = now_ns;

  Mark start = mark();
  update_perception(now_ns);
  start = charge(TickStage::perception, start);
  cost_.work(TickStage::visual) += visual_.step(keyframes_, slam_.graph(), *this);
  std::size_t ready = 0;
  if (saved_map_ != nullptr && visual_.features_ready(&ready) && !relocaliser_.busy() &&
      ready < keyframes_.size()) {
    // The keyframe's pose as the engine believes it now (the correction of any relocalisation
    // since it was taken included): the prior of a guided query.
    const Pose2 predicted = slam_.map_from_odometry().compose(keyframes_[ready].odometry_pose);
    relocaliser_.begin(static_cast<std::uint32_t>(ready), visual_.latest_features(), predicted,
                       saved_map_->features(), saved_poses_.data());
  }
  start = charge(TickStage::visual, start);
  if (options_.slam.enabled)
    slam_.step(keyframes_, scan_geometry_, grid_, cost_.work(TickStage::slam));
  start = charge(TickStage::slam, start);
  if (saved_map_ != nullptr) {
    const std::uint64_t relocalised_before = relocaliser_.counters().relocalised;
    cost_.work(TickStage::relocaliser) +=
        relocaliser_.step(saved_map_->features(), saved_poses_.data());
    if (options_.relocalisation.correct_pose &&
        relocaliser_.counters().relocalised != relocalised_before)
      apply_relocalisation(relocaliser_.last_event());
  }
  start = charge(TickStage::relocaliser, start);
  cost_.work(TickStage::calibration) += calibrator_.step();
  // A finished match becomes a pose-graph edge (keyframe indices are the calibrator's sequence
  // numbers: every stored keyframe is handed to it, in order).
  if (algos::ScanConstraint constraint; calibrator_.take_constraint(constraint) &&
                                        options_.slam.enabled && options_.slam.scan_match_edges) {
    const Eigen::Matrix3d information =
        Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(constraint.information);
    slam_.add_scan_constraint(static_cast<std::size_t>(constraint.reference),
                              static_cast<std::size_t>(constraint.current), constraint.measurement,
                              information);
  }
  dead_reckoning_.set_calibration(calibrator_.calibration());
  start = charge(TickStage::calibration, start);
  if (state_ == EngineState::calibrating && dead_reckoning_.calibrated())
    state_ = EngineState::running;

  bool snapshot_is_new = false;
  if (first_tick_ || now_ns >= next_snapshot_ns_) {
    take_snapshot(now_ns, cost_.work(TickStage::snapshot));
    snapshot_is_new = true;
    next_snapshot_ns_ = (first_tick_ ? now_ns : next_snapshot_ns_) + snapshot_period_ns_;
    if (next_snapshot_ns_ <= now_ns) next_snapshot_ns_ = now_ns + snapshot_period_ns_;
  }
  first_tick_ = false;
  start = charge(TickStage::snapshot, start);

  if (state_ == EngineState::running) {
    fsm::MissionInput input;
    input.now_ns = now_ns;
    input.pose = pose_map_;
    input.snapshot = &snapshot_;
    input.snapshot_is_new = snapshot_is_new;
    input.motion = &motion_.status();
    const std::uint64_t mission_work_before = mission_.work_units();
    mission_.tick(input, *this);
    cost_.work(TickStage::mission) += mission_.work_units() - mission_work_before;
    if (mission_.state() != fsm::MissionState::running) {
      motion_.cancel();
      state_ = EngineState::finishing;
      finishing_since_ns_ = now_ns;
    }
  }
  if (state_ == EngineState::finishing &&
      ((!slam_.busy() && !visual_.busy()) ||
       now_ns - finishing_since_ns_ >= hal::from_seconds(options_.finish_timeout_s)))
    state_ = EngineState::finished;
  start = charge(TickStage::mission, start);

  if (options_.zero_velocity_period_s > 0.0) update_zero_velocity_hold(now_ns);
  if (options_.sensor_watchdog_s > 0.0) update_watchdog(now_ns);
  hal::VelocityCommand command;
  if (state_ == EngineState::running && (zero_velocity_holding_ || watchdog_holding_)) {
    command = brake();
  } else if (state_ == EngineState::running) {
    algos::MotionInput input;
    input.now_ns = now_ns;
    input.pose = pose_map_;
    input.measured_velocity = {dead_reckoning_.linear_velocity_m_s(),
                               dead_reckoning_.angular_velocity_rad_s()};
    input.limits = limits_;
    if (have_scan_) {
      input.ranges_m = ranges_.data();
      input.scan_geometry = &scan_geometry_;
      input.scan_pose = &scan_pose_;
    }
    input.grid = &snapshot_.grid;
    const std::uint64_t motion_work_before = motion_.status().work_units;
    command = clamp(motion_.update(input));
    cost_.work(TickStage::motion) += motion_.status().work_units - motion_work_before;
  }
  if (timed_read([this] { return hal_.drive.bumper(); }).pressed) ++counters_.bumper_ticks;
  hal_.drive.command(command);
  last_command_ = command;
  hash_.add_double(command.linear_m_s);
  hash_.add_double(command.angular_rad_s);
  // The tick-end record's sub-hashes (tick_record.cpp) are the output hash's: charged with it.
  record_tick_end(now_ns, command);
  charge(TickStage::motion, start);

  // A tick that ends after the next deadline on the HAL clock is an overrun.
  cost_.overrun = timed_read([this] { return hal_.clock.now_ns(); }) > now_ns + period_ns_;
  const Mark tick_end = mark();
  cost_.compute_ms = (tick_end.cpu_ms - tick_start.cpu_ms) - cost_.hal_read_ms;
  statistics_.record(cost_);
}

void Engine::run(double max_duration_s, TickObserver* observer) {
  if (state_ == EngineState::ready) start();
  const hal::TimeNs start_ns = hal_.clock.now_ns();
  const hal::TimeNs end_ns = start_ns + hal::from_seconds(max_duration_s);
  hal::TimeNs deadline = start_ns;
  while (state_ != EngineState::stopped && state_ != EngineState::finished &&
         state_ != EngineState::unconfigured) {
    tick();
    if (observer) observer->after_tick(hal_.clock.now_ns());
    deadline += period_ns_;
    const hal::TimeNs now = hal_.clock.now_ns();
    if (now > deadline) {
      // Missed deadlines are skipped, not burst through: the next tick lands on the period grid.
      const hal::TimeNs missed = (now - deadline) / period_ns_ + 1;
      deadline += missed * period_ns_;
    }
    if (deadline > end_ns) break;
    hal_.clock.sleep_until_ns(deadline);
  }
}

}  // namespace sae::engine
