#include "algos/perception/visual_frontend.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "algos/slam/marginals.hpp"
#include "hal/support/declared_ranges.hpp"
#include "hal/support/deterministic_math.hpp"

namespace sae::algos {

namespace {
// The keys of the visual options themselves, beside those of the perception and the loop
// candidates they hold.
void declare_own_settings(VisualOptions& o, SettingsScope scope) {
  scope.flag("enabled", o.enabled);
  scope.flag("loop_closure_enabled", o.loop_closure_enabled);
  scope.count("work_units_per_tick", o.work_units_per_tick, "work units", {1000, 1e12});
  scope.count("capture_slots", o.capture_slots, "stereo pairs", {1, 64});
  scope.count("ransac_iterations_per_slice", o.ransac_iterations_per_slice, "iterations",
              {1, 100000});
  scope.count("stored_features", o.stored_features, "features", {1, 10000});
  scope.count("store_capacity_keyframes", o.store_capacity_keyframes, "keyframes", {1, 1000000});
  // [1, store_capacity_keyframes]
  scope.count("min_store_capacity_keyframes", o.min_store_capacity_keyframes, "keyframes");
  scope.count("min_points_to_store", o.min_points_to_store, "points", Range::at_least(1));
  scope.real("cull_distance_m", o.cull_distance_m, "m", {0.0, 10.0});
  scope.real("cull_angle_rad", o.cull_angle_rad, "rad", {0.0, 3.2});
  scope.real("cull_shared_fraction", o.cull_shared_fraction, "fraction", {0.0, 1.0});
  scope.real("cull_from_fraction", o.cull_from_fraction, "fraction", {0.0, 1.0});
  scope.count("cull_max_hamming", o.cull_max_hamming, "bits", {0, 256});
  scope.real("min_path_separation_m", o.min_path_separation_m, "m", {0.0, 1000.0});
  scope.real("min_turn_separation_rad", o.min_turn_separation_rad, "rad", {0.0, 1000.0});
  scope.real("max_pair_age_frames", o.max_pair_age_frames, "frame periods", {0.5, 1000.0});
  scope.real("test_wrong_candidate_fraction", o.test_wrong_candidate_fraction, "fraction",
             {0.0, 1.0});
  scope.count("max_verifications", o.max_verifications, "verifications", {1, 64});
  scope.real("consistency_chi2", o.consistency_chi2, "chi2", {0.1, 1e6});
  scope.count("keyframes_between_closures", o.keyframes_between_closures, "keyframes", {0, 1000});
  scope.real("max_closure_sigma_m", o.max_closure_sigma_m, "m", {1e-4, 10.0});
  scope.real("closure_covariance_scale", o.closure_covariance_scale, "factor", {1e-3, 1e6});
  scope.real("max_closure_sigma_rad", o.max_closure_sigma_rad, "rad", {1e-4, 3.2});
}
}  // namespace

Status VisualOptions::validate() const {
  ValidationReport report("visual");
  constexpr auto whole = ValidationReport::Numbers::whole;  // counts
  check_declared_ranges(*this, declare_own_settings, report, "visual");
  report.require(
      min_store_capacity_keyframes >= 1 && min_store_capacity_keyframes <= store_capacity_keyframes,
      "visual.min_store_capacity_keyframes must be in [1, "
      "visual.store_capacity_keyframes]");
  // The fields no key sets.
  report.require_range("visual.consistency_floor_m", consistency_floor_m, 0.0, 100.0, "m");
  report.require_range("visual.consistency_floor_rad", consistency_floor_rad, 0.0, 10.0, "rad");
  report.require_range("visual.closure_log_capacity", closure_log_capacity, 1, 1000000, "", whole);
  Status s = report.status();
  if (!s) return s;
  for (const Status& module : {perception.validate(), candidates.validate(), closure.validate()})
    if (!module) return module.with_context("visual");
  if (static_cast<std::size_t>(perception.features.max_features) > 65535)
    return Status::error("visual: perception.features.max_features must fit 16 bits");
  return Status::ok();
}

namespace {
// Work units approximate nanoseconds on the reference machine (see VisualOptions): each kind of
// slice was timed over an 800 s default-world SAE run (thread CPU time per unit: begin 0.81,
// extract 0.82, gate 1.1, appearance 0.98, verification matching 1.1, RANSAC 0.76, refinement
// 0.96, store 0.87 ns).
constexpr std::uint64_t kPerceptionUnitScale = 1;  // KeyframePerception's own units
constexpr std::uint64_t kUnitsPerDescriptorPair = 2;
constexpr std::uint64_t kUnitsPerHypothesisMatch = 4;
constexpr std::uint64_t kUnitsPerRefinementMatch = 24;
constexpr std::uint64_t kUnitsPerGatedSlot = 80;
constexpr std::uint64_t kUnitsPerStoredFeature = 100;
}  // namespace

std::size_t VisualFrontEnd::bytes_required(const VisualOptions& options,
                                           const hal::StereoCameraInfo& camera,
                                           std::size_t keyframe_capacity) {
  const auto max_features =
      static_cast<std::size_t>(std::max(0, options.perception.features.max_features));
  algos::FeatureStoreOptions store;
  store.capacity_keyframes = options.store_capacity_keyframes;
  store.max_features = options.stored_features;
  const std::size_t pixels = static_cast<std::size_t>(std::max(0, camera.intrinsics.width_px)) *
                             static_cast<std::size_t>(std::max(0, camera.intrinsics.height_px));
  return algos::KeyframePerception::bytes_required(options.perception, camera) +
         2 * algos::KeyframeFeatures::bytes_required(max_features) +
         algos::FeatureStore::bytes_required(store) +
         2 * algos::LoopClosureVerifier::bytes_required(options.closure, max_features) +
         options.store_capacity_keyframes * (sizeof(std::uint32_t) + sizeof(Pose2)) +
         keyframe_capacity * (sizeof(std::int32_t) + 2 * sizeof(double)) +
         max_features * sizeof(std::uint16_t) +
         options.closure_log_capacity * sizeof(VisualLoopClosure) +
         options.candidates.max_candidates * sizeof(algos::LoopCandidate) +
         (options.enabled ? options.capture_slots * (2 * pixels + sizeof(Capture)) : 0);
}

std::size_t VisualFrontEnd::bytes_per_store_slot(const VisualOptions& options) {
  algos::FeatureStoreOptions one;
  one.capacity_keyframes = 1;
  one.max_features = options.stored_features;
  return algos::FeatureStore::bytes_required(one) + sizeof(std::uint32_t) + sizeof(Pose2);
}

Status VisualFrontEnd::reserve(const VisualOptions& options, const hal::StereoCameraInfo& camera,
                               std::size_t keyframe_capacity) {
  configured_ = false;
  if (Status s = options.validate(); !s) return s;
  options_ = options;
  camera_ = camera;
  wrong_candidate_random_.reseed(0x5AE0F417u);
  const auto max_features = static_cast<std::size_t>(options.perception.features.max_features);
  if (options.enabled) {
    if (Status s = perception_.configure(options.perception, camera); !s)
      return s.with_context("visual front-end");
    // Every slice must fit the per-tick budget, or the budget could not hold.
    const std::uint64_t largest = std::max(
        {kPerceptionUnitScale * perception_.max_step_work_units(),
         kUnitsPerDescriptorPair * max_features * options.stored_features,
         kUnitsPerHypothesisMatch * options.ransac_iterations_per_slice * max_features,
         kUnitsPerRefinementMatch *
             static_cast<std::uint64_t>(options.closure.refinement_iterations + 1) * max_features,
         kUnitsPerGatedSlot * options.store_capacity_keyframes,
         store_work_units(options, max_features, options.store_capacity_keyframes,
                          options.store_capacity_keyframes)});
    if (largest > options.work_units_per_tick)
      return Status::error(
          "visual: visual.work_units_per_tick = " + std::to_string(options.work_units_per_tick) +
          " is below the largest pipeline slice of this configuration (" + std::to_string(largest) +
          " work units); raise it or make the slices smaller "
          "(perception.stereo_features_per_step, ransac_iterations_per_slice)");
  }
  current_.reserve(max_features);
  compact_.reserve(std::min(max_features, options.stored_features));
  algos::FeatureStoreOptions store;
  store.capacity_keyframes = options.store_capacity_keyframes;
  store.max_features = options.stored_features;
  if (Status s = store_.reserve(store); !s) return s.with_context("visual front-end");
  if (Status s = selector_.configure(options.candidates, options.closure, max_features); !s)
    return s.with_context("visual front-end");
  if (Status s = verifier_.configure(options.closure, max_features); !s)
    return s.with_context("visual front-end");
  candidates_.reserve_capacity(options.candidates.max_candidates);
  slot_keyframe_.reserve_capacity(options.store_capacity_keyframes);
  slot_poses_.reserve_capacity(options.store_capacity_keyframes);
  view_scores_.reserve_capacity(keyframe_capacity);
  path_distance_m_.reserve_capacity(keyframe_capacity);
  path_rotation_rad_.reserve_capacity(keyframe_capacity);
  order_.reserve_capacity(max_features);
  closures_.reserve_capacity(options.closure_log_capacity);
  captures_.clear();
  if (options.enabled) {
    captures_.resize(options.capture_slots);
    for (Capture& c : captures_) c.frame.allocate(camera.intrinsics);
  }
  head_ = queued_ = 0;
  tick_ = 0;
  stage_ = Stage::begin;
  last_closure_index_ = -1;
  ready_index_ = -1;
  counters_ = VisualCounters{};
  configured_ = true;
  return Status::ok();
}

void VisualFrontEnd::keep_best_points(const algos::KeyframeFeatures& in,
                                      algos::KeyframeFeatures& out) {
  order_.clear();
  for (std::size_t i = 0; i < in.size(); ++i)
    if (in.point(i).valid) order_.push_back(static_cast<std::uint16_t>(i));
  // Strongest response first; ties by index, so the choice never depends on the sort's order.
  std::sort(order_.begin(), order_.end(), [&in](std::uint16_t a, std::uint16_t b) {
    const float ra = in.keypoint(a).response, rb = in.keypoint(b).response;
    return ra != rb ? ra > rb : a < b;
  });
  out.clear();
  const std::size_t keep = std::min(order_.size(), out.capacity());
  for (std::size_t k = 0; k < keep; ++k) {
    const std::uint16_t i = order_[k];
    out.add(in.keypoint(i), in.descriptor(i));
    out.point(k) = in.point(i);
  }
  out.check = in.check;
}

Eigen::Matrix3d mount_adjoint(const Pose2& mount) {
  const auto [c, s] = sae::cos_sin(mount.yaw);
  Eigen::Matrix3d adjoint;
  adjoint << c, -s, mount.y, s, c, -mount.x, 0.0, 0.0, 1.0;
  return adjoint;
}

hal::StereoFrame* VisualFrontEnd::capture_slot() {
  if (!configured_ || !options_.enabled || queued_ >= captures_.size()) return nullptr;
  return &captures_[(head_ + queued_) % captures_.size()].frame;
}

void VisualFrontEnd::keyframe_taken(std::size_t index, bool captured, double path_distance_m,
                                    double path_rotation_rad) {
  if (!configured_ || index != view_scores_.size()) return;
  path_distance_m_.push_back(path_distance_m);
  path_rotation_rad_.push_back(path_rotation_rad);
  if (!captured || capture_slot() == nullptr) {
    if (options_.enabled && queued_ >= captures_.size())
      ++counters_.skipped_busy;
    else
      ++counters_.missing_frames;
    view_scores_.push_back(-1);
    return;
  }
  Capture& capture = captures_[(head_ + queued_) % captures_.size()];
  capture.keyframe = static_cast<std::uint32_t>(index);
  capture.taken_tick = tick_;
  ++queued_;
  ++counters_.frames;
  view_scores_.push_back(kViewScorePending);
}

std::uint64_t VisualFrontEnd::step(const algos::KeyframeStore& keyframes,
                                   const algos::slam::PoseGraph& graph, LoopClosureSink& sink) {
  ++tick_;
  ready_index_ = -1;
  std::uint64_t spent = 0;
  while (queued_ > 0) {
    const std::uint64_t next = next_slice_work_units();
    // reserve() checked that every slice fits the budget by itself.
    if (spent + next > options_.work_units_per_tick) break;
    spent += next;
    ++counters_.slices;
    if (run_slice(keyframes, graph, sink)) {
      const Capture& done = captures_[head_];
      counters_.max_latency_ticks = std::max(counters_.max_latency_ticks, tick_ - done.taken_tick);
      head_ = (head_ + 1) % captures_.size();
      --queued_;
      stage_ = Stage::begin;
    }
  }
  return spent;
}

std::uint64_t VisualFrontEnd::next_slice_work_units() const {
  const std::size_t features = current_.size();
  switch (stage_) {
    case Stage::begin:
      return kPerceptionUnitScale * perception_.begin_work_units();
    case Stage::extract:
      return kPerceptionUnitScale * perception_.next_step_work_units(current_);
    case Stage::gate:
      return kUnitsPerGatedSlot * slot_keyframe_.size();
    case Stage::appearance:
    case Stage::verify_begin:
      return kUnitsPerDescriptorPair * features * options_.stored_features;
    case Stage::verify_ransac:
      return kUnitsPerHypothesisMatch * options_.ransac_iterations_per_slice *
             verifier_.staged_matches();
    case Stage::verify_finish:
      return kUnitsPerRefinementMatch *
             static_cast<std::uint64_t>(options_.closure.refinement_iterations + 1) *
             verifier_.staged_matches();
    case Stage::store:
      return store_work_units(options_, features, store_.size(), store_.capacity());
  }
  return 0;
}

bool VisualFrontEnd::run_slice(const algos::KeyframeStore& keyframes,
                               const algos::slam::PoseGraph& graph, LoopClosureSink& sink) {
  const Capture& capture = captures_[head_];
  const std::size_t index = capture.keyframe;
  switch (stage_) {
    case Stage::begin:
      if (!perception_.begin(capture.frame, current_)) {
        ++counters_.bad_frames;
        view_scores_[index] = 0;
        return true;
      }
      stage_ = Stage::extract;
      return false;
    case Stage::extract: {
      if (!perception_.step(current_)) return false;
      if (current_.check != algos::FrameCheck::ok) ++counters_.bad_frames;
      view_scores_[index] = static_cast<std::int32_t>(current_.view_score());
      if (current_.valid_points() < options_.min_points_to_store) return true;
      ready_index_ = static_cast<std::int64_t>(index);
      // Behind (every capture slot holds a keyframe, so the next would get no image): this one
      // is stored without a closure search, which costs more than its features.
      if (queued_ >= captures_.size()) {
        ++counters_.searches_skipped_behind;
        stage_ = Stage::store;
        return false;
      }
      stage_ = begin_search(index, keyframes, graph) ? Stage::gate : Stage::store;
      return false;
    }
    case Stage::gate: {
      const algos::LoopCandidateOutcome outcome =
          selector_.gate(keyframes[index].pose, covariance_, store_, slot_poses_.data(),
                         slot_poses_.size(), candidates_);
      appearance_next_ = 0;
      stage_ = outcome == algos::LoopCandidateOutcome::found ? Stage::appearance : Stage::store;
      return false;
    }
    case Stage::appearance:
      selector_.check_appearance(appearance_next_++, current_, store_, candidates_);
      if (appearance_next_ < selector_.gated_count()) return false;
      if (candidates_.empty()) {
        stage_ = Stage::store;
        return false;
      }
      ++counters_.candidates_found;
      verification_ = 0;
      stage_ = Stage::verify_begin;
      return false;
    case Stage::verify_begin: {
      ++counters_.verifications;
      // The test seam (VisualOptions::test_wrong_candidate_fraction): one draw per verification.
      const bool swap = wrong_candidate_random_.bernoulli(options_.test_wrong_candidate_fraction);
      const std::size_t eligible = slot_poses_.size();
      verification_swapped_ = swap && eligible >= 2;
      if (verification_swapped_) {
        std::size_t& slot = candidates_[verification_].slot;
        slot = (slot + eligible / 2) % eligible;
        ++counters_.test_wrong_candidates;
      }
      if (verifier_.begin(store_.features(candidates_[verification_].slot), current_)) {
        stage_ = Stage::verify_ransac;
        return false;
      }
      finish_verification(index, verifier_.staged_result(), keyframes, sink);
      return false;
    }
    case Stage::verify_ransac:
      if (verifier_.ransac(options_.ransac_iterations_per_slice)) stage_ = Stage::verify_finish;
      return false;
    case Stage::verify_finish:
      finish_verification(index, verifier_.finish(), keyframes, sink);
      return false;
    case Stage::store:
      store_current(index, keyframes);
      return true;
  }
  return true;
}

bool VisualFrontEnd::begin_search(std::size_t index, const algos::KeyframeStore& keyframes,
                                  const algos::slam::PoseGraph& graph) {
  if (!options_.loop_closure_enabled || index >= graph.node_count()) return false;
  if (last_closure_index_ >= 0 &&
      static_cast<std::int64_t>(index) - last_closure_index_ <=
          static_cast<std::int64_t>(options_.keyframes_between_closures))
    return false;
  // Slots are in keyframe order, so the eligible ones (far enough back along the path) are a
  // prefix. Only while none is far enough back (the turn at home, before the robot has gone
  // anywhere) are those far enough back in turning eligible instead: later, a lighthouse's own
  // earlier keyframes would take the verifications (and the pause after a closure) from the
  // older keyframes its revisit is for.
  // The slots at least `separation` back in `travelled` (per keyframe, non-decreasing).
  const auto eligible_prefix = [&](const FixedVector<double>& travelled, double separation) {
    std::size_t n = 0;
    while (n < slot_keyframe_.size() &&
           travelled[index] - travelled[slot_keyframe_[n]] >= separation)
      ++n;
    return n;
  };
  std::size_t eligible = eligible_prefix(path_distance_m_, options_.min_path_separation_m);
  if (eligible == 0 && options_.min_turn_separation_rad > 0.0)
    eligible = eligible_prefix(path_rotation_rad_, options_.min_turn_separation_rad);
  if (eligible == 0) return false;
  ++counters_.attempts;

  // Uncertainty of this keyframe: the odometry chain since the last loop closure, rotated from
  // the frame of that reference node into the map frame.
  std::int32_t reference = 0;
  Eigen::Matrix3d local;
  if (!algos::slam::covariance_since_last_loop_closure(graph, static_cast<std::int32_t>(index),
                                                       &reference, &local))
    return false;
  const double reference_yaw = keyframes[static_cast<std::size_t>(reference)].pose.yaw;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  rotation.topLeftCorner<2, 2>() << sae::cos(reference_yaw), -sae::sin(reference_yaw),
      sae::sin(reference_yaw), sae::cos(reference_yaw);
  const Eigen::Matrix3d map_covariance = rotation * local * rotation.transpose();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      covariance_[r][c] = 0.5 * (map_covariance(r, c) + map_covariance(c, r));
  slot_poses_.clear();
  for (std::size_t slot = 0; slot < eligible; ++slot)
    slot_poses_.push_back(keyframes[slot_keyframe_[slot]].pose);
  return true;
}

void VisualFrontEnd::finish_verification(std::size_t index, const algos::LoopClosureResult& result,
                                         const algos::KeyframeStore& keyframes,
                                         LoopClosureSink& sink) {
  const std::uint32_t from = slot_keyframe_[candidates_[verification_].slot];
  const auto next_candidate = [this] {
    ++verification_;
    stage_ = verification_ < std::min(candidates_.size(), options_.max_verifications)
                 ? Stage::verify_begin
                 : Stage::store;
  };
  if (!result.accepted()) {
    ++counters_.rejected_geometry;
    next_candidate();
    return;
  }
  // camera_from.between(camera_to) -> base_from.between(base_to).
  const Pose2& mount = camera_.mount;
  const Eigen::Matrix3d adjoint = mount_adjoint(mount);
  const Pose2 measurement = mount.compose(result.relative).compose(mount.inverse());
  Eigen::Matrix3d measurement_covariance;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) measurement_covariance(r, c) = result.covariance[r][c];
  measurement_covariance = adjoint * measurement_covariance * adjoint.transpose();
  if (!(std::sqrt(measurement_covariance(0, 0) + measurement_covariance(1, 1)) <=
        options_.max_closure_sigma_m) ||
      !(std::sqrt(measurement_covariance(2, 2)) <= options_.max_closure_sigma_rad)) {
    ++counters_.rejected_uncertain;
    next_candidate();
    return;
  }

  // Consistency with the estimate: the prediction error, in the frame of `from`, under the
  // chain covariance (rotated into that frame) plus the measurement's.
  Eigen::Matrix3d map_covariance;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) map_covariance(r, c) = covariance_[r][c];
  const Pose2 here = keyframes[index].pose;
  const Pose2 predicted = keyframes[from].pose.between(here);
  const Pose2 error = predicted.between(measurement);
  const double from_yaw = keyframes[from].pose.yaw;
  Eigen::Matrix3d to_from = Eigen::Matrix3d::Identity();
  to_from.topLeftCorner<2, 2>() << sae::cos(from_yaw), sae::sin(from_yaw), -sae::sin(from_yaw),
      sae::cos(from_yaw);
  Eigen::Matrix3d spread = to_from * map_covariance * to_from.transpose() + measurement_covariance;
  spread = 0.5 * (spread + spread.transpose());
  spread(0, 0) += options_.consistency_floor_m * options_.consistency_floor_m;
  spread(1, 1) += options_.consistency_floor_m * options_.consistency_floor_m;
  spread(2, 2) += options_.consistency_floor_rad * options_.consistency_floor_rad;
  const Eigen::Vector3d e(error.x, error.y, wrap_angle(error.yaw));
  const Eigen::LDLT<Eigen::Matrix3d> spread_ldlt(spread);
  const double chi2 = spread_ldlt.info() == Eigen::Success ? e.dot(spread_ldlt.solve(e)) : 1e300;
  if (!(chi2 <= options_.consistency_chi2)) {
    ++counters_.rejected_consistency;
    next_candidate();
    return;
  }
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(options_.closure_covariance_scale *
                                          measurement_covariance);
  if (ldlt.info() != Eigen::Success) {
    next_candidate();
    return;
  }
  const Eigen::Matrix3d information = ldlt.solve(Eigen::Matrix3d::Identity());
  VisualLoopClosure closure;
  closure.from = from;
  closure.to = static_cast<std::uint32_t>(index);
  closure.measurement = measurement;
  closure.matches = static_cast<std::uint32_t>(result.matches);
  closure.inliers = static_cast<std::uint32_t>(result.inliers);
  closure.added = sink.add_visual_loop_closure(from, index, measurement, information);
  ++counters_.accepted;
  if (verification_swapped_) ++counters_.test_wrong_candidates_accepted;
  if (!closures_.push_back(closure)) ++counters_.log_full;
  last_closure_index_ = static_cast<std::int64_t>(index);
  stage_ = Stage::store;
}

std::size_t shared_features(const algos::KeyframeFeatures& a, const algos::KeyframeFeatures& b,
                            int max_hamming) {
  std::size_t shared = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = 0; j < b.size(); ++j)
      if (algos::hamming_distance(a.descriptor(i), b.descriptor(j)) <= max_hamming) {
        ++shared;
        break;
      }
  return shared;
}

bool VisualFrontEnd::culling(const VisualOptions& options, std::size_t stored_slots,
                             std::size_t capacity) {
  return options.cull_distance_m > 0.0 &&
         !(static_cast<double>(stored_slots) <
           options.cull_from_fraction * static_cast<double>(capacity));
}

std::uint64_t VisualFrontEnd::store_work_units(const VisualOptions& options, std::size_t features,
                                               std::size_t stored_slots, std::size_t capacity) {
  std::uint64_t units = kUnitsPerStoredFeature * features;
  // Culling: one pose test per stored slot, one descriptor matching with the nearest.
  if (culling(options, stored_slots, capacity))
    units += kUnitsPerGatedSlot * stored_slots + kUnitsPerDescriptorPair *
                                                     std::min(features, options.stored_features) *
                                                     options.stored_features;
  return units;
}

bool VisualFrontEnd::redundant(std::size_t index, const algos::KeyframeStore& keyframes) {
  if (!culling(options_, store_.size(), store_.capacity()) || compact_.size() == 0) return false;
  const Pose2& here = keyframes[index].pose;
  // The nearest stored keyframe within the distance and angle (ties: the lower slot).
  std::size_t best_slot = 0;
  double best_distance_m = 0.0;
  bool found = false;
  for (std::size_t slot = 0; slot < slot_keyframe_.size(); ++slot) {
    const Pose2& there = keyframes[slot_keyframe_[slot]].pose;
    const double d = length(there.x - here.x, there.y - here.y);
    if (!(d <= options_.cull_distance_m)) continue;
    if (!(std::fabs(wrap_angle(there.yaw - here.yaw)) <= options_.cull_angle_rad)) continue;
    if (!found || d < best_distance_m) {
      found = true;
      best_distance_m = d;
      best_slot = slot;
    }
  }
  if (!found) return false;
  const std::size_t shared = shared_features(compact_, store_.features(best_slot),
                                             static_cast<int>(options_.cull_max_hamming));
  return static_cast<double>(shared) >=
         options_.cull_shared_fraction * static_cast<double>(compact_.size());
}

void VisualFrontEnd::store_current(std::size_t index, const algos::KeyframeStore& keyframes) {
  keep_best_points(current_, compact_);
  if (redundant(index, keyframes)) {
    ++counters_.culled;
    return;
  }
  if (store_.full()) {
    ++counters_.store_full;
    return;
  }
  if (store_.add(static_cast<std::uint32_t>(index), compact_) == algos::StoreResult::stored) {
    slot_keyframe_.push_back(static_cast<std::uint32_t>(index));
    ++counters_.stored;
  }
}

void VisualOptions::declare_settings(SettingsScope scope) {
  perception.declare_settings(scope);  // visual.stereo_features_per_step, visual.max_features
  candidates.declare_settings(scope);  // visual.gate_chi2, .max_appearance_checks, .min_matches
  declare_own_settings(*this, scope);
}

}  // namespace sae::algos
