#pragma once
// Keyframes with the scan each was taken with, in fixed-capacity storage, so that the occupancy
// grid can be rebuilt from corrected poses after a loop closure (the grid itself is never corrected
// in place). A keyframe policy decides when the robot has moved or turned enough for a new one.
#include <cstddef>
#include <cstdint>

#include "algos/mapping/occupancy_grid.hpp"
#include "algos/mapping/scan.hpp"
#include "hal/clock.hpp"
#include "hal/support/fixed_vector.hpp"
#include "hal/support/settings_registry.hpp"

namespace sae::algos {

struct KeyframePolicyOptions {
  double distance_m = 0.30;     // travel since the last keyframe that makes a new one
  double angle_rad = 0.26;      // turn since the last keyframe that makes a new one (15 degrees)
  double max_interval_s = 0.0;  // 0: no time-based keyframes

  Status validate() const;
  // Its keys, under the scope its owner gives (hal/support/settings_registry.hpp).
  void declare_settings(SettingsScope scope);
};

struct KeyframeStoreOptions {
  std::size_t capacity = 8192;  // keyframes

  Status validate() const;
  // Its keys, under the scope its owner gives (hal/support/settings_registry.hpp).
  void declare_settings(SettingsScope scope);
};

// The mission phase a keyframe was taken in (Keyframe::phase, saved with the map): exploration's
// discovery (FE's whole exploration, SAE's LH-ALC + FE and its return home) or SAE's refinement
// (GGS and the final return); none for missions without phases (a route, a navigation) and for
// keyframes of maps saved before phases were recorded (saved-map format 2).
enum class KeyframePhase : std::uint8_t { none = 0, discovery = 1, refinement = 2 };
constexpr std::uint8_t kKeyframePhaseCount = 3;
const char* keyframe_phase_name(KeyframePhase phase);  // "none", "discovery", "refinement"

struct Keyframe {
  std::uint32_t id = 0;
  hal::TimeNs stamp_ns = 0;
  Pose2 pose;              // current best estimate, map frame (updated after optimisation)
  Pose2 odometry_pose;     // dead-reckoned pose when it was taken
  std::uint8_t phase = 0;  // a KeyframePhase
  std::uint32_t valid_beams = 0;
};

class KeyframeStore {
 public:
  static std::size_t bytes_required(const KeyframeStoreOptions& options, std::size_t beams);
  Status reserve(const KeyframeStoreOptions& options, std::size_t beams);

  // Adds a keyframe with a copy of its scan; false when the store is full (a defined outcome the
  // caller counts).
  bool add(const Keyframe& keyframe, const float* ranges_m);

  std::size_t size() const { return keyframes_.size(); }
  std::size_t capacity() const { return keyframes_.capacity(); }
  bool full() const { return keyframes_.full(); }
  std::size_t beams() const { return beams_; }
  const Keyframe& operator[](std::size_t i) const { return keyframes_[i]; }
  Keyframe& operator[](std::size_t i) { return keyframes_[i]; }
  const Keyframe& back() const { return keyframes_.back(); }
  const float* ranges(std::size_t i) const { return ranges_.data() + i * beams_; }

 private:
  FixedVector<Keyframe> keyframes_;
  FixedVector<float> ranges_;
  std::size_t beams_ = 0;
};

class KeyframePolicy {
 public:
  Status configure(const KeyframePolicyOptions& options);
  // True when a keyframe should be taken at `pose` (always true for the first one).
  bool due(const Pose2& pose, hal::TimeNs now_ns) const;
  void taken(const Pose2& pose, hal::TimeNs now_ns);

 private:
  KeyframePolicyOptions options_;
  bool have_last_ = false;
  Pose2 last_pose_;
  hal::TimeNs last_ns_ = 0;
};

// Rebuilds a grid from keyframe scans at their current poses, a slice at a time so that it fits the
// tick budget: begin(), then step() until it returns true, then the target holds the rebuilt map.
class GridRebuilder {
 public:
  void begin(OccupancyGrid& target);
  // Integrates up to `max_keyframes`; returns true when every keyframe is in. Work units (cells
  // updated) are added to `work_units`.
  bool step(OccupancyGrid& target, const KeyframeStore& keyframes, const ScanGeometry& geometry,
            std::size_t max_keyframes, std::size_t& work_units);
  bool active() const { return active_; }

 private:
  std::size_t next_ = 0;
  bool active_ = false;
};

}  // namespace sae::algos
