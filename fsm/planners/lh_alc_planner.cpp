#include "fsm/planners/lh_alc_planner.hpp"

#include <cmath>

#include "hal/support/declared_ranges.hpp"
#include "hal/support/enum_name.hpp"

namespace sae::fsm {

const char* to_string(AlcTrigger trigger) {
  return enum_name(trigger, {"none", "view_score", "uncertainty", "timer"});
}

Status LhAlcOptions::validate() const {
  ValidationReport r("lh-alc");
  // Written out rather than declared as a range: the message says why -1 is refused.
  r.require(view_score_threshold >= 0,
            "view_score_threshold must be >= 0 features (-1 is the "
            "'not scored' marker of the snapshot)");
  check_declared_ranges(*this, r, "");
  r.require_range("uncertainty_rearm_fraction", uncertainty_rearm_fraction, 0.0, 1.0,
                  "(fraction)");  // not a key
  return r.status();
}

void LhAlcOptions::declare_settings(SettingsScope scope) {
  scope.integer("view_score_threshold", view_score_threshold, "features");  // >= 0: validate()
  scope.real("lighthouse_spacing_m", lighthouse_spacing_m, "m", {0.1, 100.0});
  scope.real("T0_s", T0_s, "s", {1.0, 1e6});
  scope.real("gamma", gamma, "factor", {1.0, 10.0});
  scope.real("uncertainty_threshold_m2", uncertainty_threshold_m2, "m^2", Range::positive());
  scope.real("min_uncertainty_interval_s", min_uncertainty_interval_s, "s", {0.0, 1e6});
  scope.real("loop_closure_window_s", loop_closure_window_s, "s", {0.0, 600.0});
}

void LhAlcPlanner::configure(const LhAlcOptions& options) {
  *this = LhAlcPlanner{};  // start-up only (the options hold no heap storage)
  options_ = options;
}

void LhAlcPlanner::start(double now_s) {
  interval_s_ = options_.T0_s;
  next_deadline_s_ = now_s + interval_s_;
}

void LhAlcPlanner::mark_seen(const WorldSnapshot& snapshot) {
  for (const SnapshotKeyframe& k : snapshot.keyframes)
    if (!seen_any_ || k.id > newest_seen_) {
      seen_any_ = true;
      newest_seen_ = k.id;
    }
}

AlcDecision LhAlcPlanner::evaluate(const WorldSnapshot& snapshot, double now_s,
                                   const LighthouseRegistry& lighthouses, bool reference_valid,
                                   std::uint32_t reference_id) {
  AlcDecision decision;
  // 1. View score of keyframes that arrived during FE (newest last in the engine's list).
  bool qualified = false;
  for (const SnapshotKeyframe& k : snapshot.keyframes) {
    if (seen_any_ && k.id <= newest_seen_) continue;
    // Scores arrive in keyframe order a few ticks late: this one and the later ones are looked
    // at on a later snapshot.
    if (k.view_score == kViewScorePending) break;
    seen_any_ = true;
    newest_seen_ = k.id;
    if (qualified || k.view_score <= options_.view_score_threshold) continue;
    if (!std::isfinite(k.pose.x) || !std::isfinite(k.pose.y)) continue;
    if (lighthouses.any_within(k.pose.position(), options_.lighthouse_spacing_m)) {
      ++statistics_.suppressed_by_spacing;
      continue;
    }
    if (lighthouses.full()) {
      ++statistics_.refused_capacity;
      continue;
    }
    qualified = true;
    decision.keyframe_id = k.id;
  }
  if (qualified) {
    ++statistics_.view_score_triggers;
    decision.trigger = AlcTrigger::view_score;
    return decision;
  }
  if (lighthouses.empty()) return decision;  // nothing to revisit
  // 2. Relative uncertainty against the reference this planner asked for.
  const double variance = snapshot.relative_position_variance_m2;
  const bool measured = reference_valid && snapshot.uncertainty_reference_id == reference_id &&
                        std::isfinite(variance) && variance >= 0.0;
  // Re-armed only once the variance has fallen to uncertainty_rearm_fraction of the threshold (a
  // loop closure or the revisit lowered it): a revisit that brought no closure leaves it high, and
  // re-triggering then would only shuttle the robot between the frontier and the lighthouse.
  if (measured &&
      variance <= options_.uncertainty_rearm_fraction * options_.uncertainty_threshold_m2)
    uncertainty_armed_ = true;
  if (measured && uncertainty_armed_ && variance > options_.uncertainty_threshold_m2 &&
      (!uncertainty_fired_ || now_s - last_uncertainty_s_ >= options_.min_uncertainty_interval_s)) {
    decision.trigger = AlcTrigger::uncertainty;
    return decision;
  }
  // 3. Timer.
  if (now_s >= next_deadline_s_) decision.trigger = AlcTrigger::timer;
  return decision;
}

void LhAlcPlanner::accept(AlcTrigger trigger, double now_s) {
  if (trigger != AlcTrigger::timer && trigger != AlcTrigger::uncertainty) return;
  ++triggers_;
  if (trigger == AlcTrigger::timer) ++statistics_.timer;
  if (trigger == AlcTrigger::uncertainty) {
    ++statistics_.uncertainty;
    uncertainty_fired_ = true;
    uncertainty_armed_ = false;
    last_uncertainty_s_ = now_s;
  }
  interval_s_ *= options_.gamma;
  next_deadline_s_ = now_s + interval_s_;
}

namespace {
// The statistics' count of the visits of `kind`'s group (connections, ALC revisits, returns home):
// of those begun, or with `followed` of those a loop closure followed.
std::uint64_t& visit_count(AlcStatistics& statistics, VisitKind kind, bool followed) {
  switch (kind) {
    case VisitKind::connect:
      return followed ? statistics.connect_with_loop_closure : statistics.connect_visits;
    case VisitKind::alc_timer:
    case VisitKind::alc_uncertainty:
      return followed ? statistics.with_loop_closure : statistics.revisits_completed;
    case VisitKind::home_return:
    case VisitKind::final_return:
      break;
  }
  return followed ? statistics.home_with_loop_closure : statistics.home_visits;
}
}  // namespace

void LhAlcPlanner::begin_watch(VisitKind kind, std::size_t lighthouse, std::uint64_t loop_closures,
                               LighthouseRegistry& registry) {
  if (watch_active_) resolve(false, registry);  // the old window is cut short: not followed
  watch_active_ = true;
  watch_kind_ = kind;
  watch_lighthouse_ = lighthouse;
  watch_baseline_ = loop_closures;
  watch_rotation_ended_ = false;
  if (lighthouse < registry.size()) registry.record_revisit(lighthouse);
  ++visit_count(statistics_, kind, false);
}

void LhAlcPlanner::end_watch_rotation(double now_s) {
  if (!watch_active_ || watch_rotation_ended_) return;
  watch_rotation_ended_ = true;
  watch_deadline_s_ = now_s + options_.loop_closure_window_s;
}

void LhAlcPlanner::update_watch(std::uint64_t loop_closures, double now_s,
                                LighthouseRegistry& registry) {
  if (!watch_active_) return;
  if (loop_closures > watch_baseline_)
    resolve(true, registry);
  else if (watch_rotation_ended_ && now_s > watch_deadline_s_)
    resolve(false, registry);
}

void LhAlcPlanner::flush_watch(std::uint64_t loop_closures, LighthouseRegistry& registry) {
  if (watch_active_) resolve(loop_closures > watch_baseline_, registry);
}

void LhAlcPlanner::resolve(bool followed, LighthouseRegistry& registry) {
  watch_active_ = false;
  if (!followed) return;
  if (watch_lighthouse_ < registry.size()) registry.record_revisit_loop_closure(watch_lighthouse_);
  ++visit_count(statistics_, watch_kind_, true);
}

}  // namespace sae::fsm
