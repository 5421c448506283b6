#include "algos/mapping/keyframe_store.hpp"

#include <algorithm>
#include <cmath>

#include "hal/support/declared_ranges.hpp"
#include "hal/support/enum_name.hpp"

namespace sae::algos {

const char* keyframe_phase_name(KeyframePhase phase) {
  return enum_name(phase, {"none", "discovery", "refinement"}, "none");
}

Status KeyframePolicyOptions::validate() const {
  ValidationReport report("keyframe policy");
  check_declared_ranges(*this, report, "");
  return report.status();
}

Status KeyframeStoreOptions::validate() const {
  ValidationReport report("keyframe store");
  check_declared_ranges(*this, report, "");
  return report.status();
}

std::size_t KeyframeStore::bytes_required(const KeyframeStoreOptions& options, std::size_t beams) {
  return options.capacity * (sizeof(Keyframe) + beams * sizeof(float));
}

Status KeyframeStore::reserve(const KeyframeStoreOptions& options, std::size_t beams) {
  const Status valid = options.validate();
  if (!valid) return valid;
  if (beams == 0) return Status::error("keyframe store: scans need at least one beam");
  beams_ = beams;
  keyframes_.reserve_capacity(options.capacity);
  ranges_.reserve_capacity(options.capacity * beams);
  return Status::ok();
}

bool KeyframeStore::add(const Keyframe& keyframe, const float* ranges_m) {
  if (keyframes_.full()) return false;
  keyframes_.push_back(keyframe);
  for (std::size_t b = 0; b < beams_; ++b) ranges_.push_back(ranges_m[b]);
  return true;
}

Status KeyframePolicy::configure(const KeyframePolicyOptions& options) {
  const Status valid = options.validate();
  if (!valid) return valid;
  options_ = options;
  have_last_ = false;
  return Status::ok();
}

bool KeyframePolicy::due(const Pose2& pose, hal::TimeNs now_ns) const {
  if (!have_last_) return true;
  if (sae::length(pose.x - last_pose_.x, pose.y - last_pose_.y) >= options_.distance_m) return true;
  if (std::fabs(wrap_angle(pose.yaw - last_pose_.yaw)) >= options_.angle_rad) return true;
  if (options_.max_interval_s > 0.0 &&
      hal::to_seconds(now_ns - last_ns_) >= options_.max_interval_s)
    return true;
  return false;
}

void KeyframePolicy::taken(const Pose2& pose, hal::TimeNs now_ns) {
  have_last_ = true;
  last_pose_ = pose;
  last_ns_ = now_ns;
}

void GridRebuilder::begin(OccupancyGrid& target) {
  target.clear();
  next_ = 0;
  active_ = true;
}

bool GridRebuilder::step(OccupancyGrid& target, const KeyframeStore& keyframes,
                         const ScanGeometry& geometry, std::size_t max_keyframes,
                         std::size_t& work_units) {
  if (!active_) return true;
  const std::size_t end = std::min(keyframes.size(), next_ + max_keyframes);
  for (; next_ < end; ++next_)
    work_units += integrate_scan(target, geometry, keyframes[next_].pose, keyframes.ranges(next_));
  if (next_ >= keyframes.size()) active_ = false;
  return !active_;
}

void KeyframePolicyOptions::declare_settings(SettingsScope scope) {
  scope.real("distance_m", distance_m, "m", {0.01, 10.0});
  scope.real("angle_rad", angle_rad, "rad", {0.01, kPi});
  scope.real("max_interval_s", max_interval_s, "s", {0.0, 3600.0});
}

void KeyframeStoreOptions::declare_settings(SettingsScope scope) {
  scope.count("capacity", capacity, "keyframes", {2, 1000000});
}

}  // namespace sae::algos
