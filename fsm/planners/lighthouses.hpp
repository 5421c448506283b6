#pragma once
// The lighthouse registry: each lighthouse is the set of keyframes taken during one in-place
// rotation (paper III.B). Its position is the mean of its keyframes' CURRENT poses, recomputed
// from every snapshot (refresh()), so loop closures that move the keyframes move the lighthouse.
// Fixed capacity: lighthouses, keyframe ids per lighthouse and connections are bounded by
// LighthouseOptions; add() and connect() report capacity as a result value.
#include <cstddef>
#include <cstdint>

#include "fsm/planners/world_snapshot.hpp"
#include "hal/support/fixed_vector.hpp"
#include "hal/support/pose2.hpp"
#include "hal/support/status.hpp"

namespace sae::fsm {

struct LighthouseOptions {
  std::size_t max_lighthouses = 64;
  std::size_t max_keyframes_per_lighthouse = 64;
  std::size_t max_connections = 128;

  Status validate() const;
};

struct Lighthouse {
  std::uint32_t id = 0;            // 0 = home (the first one), then 1, 2, ...
  Point2 position;                 // mean of its keyframes' current poses (or the fallback)
  std::size_t first_keyframe = 0;  // into the registry's keyframe id pool
  std::size_t keyframe_count = 0;
  std::size_t keyframes_dropped = 0;  // rotation keyframes beyond max_keyframes_per_lighthouse
  double created_s = 0.0;
  std::uint32_t revisits = 0;                    // visits with a rotation after creation
  std::uint32_t revisits_with_loop_closure = 0;  // ... followed by a loop closure
};

struct LighthouseConnection {
  std::uint32_t from = 0;  // the newer lighthouse
  std::uint32_t to = 0;    // the earlier one it was connected to
  double created_s = 0.0;
};

enum class LighthouseAddResult : std::uint8_t {
  added,             // with at least one keyframe
  added_fallback,    // no keyframe was taken during the rotation: placed at the fallback position
  capacity_reached,  // max_lighthouses reached; nothing added
  not_reserved,
};
const char* to_string(LighthouseAddResult result);

struct NearestLighthouse {
  bool found = false;
  std::size_t index = 0;
  double distance_m = 0.0;
};

class LighthouseRegistry {
 public:
  static std::size_t bytes_required(const LighthouseOptions& options);
  Status reserve(const LighthouseOptions& options);
  void clear();

  // Adds a lighthouse made of the snapshot keyframes whose id is greater than `after_id` (all of
  // them when `after_id` is negative), in list order. Non-finite poses are not used.
  LighthouseAddResult add(const FixedVector<SnapshotKeyframe>& keyframes, std::int64_t after_id,
                          Point2 fallback_position, double now_s, std::size_t* index = nullptr);
  // Recomputes every position from the keyframes' current poses. Keyframes missing from the list
  // are left out; a lighthouse with none found keeps its last position. Returns the lookups made.
  std::size_t refresh(const FixedVector<SnapshotKeyframe>& keyframes);

  // Euclidean nearest lighthouse to `p` (ties: the lower index). `exclude` skips one index.
  NearestLighthouse nearest(Point2 p, std::size_t exclude = static_cast<std::size_t>(-1)) const;
  bool any_within(Point2 p, double radius_m) const;

  // Records that `from` was connected to `to` by a visit; false when the capacity is reached.
  bool connect(std::size_t from, std::size_t to, double now_s);
  void record_revisit(std::size_t index) { ++lighthouses_[index].revisits; }
  void record_revisit_loop_closure(std::size_t index) {
    ++lighthouses_[index].revisits_with_loop_closure;
  }

  std::size_t size() const { return lighthouses_.size(); }
  bool empty() const { return lighthouses_.empty(); }
  bool full() const { return lighthouses_.full(); }
  const Lighthouse& operator[](std::size_t i) const { return lighthouses_[i]; }
  std::uint32_t keyframe_id(std::size_t lighthouse, std::size_t k) const {
    return keyframe_ids_[lighthouses_[lighthouse].first_keyframe + k];
  }
  // The keyframe the engine measures relative uncertainty against (its first keyframe).
  bool reference_keyframe(std::size_t lighthouse, std::uint32_t& id) const;
  const FixedVector<LighthouseConnection>& connections() const { return connections_; }
  std::uint64_t connections_refused() const { return connections_refused_; }
  std::uint64_t adds_refused() const { return adds_refused_; }

 private:
  LighthouseOptions options_;
  bool reserved_ = false;
  FixedVector<Lighthouse> lighthouses_;
  FixedVector<std::uint32_t> keyframe_ids_;
  FixedVector<LighthouseConnection> connections_;
  std::uint64_t connections_refused_ = 0;
  std::uint64_t adds_refused_ = 0;
};

// Index of the snapshot keyframe with this id: binary search when the list is sorted by id (as
// the engine fills it), else -1. Unsorted lists fall back to a linear scan.
std::int64_t find_keyframe(const FixedVector<SnapshotKeyframe>& keyframes, std::uint32_t id);

}  // namespace sae::fsm
