#pragma once
// LH-ALC decisions (paper III.B-C and the system design): when a lighthouse is created, when FE is
// preempted to revisit the closest lighthouse, and whether a loop closure followed a revisit. The
// mission executes the visits; this class only decides and keeps the books.
//
// Triggers, checked while FE runs, in this priority order:
//  1. view score: a keyframe that arrived during FE (id above the newest one seen when FE was
//     entered) scores above view_score_threshold and no lighthouse lies within
//     lighthouse_spacing_m of the keyframe's current pose -> create a lighthouse there. With the
//     snapshot's view_score = -1 (no visual front-end) this never fires: only home exists.
//  2. uncertainty: the snapshot's relative_position_variance_m2, measured against the reference
//     keyframe this planner asked for (uncertainty_reference_id must match), exceeds
//     uncertainty_threshold_m2. NaN (no SLAM back-end) never triggers. After a trigger it is
//     re-armed only when a snapshot shows the variance at or below uncertainty_rearm_fraction of
//     the threshold (hysteresis), and fires at most once per min_uncertainty_interval_s.
//  3. timer: the k-th ALC interval is gamma^k * T0 (k = ALC triggers so far), measured from the
//     mission start for k = 0 and from the previous ALC trigger (timer or uncertainty) after.
//     A deadline that passes while LH-ALC is busy fires on the next FE tick.
#include <cstddef>
#include <cstdint>

#include "fsm/planners/lighthouses.hpp"
#include "fsm/planners/world_snapshot.hpp"
#include "hal/support/settings_registry.hpp"
#include "hal/support/status.hpp"

namespace sae::fsm {

// LH-ALC's own parameters (paper III.B-C), part of SaeOptions, keys under sae.* by the paper's
// names. Defaults and the reason for each are in fsm/README.md ("SAE parameters").
struct LhAlcOptions {
  std::int32_t view_score_threshold = 450;  // features; a keyframe scoring above it qualifies
  double lighthouse_spacing_m = 5.0;        // no new lighthouse within this of an existing one
  double T0_s = 120.0;                      // first timer interval
  double gamma = 1.5;  // interval k is gamma^k * T0, measured from the previous ALC trigger
  double uncertainty_threshold_m2 = 0.5;  // relative position variance that triggers a revisit
  // After a trigger, re-armed once the variance falls to this fraction of the threshold.
  double uncertainty_rearm_fraction = 0.5;
  double min_uncertainty_interval_s = 60.0;  // uncertainty triggers at most this often
  double loop_closure_window_s = 10.0;  // a loop closure this soon after a revisit rotation counts

  Status validate() const;
  void declare_settings(SettingsScope scope);
};

enum class AlcTrigger : std::uint8_t { none, view_score, uncertainty, timer };
const char* to_string(AlcTrigger trigger);

struct AlcDecision {
  AlcTrigger trigger = AlcTrigger::none;
  std::uint32_t keyframe_id = 0;  // view_score: the keyframe that qualified
};

// What a rotation at a lighthouse was for (the loop-closure books are kept per kind).
enum class VisitKind : std::uint8_t {
  connect,
  alc_timer,
  alc_uncertainty,
  home_return,
  final_return
};

struct AlcStatistics {
  std::uint64_t timer = 0;               // revisits triggered by the timer
  std::uint64_t uncertainty = 0;         // revisits triggered by relative uncertainty
  std::uint64_t with_loop_closure = 0;   // ALC revisits followed by a loop closure
  std::uint64_t revisits_completed = 0;  // ALC revisits whose rotation finished
  std::uint64_t view_score_triggers = 0;
  std::uint64_t suppressed_by_spacing = 0;  // qualifying keyframes with a lighthouse too close
  std::uint64_t refused_capacity = 0;       // qualifying keyframes with the registry full
  std::uint64_t connect_visits = 0;
  std::uint64_t connect_with_loop_closure = 0;
  std::uint64_t home_visits = 0;  // return-home / final-return rotations
  std::uint64_t home_with_loop_closure = 0;
};

class LhAlcPlanner {
 public:
  void configure(const LhAlcOptions& options);
  // The timer origin (mission start).
  void start(double now_s);

  // Keyframes up to the snapshot's newest are "seen": only later ones can trigger a lighthouse.
  void mark_seen(const WorldSnapshot& snapshot);
  // One FE tick. `reference_id_valid` / `reference_id`: the uncertainty reference last requested.
  AlcDecision evaluate(const WorldSnapshot& snapshot, double now_s,
                       const LighthouseRegistry& lighthouses, bool reference_valid,
                       std::uint32_t reference_id);
  // The mission accepted a timer or uncertainty trigger: advances the schedule.
  void accept(AlcTrigger trigger, double now_s);
  double next_timer_deadline_s() const { return next_deadline_s_; }
  std::uint64_t alc_triggers() const { return triggers_; }

  // Loop-closure watch of one rotation at a lighthouse: began when the rotation was sent,
  // ended when it finished; resolved as soon as loop_closures exceeds the baseline, or as not
  // followed once loop_closure_window_s has passed after the end. A new watch resolves the old one.
  void begin_watch(VisitKind kind, std::size_t lighthouse, std::uint64_t loop_closures,
                   LighthouseRegistry& registry);
  void end_watch_rotation(double now_s);
  void update_watch(std::uint64_t loop_closures, double now_s, LighthouseRegistry& registry);
  // Resolves a pending watch now (mission end).
  void flush_watch(std::uint64_t loop_closures, LighthouseRegistry& registry);
  bool watch_pending() const { return watch_active_; }

  AlcStatistics& statistics() { return statistics_; }
  const AlcStatistics& statistics() const { return statistics_; }

 private:
  void resolve(bool followed, LighthouseRegistry& registry);

  LhAlcOptions options_;
  bool seen_any_ = false;
  std::uint32_t newest_seen_ = 0;
  double next_deadline_s_ = 0.0;
  double interval_s_ = 0.0;
  std::uint64_t triggers_ = 0;
  bool uncertainty_fired_ = false;
  bool uncertainty_armed_ = true;
  double last_uncertainty_s_ = 0.0;

  bool watch_active_ = false;
  VisitKind watch_kind_ = VisitKind::connect;
  std::size_t watch_lighthouse_ = 0;
  std::uint64_t watch_baseline_ = 0;
  bool watch_rotation_ended_ = false;
  double watch_deadline_s_ = 0.0;

  AlcStatistics statistics_;
};

}  // namespace sae::fsm
