#pragma once
// Relocalisation against a saved map, as the engine runs it: a keyframe's features are compared
// with every keyframe of the saved map by appearance alone (no pose prior: that is what makes it
// a relocalisation and not a loop closure), a window of saved keyframes per tick, and the best
// match of each window is verified geometrically. The first verified window ends the query; a
// query that has seen every saved keyframe without one fails. One query runs at a time.
#include <cstddef>
#include <cstdint>

#include "algos/perception/feature_store.hpp"
#include "algos/perception/keyframe_features.hpp"
#include "algos/perception/loop_closure.hpp"
#include "hal/core/fixed_vector.hpp"
#include "hal/core/pose2.hpp"
#include "hal/core/status.hpp"

namespace sae::engine {

struct RelocalisationOptions {
  std::size_t saved_keyframes_per_tick = 8;  // appearance work per tick (one window)
  std::size_t min_matches = 30;              // a window's best match must have this many
  // A verified transform this uncertain (1 sigma, base frame) is not used and the query goes on
  // to the next window. On aws_small_house (saved FE / SAE maps, 50 poses): no bound gave 12 / 16
  // correct and 2 / 1 wrong; this bound 13 / 14 correct and none wrong; the loop closures' own
  // bound (0.06 m, 0.03 rad) 10 / 11 correct and none wrong.
  double max_sigma_m = 0.10;
  double max_sigma_rad = 0.05;
  std::size_t event_log_capacity = 4096;  // relocalisations kept for reports

  Status validate() const;
};

struct RelocalisationEvent {
  std::uint32_t keyframe = 0;        // index of the live keyframe that relocalised
  std::uint32_t saved_keyframe = 0;  // id of the saved keyframe it matched
  Pose2 pose;                        // the live keyframe's base pose in the saved map frame
  std::uint32_t inliers = 0;
  double sigma_m = 0.0;    // 1 sigma of the pose's position (base frame), from the verifier
  double sigma_rad = 0.0;  // and of its heading
};

struct RelocalisationCounters {
  std::uint64_t queries = 0;
  std::uint64_t relocalised = 0;
  std::uint64_t failed = 0;
  std::uint64_t rejected_uncertain = 0;  // verified matches too uncertain to use (query went on)
  std::uint64_t log_full = 0;
};

class MapRelocaliser {
 public:
  static std::size_t bytes_required(const RelocalisationOptions& options, std::size_t max_features);
  Status reserve(const RelocalisationOptions& options, const algos::LoopClosureOptions& matching,
                 std::size_t max_features, const Pose2& camera_mount);

  bool busy() const { return busy_; }
  // Starts a query for live keyframe `keyframe` (its features are copied); false while busy.
  bool begin(std::uint32_t keyframe, const algos::KeyframeFeatures& features);
  // One window of the saved map. Returns the work units spent. `saved_poses[slot]`: the map pose
  // of saved slot `slot`'s keyframe; `saved_ids[slot]`: its id.
  std::uint64_t step(const algos::FeatureStore& saved, const Pose2* saved_poses);
  // The most work units one step() counts: one window of saved_keyframes_per_tick saved
  // keyframes against a query of at most `max_features` features.
  static std::uint64_t max_work_units_per_step(const RelocalisationOptions& options,
                                               std::size_t max_features) {
    return static_cast<std::uint64_t>(options.saved_keyframes_per_tick) * max_features;
  }

  const FixedVector<RelocalisationEvent>& events() const { return events_; }
  const RelocalisationCounters& counters() const { return counters_; }

 private:
  RelocalisationOptions options_;
  algos::Relocaliser relocaliser_;
  Pose2 mount_;
  bool configured_ = false;
  bool busy_ = false;
  std::uint32_t keyframe_ = 0;
  std::size_t next_slot_ = 0;
  algos::KeyframeFeatures query_;
  FixedVector<RelocalisationEvent> events_;
  RelocalisationCounters counters_;
};

}  // namespace sae::engine
