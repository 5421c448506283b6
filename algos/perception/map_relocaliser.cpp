#include "algos/perception/map_relocaliser.hpp"

#include <Eigen/Core>
#include <cmath>

#include "algos/perception/visual_frontend.hpp"
#include "hal/support/declared_ranges.hpp"

namespace sae::algos {

Status RelocalisationOptions::validate() const {
  ValidationReport report("relocalisation");
  constexpr auto whole = ValidationReport::Numbers::whole;  // counts
  check_declared_ranges(*this, report, "relocalisation");
  // Not a key.
  report.require_range("relocalisation.event_log_capacity", event_log_capacity, 1, 1000000, "",
                       whole);
  return report.status();
}

std::size_t MapRelocaliser::bytes_required(const RelocalisationOptions& options,
                                           std::size_t max_features) {
  return algos::KeyframeFeatures::bytes_required(max_features) +
         algos::LoopClosureVerifier::bytes_required(algos::LoopClosureOptions{}, max_features) +
         options.event_log_capacity * sizeof(RelocalisationEvent) +
         options.prior_candidates * (sizeof(std::uint32_t) + sizeof(double));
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
  candidates_.reserve_capacity(options.prior_candidates);
  candidate_scores_.reserve_capacity(options.prior_candidates);
  mount_ = camera_mount;
  busy_ = false;
  guided_ = false;
  sweeping_ = false;
  sweep_remaining_ = 0;
  sweep_cursor_ = 0;
  lost_ = false;
  failed_guided_in_row_ = 0;
  pending_work_ = 0;
  counters_ = RelocalisationCounters{};
  configured_ = true;
  return Status::ok();
}

bool MapRelocaliser::begin(std::uint32_t keyframe, const algos::KeyframeFeatures& features) {
  if (!configured_ || busy_ || !query_.copy_from(features)) return false;
  keyframe_ = keyframe;
  next_slot_ = 0;
  busy_ = true;
  guided_ = false;
  sweeping_ = false;
  ++counters_.queries;
  ++counters_.full_queries;
  return true;
}

bool MapRelocaliser::begin(std::uint32_t keyframe, const algos::KeyframeFeatures& features,
                           const Pose2& predicted, const algos::FeatureStore& saved,
                           const Pose2* saved_poses) {
  if (!options_.guided_search) return begin(keyframe, features);
  if (!configured_ || busy_ || !query_.copy_from(features)) return false;
  // The nearest saved keyframes facing the same way, by position plus a metre per radian of
  // heading; a bounded insertion into the sorted list (ties keep the lower slot: deterministic).
  candidates_.clear();
  candidate_scores_.clear();
  for (std::size_t slot = 0; slot < saved.size(); ++slot) {
    const Pose2& p = saved_poses[slot];
    const double d = length(p.x - predicted.x, p.y - predicted.y);
    const double dyaw = std::fabs(wrap_angle(p.yaw - predicted.yaw));
    if (d > options_.prior_radius_m || dyaw > options_.prior_max_yaw_rad) continue;
    const double score = d + dyaw;
    std::size_t at = candidates_.size();
    while (at > 0 && candidate_scores_[at - 1] > score) --at;
    if (at >= options_.prior_candidates) continue;
    if (candidates_.size() < options_.prior_candidates) {
      candidates_.push_back(0);
      candidate_scores_.push_back(0.0);
    }
    for (std::size_t i = candidates_.size() - 1; i > at; --i) {
      candidates_[i] = candidates_[i - 1];
      candidate_scores_[i] = candidate_scores_[i - 1];
    }
    candidates_[at] = static_cast<std::uint32_t>(slot);
    candidate_scores_[at] = score;
  }
  pending_work_ += saved.size();
  keyframe_ = keyframe;
  next_slot_ = 0;
  predicted_ = predicted;
  guided_ = true;
  sweeping_ = false;
  sweep_remaining_ = lost_ ? options_.lost_sweep_slots : 0;
  busy_ = true;
  ++counters_.queries;
  if (lost_)
    ++counters_.lost_queries;
  else
    ++counters_.guided_queries;
  return true;
}

std::uint64_t MapRelocaliser::step(const algos::FeatureStore& saved, const Pose2* saved_poses) {
  if (!busy_) return 0;
  std::uint64_t work = pending_work_;
  pending_work_ = 0;
  if (saved.size() == 0) {
    finish(false);
    return work;
  }
  if (guided_ && !sweeping_ && candidates_.size() == 0) {
    if (sweep_remaining_ == 0) {
      finish(false);
      return work;
    }
    sweeping_ = true;
  }
  if (sweep_cursor_ >= saved.size()) sweep_cursor_ = 0;
  const algos::RelocalisationResult result =
      sweeping_ ? relocaliser_.relocalise(query_, saved, sweep_cursor_)
      : guided_ ? relocaliser_.relocalise_listed(query_, saved, candidates_.data(),
                                                 candidates_.size(), next_slot_)
                : relocaliser_.relocalise(query_, saved, next_slot_);
  work += options_.saved_keyframes_per_tick * query_.size();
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
  RelocalisationEvent event;
  if (usable) {
    // Saved keyframe base -> its camera -> the query camera -> the query base.
    event.keyframe = keyframe_;
    event.saved_keyframe = saved.keyframe_id(result.slot);
    event.pose = saved_poses[result.slot]
                     .compose(mount_)
                     .compose(result.closure.relative)
                     .compose(mount_.inverse());
    event.inliers = static_cast<std::uint32_t>(result.closure.inliers);
    event.sigma_m = sigma_m;
    event.sigma_rad = sigma_rad;
    if (guided_ && !sweeping_ &&
        length(event.pose.x - predicted_.x, event.pose.y - predicted_.y) >
            options_.prior_radius_m) {
      ++counters_.rejected_far_from_prior;
      usable = false;
    }
  }
  if (usable) {
    if (!events_.push_back(event)) ++counters_.log_full;
    last_event_ = event;
    ++counters_.relocalised;
    finish(true);
    return work;
  }
  if (sweeping_) {
    sweep_cursor_ = result.next_slot;
    const std::size_t window = options_.saved_keyframes_per_tick;
    sweep_remaining_ = sweep_remaining_ > window ? sweep_remaining_ - window : 0;
    if (sweep_remaining_ == 0) finish(false);
    return work;
  }
  next_slot_ = result.next_slot;
  if (next_slot_ == 0) {
    if (guided_ && sweep_remaining_ > 0)
      sweeping_ = true;  // a lost query: on through the map in the next ticks
    else
      finish(false);
  }
  return work;
}

void MapRelocaliser::finish(bool relocalised) {
  busy_ = false;
  sweeping_ = false;
  if (!relocalised) ++counters_.failed;
  if (!options_.guided_search) return;
  if (relocalised) {
    lost_ = false;
    failed_guided_in_row_ = 0;
    return;
  }
  if (guided_ && ++failed_guided_in_row_ >= options_.lost_after_failed_queries && !lost_) {
    lost_ = true;
    ++counters_.lost_episodes;
  }
}

void RelocalisationOptions::declare_settings(SettingsScope scope) {
  scope.count("saved_keyframes_per_tick", saved_keyframes_per_tick, "keyframes per tick",
              {1, 4096});
  scope.real("max_sigma_m", max_sigma_m, "m", {1e-4, 10.0});
  scope.real("max_sigma_rad", max_sigma_rad, "rad", {1e-4, 3.2});
  scope.count("min_matches", min_matches, "matches", Range::at_least(3));
  scope.flag("guided_search", guided_search);
  scope.real("prior_radius_m", prior_radius_m, "m", {0.1, 100.0});
  scope.real("prior_max_yaw_rad", prior_max_yaw_rad, "rad", {0.0, 3.2});
  scope.count("prior_candidates", prior_candidates, "keyframes", {1, 4096});
  scope.count("lost_after_failed_queries", lost_after_failed_queries, "queries", {1, 100000});
  scope.count("lost_sweep_slots", lost_sweep_slots, "slots", {0, 1000000});
  scope.flag("correct_pose", correct_pose);
}

}  // namespace sae::algos
