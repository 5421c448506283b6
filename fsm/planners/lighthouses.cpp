#include "fsm/planners/lighthouses.hpp"

#include <cmath>

#include "hal/support/enum_name.hpp"

namespace sae::fsm {

namespace {
bool finite(const Pose2& p) { return std::isfinite(p.x) && std::isfinite(p.y); }
}  // namespace

const char* to_string(LighthouseAddResult result) {
  return enum_name(result, {"added", "added_fallback", "capacity_reached", "not_reserved"});
}

Status LighthouseOptions::validate() const {
  ValidationReport r("lighthouses");
  const auto whole = ValidationReport::Numbers::whole;
  r.require_range("max_lighthouses", max_lighthouses, 1, 4096, "", whole);
  r.require_range("max_keyframes_per_lighthouse", max_keyframes_per_lighthouse, 1, 4096, "", whole);
  r.require_range("max_connections", max_connections, 1, 65536, "", whole);
  return r.status();
}

std::size_t LighthouseRegistry::bytes_required(const LighthouseOptions& o) {
  return FixedVector<Lighthouse>::bytes_for(o.max_lighthouses) +
         FixedVector<std::uint32_t>::bytes_for(o.max_lighthouses * o.max_keyframes_per_lighthouse) +
         FixedVector<LighthouseConnection>::bytes_for(o.max_connections);
}

Status LighthouseRegistry::reserve(const LighthouseOptions& o) {
  const Status s = o.validate();
  if (!s) return s;
  options_ = o;
  lighthouses_.reserve_capacity(o.max_lighthouses);
  keyframe_ids_.reserve_capacity(o.max_lighthouses * o.max_keyframes_per_lighthouse);
  connections_.reserve_capacity(o.max_connections);
  reserved_ = true;
  return Status::ok();
}

void LighthouseRegistry::clear() {
  lighthouses_.clear();
  keyframe_ids_.clear();
  connections_.clear();
  connections_refused_ = 0;
  adds_refused_ = 0;
}

LighthouseAddResult LighthouseRegistry::add(const FixedVector<SnapshotKeyframe>& keyframes,
                                            std::int64_t after_id, Point2 fallback_position,
                                            double now_s, std::size_t* index) {
  if (!reserved_) return LighthouseAddResult::not_reserved;
  if (lighthouses_.full()) {
    ++adds_refused_;
    return LighthouseAddResult::capacity_reached;
  }
  Lighthouse l;
  l.id = static_cast<std::uint32_t>(lighthouses_.size());
  l.first_keyframe = keyframe_ids_.size();
  l.created_s = now_s;
  double sx = 0.0, sy = 0.0;
  for (const SnapshotKeyframe& k : keyframes) {
    if (static_cast<std::int64_t>(k.id) <= after_id || !finite(k.pose)) continue;
    if (l.keyframe_count >= options_.max_keyframes_per_lighthouse) {
      ++l.keyframes_dropped;
      continue;
    }
    keyframe_ids_.push_back(k.id);  // the pool holds max_keyframes_per_lighthouse per lighthouse
    ++l.keyframe_count;
    sx += k.pose.x;
    sy += k.pose.y;
  }
  if (l.keyframe_count > 0) {
    l.position = {sx / static_cast<double>(l.keyframe_count),
                  sy / static_cast<double>(l.keyframe_count)};
  } else {
    l.position = fallback_position;
  }
  lighthouses_.push_back(l);
  if (index != nullptr) *index = lighthouses_.size() - 1;
  return l.keyframe_count > 0 ? LighthouseAddResult::added : LighthouseAddResult::added_fallback;
}

std::int64_t find_keyframe(const FixedVector<SnapshotKeyframe>& keyframes, std::uint32_t id) {
  std::size_t lo = 0, hi = keyframes.size();
  while (lo < hi) {
    const std::size_t mid = lo + (hi - lo) / 2;
    if (keyframes[mid].id < id)
      lo = mid + 1;
    else
      hi = mid;
  }
  if (lo < keyframes.size() && keyframes[lo].id == id) return static_cast<std::int64_t>(lo);
  // Not found by bisection: the list may be unsorted (never from the engine; possible in tests).
  for (std::size_t i = 0; i < keyframes.size(); ++i)
    if (keyframes[i].id == id) return static_cast<std::int64_t>(i);
  return -1;
}

std::size_t LighthouseRegistry::refresh(const FixedVector<SnapshotKeyframe>& keyframes) {
  std::size_t lookups = 0;
  for (Lighthouse& l : lighthouses_) {
    double sx = 0.0, sy = 0.0;
    std::size_t found = 0;
    for (std::size_t k = 0; k < l.keyframe_count; ++k) {
      ++lookups;
      const std::int64_t i = find_keyframe(keyframes, keyframe_ids_[l.first_keyframe + k]);
      if (i < 0 || !finite(keyframes[static_cast<std::size_t>(i)].pose)) continue;
      sx += keyframes[static_cast<std::size_t>(i)].pose.x;
      sy += keyframes[static_cast<std::size_t>(i)].pose.y;
      ++found;
    }
    if (found > 0) l.position = {sx / static_cast<double>(found), sy / static_cast<double>(found)};
  }
  return lookups;
}

NearestLighthouse LighthouseRegistry::nearest(Point2 p, std::size_t exclude) const {
  NearestLighthouse best;
  for (std::size_t i = 0; i < lighthouses_.size(); ++i) {
    if (i == exclude) continue;
    const double d = distance(p, lighthouses_[i].position);
    if (!best.found || d < best.distance_m) {
      best.found = true;
      best.index = i;
      best.distance_m = d;
    }
  }
  return best;
}

bool LighthouseRegistry::any_within(Point2 p, double radius_m) const {
  for (const Lighthouse& l : lighthouses_)
    if (distance(p, l.position) <= radius_m) return true;
  return false;
}

bool LighthouseRegistry::connect(std::size_t from, std::size_t to, double now_s) {
  if (from >= lighthouses_.size() || to >= lighthouses_.size() || connections_.full()) {
    ++connections_refused_;
    return false;
  }
  connections_.push_back({lighthouses_[from].id, lighthouses_[to].id, now_s});
  return true;
}

bool LighthouseRegistry::reference_keyframe(std::size_t lighthouse, std::uint32_t& id) const {
  if (lighthouse >= lighthouses_.size() || lighthouses_[lighthouse].keyframe_count == 0)
    return false;
  id = keyframe_ids_[lighthouses_[lighthouse].first_keyframe];
  return true;
}

}  // namespace sae::fsm
