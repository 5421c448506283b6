#pragma once
// Relocalisation against a saved map, as the engine runs it: a keyframe's features are compared
// with every keyframe of the saved map by appearance alone (no pose prior: that is what makes it
// a relocalisation and not a loop closure), a window of saved keyframes per tick, and the best
// match of each window is verified geometrically. The first verified window ends the query; a
// query that has seen every saved keyframe without one fails. One query runs at a time.
//
// Guided search (navigation on the saved map, issue 15): a query given the keyframe's predicted
// pose looks first at the saved keyframes near it (within prior_radius_m and prior_max_yaw_rad,
// nearest first, at most prior_candidates), and a pose it finds farther than prior_radius_m from
// the prediction is refused (counted); the full search by appearance alone runs only when the
// robot is lost: lost_after_failed_queries guided queries in a row without a relocalisation. A
// lost query looks near the prediction first, then sweeps on through the whole map from where the
// previous lost query stopped, lost_sweep_slots saved keyframes each (so that every keyframe is
// still queried, and the sweeps of successive keyframes cover the whole map). A relocalisation
// ends the lost state. A query without a prior (begin() without one) is a full search.
#include <cstddef>
#include <cstdint>

#include "algos/perception/feature_store.hpp"
#include "algos/perception/keyframe_features.hpp"
#include "algos/perception/loop_closure.hpp"
#include "hal/support/fixed_vector.hpp"
#include "hal/support/pose2.hpp"
#include "hal/support/settings_registry.hpp"
#include "hal/support/status.hpp"

namespace sae::algos {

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
  // Guided search (the header). 2.5 m / 1.0 rad: a narrow camera shares little of a view turned
  // by more than ~60 degrees, and 2.5 m is several times the drift between relocalisations; 24
  // candidates are 3 windows (0.3 s at 10 Hz), so a query ends before the next keyframe.
  bool guided_search = false;
  double prior_radius_m = 2.5;
  double prior_max_yaw_rad = 1.0;
  std::size_t prior_candidates = 24;
  std::size_t lost_after_failed_queries = 6;
  // 96 saved keyframes are 12 windows: a lost query ends in about 1.5 s at 10 Hz, near the
  // keyframe interval while driving, and the sweeps cover a 1000-keyframe map every ~11 keyframes.
  std::size_t lost_sweep_slots = 96;
  // The engine corrects the live pose with each relocalisation (as a loop closure does).
  bool correct_pose = false;

  Status validate() const;
  // Its keys, under the scope its owner gives (hal/support/settings_registry.hpp).
  void declare_settings(SettingsScope scope);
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
  std::uint64_t guided_queries = 0;  // queries that searched near the predicted pose
  std::uint64_t full_queries = 0;    // full searches without a prior
  std::uint64_t lost_queries = 0;    // guided queries with a sweep (the robot was lost)
  std::uint64_t rejected_far_from_prior = 0;
  std::uint64_t lost_episodes = 0;  // times the robot became lost
};

class MapRelocaliser {
 public:
  static std::size_t bytes_required(const RelocalisationOptions& options, std::size_t max_features);
  Status reserve(const RelocalisationOptions& options, const algos::LoopClosureOptions& matching,
                 std::size_t max_features, const Pose2& camera_mount);

  bool busy() const { return busy_; }
  // Starts a query for live keyframe `keyframe` (its features are copied); false while busy.
  bool begin(std::uint32_t keyframe, const algos::KeyframeFeatures& features);
  // The same with the keyframe's predicted pose (map frame): a guided query unless lost (the
  // header). `saved_poses` as for step(); the candidate selection is one pass over the saved
  // keyframes, charged to the next step().
  bool begin(std::uint32_t keyframe, const algos::KeyframeFeatures& features,
             const Pose2& predicted, const algos::FeatureStore& saved, const Pose2* saved_poses);
  // True after lost_after_failed_queries guided failures in a row, until a relocalisation.
  bool lost() const { return lost_; }
  // The query under way searches the candidates near the prediction.
  bool guided() const { return guided_; }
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
  // The newest relocalisation (kept also when the event log is full).
  const RelocalisationEvent& last_event() const { return last_event_; }
  const RelocalisationCounters& counters() const { return counters_; }

 private:
  void finish(bool relocalised);

  RelocalisationOptions options_;
  algos::Relocaliser relocaliser_;
  Pose2 mount_;
  bool configured_ = false;
  bool busy_ = false;
  std::uint32_t keyframe_ = 0;
  std::size_t next_slot_ = 0;
  bool guided_ = false;
  bool sweeping_ = false;  // a lost query past its candidates, sweeping the map
  std::size_t sweep_remaining_ = 0;
  std::size_t sweep_cursor_ = 0;  // where the next sweep starts
  bool lost_ = false;
  std::size_t failed_guided_in_row_ = 0;
  Pose2 predicted_;
  std::uint64_t pending_work_ = 0;
  FixedVector<std::uint32_t> candidates_;  // guided query: saved slots, nearest first
  FixedVector<double> candidate_scores_;
  algos::KeyframeFeatures query_;
  FixedVector<RelocalisationEvent> events_;
  RelocalisationEvent last_event_;
  RelocalisationCounters counters_;
};

}  // namespace sae::algos
