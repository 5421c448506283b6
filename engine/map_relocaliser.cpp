#include "engine/map_relocaliser.hpp"

#include <Eigen/Core>
#include <cmath>

#include "engine/visual_frontend.hpp"

namespace sae::engine {

Status RelocalisationOptions::validate() const {
  ValidationReport report("relocalisation");
  report.require(saved_keyframes_per_tick >= 1 && saved_keyframes_per_tick <= 4096,
                 "relocalisation.saved_keyframes_per_tick must be in [1, 4096]");
  report.require(min_matches >= 3, "relocalisation.min_matches must be >= 3");
  report.require_range("relocalisation.max_sigma_m", max_sigma_m, 1e-4, 10.0, "m");
  report.require_range("relocalisation.max_sigma_rad", max_sigma_rad, 1e-4, 3.2, "rad");
  report.require(event_log_capacity >= 1 && event_log_capacity <= 1000000,
                 "relocalisation.event_log_capacity must be in [1, 1000000]");
  return report.status();
}

std::size_t MapRelocaliser::bytes_required(const RelocalisationOptions& options,
                                           std::size_t max_features) {
  return algos::KeyframeFeatures::bytes_required(max_features) +
         algos::LoopClosureVerifier::bytes_required(algos::LoopClosureOptions{}, max_features) +
         options.event_log_capacity * sizeof(RelocalisationEvent);
}

Status MapRelocaliser::reserve(const RelocalisationOptions& options,
                               const algos::LoopClosureOptions& matching, std::size_t max_features,
                               const Pose2& camera_mount) {
  configured_ = false;
  if (Status s = options.validate(); !s) return s;
  options_ = options;
  algos::LoopCandidateOptions window;
  window.max_appearance_checks = options.saved_keyframes_per_tick;
  window.min_matches = options.min_matches;
  if (Status s = relocaliser_.configure(window, matching, max_features); !s)
    return s.with_context("relocalisation");
  query_.reserve(max_features);
  events_.reserve_capacity(options.event_log_capacity);
  mount_ = camera_mount;
  busy_ = false;
  counters_ = RelocalisationCounters{};
  configured_ = true;
  return Status::ok();
}

bool MapRelocaliser::begin(std::uint32_t keyframe, const algos::KeyframeFeatures& features) {
  if (!configured_ || busy_ || !query_.copy_from(features)) return false;
  keyframe_ = keyframe;
  next_slot_ = 0;
  busy_ = true;
  ++counters_.queries;
  return true;
}

std::uint64_t MapRelocaliser::step(const algos::FeatureStore& saved, const Pose2* saved_poses) {
  if (!busy_) return 0;
  if (saved.size() == 0) {
    busy_ = false;
    ++counters_.failed;
    return 0;
  }
  const algos::RelocalisationResult result = relocaliser_.relocalise(query_, saved, next_slot_);
  const std::uint64_t work = options_.saved_keyframes_per_tick * query_.size();
  bool usable = result.found;
  double sigma_m = 0.0, sigma_rad = 0.0;
  if (usable) {
    Eigen::Matrix3d covariance;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) covariance(r, c) = result.closure.covariance[r][c];
    const Eigen::Matrix3d adjoint = mount_adjoint(mount_);
    covariance = adjoint * covariance * adjoint.transpose();
    sigma_m = std::sqrt(covariance(0, 0) + covariance(1, 1));
    sigma_rad = std::sqrt(covariance(2, 2));
    usable = sigma_m <= options_.max_sigma_m && sigma_rad <= options_.max_sigma_rad;
    if (!usable) ++counters_.rejected_uncertain;
  }
  if (usable) {
    // Saved keyframe base -> its camera -> the query camera -> the query base.
    RelocalisationEvent event;
    event.keyframe = keyframe_;
    event.saved_keyframe = saved.keyframe_id(result.slot);
    event.pose = saved_poses[result.slot]
                     .compose(mount_)
                     .compose(result.closure.relative)
                     .compose(mount_.inverse());
    event.inliers = static_cast<std::uint32_t>(result.closure.inliers);
    event.sigma_m = sigma_m;
    event.sigma_rad = sigma_rad;
    if (!events_.push_back(event)) ++counters_.log_full;
    ++counters_.relocalised;
    busy_ = false;
    return work;
  }
  next_slot_ = result.next_slot;
  if (next_slot_ == 0) {
    busy_ = false;
    ++counters_.failed;
  }
  return work;
}

}  // namespace sae::engine
