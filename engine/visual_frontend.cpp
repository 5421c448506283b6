#include "engine/visual_frontend.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "algos/slam/marginals.hpp"

namespace sae::engine {

Status VisualOptions::validate() const {
  ValidationReport report("visual");
  report.require(stored_features >= 1 && stored_features <= 10000,
                 "visual.stored_features must be in [1, 10000]");
  report.require(store_capacity_keyframes >= 1 && store_capacity_keyframes <= 1000000,
                 "visual.store_capacity_keyframes must be in [1, 1000000]");
  report.require(min_points_to_store >= 1, "visual.min_points_to_store must be >= 1");
  report.require_range("visual.min_path_separation_m", min_path_separation_m, 0.0, 1000.0, "m");
  report.require(max_verifications >= 1 && max_verifications <= 64,
                 "visual.max_verifications must be in [1, 64]");
  report.require_range("visual.consistency_chi2", consistency_chi2, 0.1, 1e6, "");
  report.require_range("visual.odometry_consistency_chi2", odometry_consistency_chi2, 0.1, 1e6, "");
  report.require_range("visual.odometry_covariance_scale", odometry_covariance_scale, 1e-3, 1e6,
                       "");
  report.require_range("visual.max_closure_sigma_m", max_closure_sigma_m, 1e-4, 10.0, "m");
  report.require_range("visual.closure_covariance_scale", closure_covariance_scale, 1e-3, 1e6, "");
  report.require_range("visual.max_closure_sigma_rad", max_closure_sigma_rad, 1e-4, 3.2, "rad");
  report.require_range("visual.consistency_floor_m", consistency_floor_m, 0.0, 100.0, "m");
  report.require_range("visual.consistency_floor_rad", consistency_floor_rad, 0.0, 10.0, "rad");
  report.require(keyframes_between_closures <= 1000,
                 "visual.keyframes_between_closures must be <= 1000");
  report.require(closure_log_capacity >= 1 && closure_log_capacity <= 1000000,
                 "visual.closure_log_capacity must be in [1, 1000000]");
  report.require(stored_features <= 65535, "visual.stored_features must fit 16 bits");
  Status s = report.status();
  if (!s) return s;
  for (const Status& module : {perception.validate(), candidates.validate(), closure.validate()})
    if (!module) return module.with_context("visual");
  if (static_cast<std::size_t>(perception.features.max_features) > 65535)
    return Status::error("visual: perception.features.max_features must fit 16 bits");
  return Status::ok();
}

std::size_t VisualFrontEnd::bytes_required(const VisualOptions& options,
                                           const hal::StereoCameraInfo& camera,
                                           std::size_t keyframe_capacity) {
  const auto max_features =
      static_cast<std::size_t>(std::max(0, options.perception.features.max_features));
  algos::FeatureStoreOptions store;
  store.capacity_keyframes = options.store_capacity_keyframes;
  store.max_features = options.stored_features;
  return algos::KeyframePerception::bytes_required(options.perception, camera) +
         3 * algos::KeyframeFeatures::bytes_required(max_features) +
         algos::FeatureStore::bytes_required(store) +
         2 * algos::LoopClosureVerifier::bytes_required(options.closure, max_features) +
         options.store_capacity_keyframes * (sizeof(std::uint32_t) + sizeof(Pose2)) +
         keyframe_capacity * (sizeof(std::int32_t) + sizeof(double)) +
         max_features * sizeof(std::uint16_t) +
         options.closure_log_capacity * sizeof(VisualLoopClosure) +
         options.candidates.max_candidates * sizeof(algos::LoopCandidate);
}

Status VisualFrontEnd::reserve(const VisualOptions& options, const hal::StereoCameraInfo& camera,
                               std::size_t keyframe_capacity) {
  configured_ = false;
  if (Status s = options.validate(); !s) return s;
  options_ = options;
  camera_ = camera;
  const auto max_features = static_cast<std::size_t>(options.perception.features.max_features);
  if (options.enabled) {
    if (Status s = perception_.configure(options.perception, camera); !s)
      return s.with_context("visual front-end");
  }
  current_.reserve(max_features);
  compact_.reserve(std::min(max_features, options.stored_features));
  previous_.reserve(std::min(max_features, options.stored_features));
  have_previous_ = false;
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
  order_.reserve_capacity(max_features);
  closures_.reserve_capacity(options.closure_log_capacity);
  keyframes_since_closure_ = options.keyframes_between_closures;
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
  const double c = std::cos(mount.yaw), s = std::sin(mount.yaw);
  Eigen::Matrix3d adjoint;
  adjoint << c, -s, mount.y, s, c, -mount.x, 0.0, 0.0, 1.0;
  return adjoint;
}

std::uint64_t VisualFrontEnd::perceive(std::size_t index, const hal::StereoFrame* frame,
                                       double path_distance_m) {
  have_features_ = false;
  if (!configured_ || index != view_scores_.size()) return 0;
  path_distance_m_.push_back(path_distance_m);
  ++keyframes_since_closure_;
  if (!options_.enabled || frame == nullptr) {
    ++counters_.missing_frames;
    view_scores_.push_back(-1);
    return 0;
  }
  ++counters_.frames;
  const std::size_t view_score = perception_.process(*frame, current_);
  if (current_.check != algos::FrameCheck::ok) ++counters_.bad_frames;
  view_scores_.push_back(static_cast<std::int32_t>(view_score));
  have_features_ = current_.valid_points() >= options_.min_points_to_store;
  return static_cast<std::uint64_t>(frame->width_px) *
         static_cast<std::uint64_t>(std::max(0, frame->height_px));
}

VisualOdometry VisualFrontEnd::odometry(std::size_t index, const Pose2& wheel_delta,
                                        const Eigen::Matrix3d& wheel_covariance) {
  VisualOdometry out;
  out.delta = wheel_delta;
  out.covariance = wheel_covariance;
  if (!configured_ || !options_.visual_odometry_enabled) return out;
  out.outcome = VisualOdometryOutcome::no_previous;
  if (!have_features_ || !have_previous_ || previous_index_ + 1 != index) return out;
  const algos::LoopClosureResult result = verifier_.verify(previous_, current_);
  if (!result.accepted()) {
    out.outcome = VisualOdometryOutcome::not_verified;
    ++counters_.odometry_not_verified;
    return out;
  }
  const Pose2& mount = camera_.mount;
  const Pose2 visual = mount.compose(result.relative).compose(mount.inverse());
  const Eigen::Matrix3d adjoint = mount_adjoint(mount);
  Eigen::Matrix3d visual_covariance;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) visual_covariance(r, c) = result.covariance[r][c];
  visual_covariance =
      options_.odometry_covariance_scale * (adjoint * visual_covariance * adjoint.transpose());
  // Fusion in the parameters (x, y, yaw) of the delta: both are small motions measured in the
  // previous keyframe's frame, so the linear update is accurate.
  const Eigen::Vector3d wheel(wheel_delta.x, wheel_delta.y, wheel_delta.yaw);
  const Eigen::Vector3d difference(visual.x - wheel_delta.x, visual.y - wheel_delta.y,
                                   wrap_angle(visual.yaw - wheel_delta.yaw));
  const Eigen::Matrix3d sum = wheel_covariance + visual_covariance;
  const Eigen::LDLT<Eigen::Matrix3d> sum_ldlt(sum);
  if (sum_ldlt.info() != Eigen::Success) return out;
  out.chi2 = difference.dot(sum_ldlt.solve(difference));
  if (!(out.chi2 <= options_.odometry_consistency_chi2)) {
    out.outcome = VisualOdometryOutcome::inconsistent;
    ++counters_.odometry_inconsistent;
    return out;
  }
  const Eigen::Matrix3d gain = wheel_covariance * sum_ldlt.solve(Eigen::Matrix3d::Identity());
  const Eigen::Vector3d fused = wheel + gain * difference;
  out.delta = Pose2{fused.x(), fused.y(), wrap_angle(fused.z())};
  const Eigen::Matrix3d covariance = (Eigen::Matrix3d::Identity() - gain) * wheel_covariance;
  out.covariance = 0.5 * (covariance + covariance.transpose());
  out.outcome = VisualOdometryOutcome::fused;
  ++counters_.odometry_fused;
  return out;
}

std::uint64_t VisualFrontEnd::close_and_store(std::size_t index,
                                              const algos::KeyframeStore& keyframes,
                                              const algos::slam::PoseGraph& graph,
                                              LoopClosureSink& sink) {
  if (!configured_ || !have_features_ || index + 1 != view_scores_.size()) return 0;
  std::uint64_t work = 0;
  if (options_.loop_closure_enabled && index < graph.node_count())
    work += search_closure(index, keyframes, graph, sink);
  keep_best_points(current_, compact_);
  have_previous_ = previous_.copy_from(compact_);
  previous_index_ = index;
  if (store_.full()) {
    ++counters_.store_full;
    return work;
  }
  if (store_.add(static_cast<std::uint32_t>(index), compact_) == algos::StoreResult::stored) {
    slot_keyframe_.push_back(static_cast<std::uint32_t>(index));
    slot_poses_.push_back(Pose2{});
    ++counters_.stored;
  }
  return work;
}

std::uint64_t VisualFrontEnd::search_closure(std::size_t index,
                                             const algos::KeyframeStore& keyframes,
                                             const algos::slam::PoseGraph& graph,
                                             LoopClosureSink& sink) {
  if (keyframes_since_closure_ <= options_.keyframes_between_closures) return 0;
  // Slots are in keyframe order, so the eligible ones (far enough back along the path) are a
  // prefix.
  const double here_m = path_distance_m_[index];
  std::size_t eligible = 0;
  while (eligible < slot_keyframe_.size() &&
         here_m - path_distance_m_[slot_keyframe_[eligible]] >= options_.min_path_separation_m)
    ++eligible;
  if (eligible == 0) return 0;
  ++counters_.attempts;

  // Uncertainty of this keyframe: the odometry chain since the last loop closure, rotated from
  // the frame of that reference node into the map frame.
  std::int32_t reference = 0;
  Eigen::Matrix3d local;
  if (!algos::slam::covariance_since_last_loop_closure(graph, static_cast<std::int32_t>(index),
                                                       &reference, &local))
    return 0;
  const double reference_yaw = keyframes[static_cast<std::size_t>(reference)].pose.yaw;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  rotation.topLeftCorner<2, 2>() << std::cos(reference_yaw), -std::sin(reference_yaw),
      std::sin(reference_yaw), std::cos(reference_yaw);
  const Eigen::Matrix3d map_covariance = rotation * local * rotation.transpose();
  double covariance[3][3];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      covariance[r][c] = 0.5 * (map_covariance(r, c) + map_covariance(c, r));

  for (std::size_t slot = 0; slot < eligible; ++slot)
    slot_poses_[slot] = keyframes[slot_keyframe_[slot]].pose;
  const Pose2 here = keyframes[index].pose;
  const algos::LoopCandidateOutcome outcome = selector_.select(
      here, covariance, current_, store_, slot_poses_.data(), eligible, candidates_);
  std::uint64_t work = eligible + options_.candidates.max_appearance_checks * current_.size() *
                                      options_.stored_features;
  if (outcome != algos::LoopCandidateOutcome::found) return work;
  ++counters_.candidates_found;

  const Pose2& mount = camera_.mount;
  const Eigen::Matrix3d adjoint = mount_adjoint(mount);
  const std::size_t tries = std::min(candidates_.size(), options_.max_verifications);
  for (std::size_t k = 0; k < tries; ++k) {
    const std::size_t slot = candidates_[k].slot;
    const std::uint32_t from = slot_keyframe_[slot];
    ++counters_.verifications;
    const algos::LoopClosureResult result = verifier_.verify(store_.features(slot), current_);
    work += static_cast<std::uint64_t>(options_.closure.ransac_iterations) * result.matches;
    if (!result.accepted()) {
      ++counters_.rejected_geometry;
      continue;
    }
    // camera_from.between(camera_to) -> base_from.between(base_to).
    const Pose2 measurement = mount.compose(result.relative).compose(mount.inverse());
    Eigen::Matrix3d measurement_covariance;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) measurement_covariance(r, c) = result.covariance[r][c];
    measurement_covariance = adjoint * measurement_covariance * adjoint.transpose();
    if (!(std::sqrt(measurement_covariance(0, 0) + measurement_covariance(1, 1)) <=
          options_.max_closure_sigma_m) ||
        !(std::sqrt(measurement_covariance(2, 2)) <= options_.max_closure_sigma_rad)) {
      ++counters_.rejected_uncertain;
      continue;
    }

    // Consistency with the estimate: the prediction error, in the frame of `from`, under the
    // chain covariance (rotated into that frame) plus the measurement's.
    const Pose2 predicted = keyframes[from].pose.between(here);
    const Pose2 error = predicted.between(measurement);
    const double from_yaw = keyframes[from].pose.yaw;
    Eigen::Matrix3d to_from = Eigen::Matrix3d::Identity();
    to_from.topLeftCorner<2, 2>() << std::cos(from_yaw), std::sin(from_yaw), -std::sin(from_yaw),
        std::cos(from_yaw);
    Eigen::Matrix3d spread =
        to_from * map_covariance * to_from.transpose() + measurement_covariance;
    spread = 0.5 * (spread + spread.transpose());
    spread(0, 0) += options_.consistency_floor_m * options_.consistency_floor_m;
    spread(1, 1) += options_.consistency_floor_m * options_.consistency_floor_m;
    spread(2, 2) += options_.consistency_floor_rad * options_.consistency_floor_rad;
    const Eigen::Vector3d e(error.x, error.y, wrap_angle(error.yaw));
    const Eigen::LDLT<Eigen::Matrix3d> spread_ldlt(spread);
    const double chi2 = spread_ldlt.info() == Eigen::Success ? e.dot(spread_ldlt.solve(e)) : 1e300;
    if (!(chi2 <= options_.consistency_chi2)) {
      ++counters_.rejected_consistency;
      continue;
    }
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(options_.closure_covariance_scale *
                                            measurement_covariance);
    if (ldlt.info() != Eigen::Success) continue;
    const Eigen::Matrix3d information = ldlt.solve(Eigen::Matrix3d::Identity());
    VisualLoopClosure closure;
    closure.from = from;
    closure.to = static_cast<std::uint32_t>(index);
    closure.measurement = measurement;
    closure.matches = static_cast<std::uint32_t>(result.matches);
    closure.inliers = static_cast<std::uint32_t>(result.inliers);
    closure.added = sink.add_visual_loop_closure(from, index, measurement, information);
    ++counters_.accepted;
    if (!closures_.push_back(closure)) ++counters_.log_full;
    keyframes_since_closure_ = 0;
    break;
  }
  return work;
}

}  // namespace sae::engine
