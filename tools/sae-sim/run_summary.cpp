#include "tools/sae-sim/run_summary.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "hal/support/deterministic_math.hpp"
#include "tools/common/scoring.hpp"

namespace sae::tools::sae_sim {

// Loop-closure quality against ground truth: an accepted closure is false when its relative
// pose is off from the true one by more than 0.3 m or 10 degrees. Recall: of the keyframes that
// truly revisit an earlier, verifiable view (within 0.5 m and 20 degrees, at least the front-end's
// path separation back), the share that closed a loop (closures are spaced by
// keyframes_between_closures, so recall counts attempts, not every keyframe).
void write_visual_summary(tools::JsonWriter& json, const engine::Engine& engine,
                          const std::vector<Pose2>& truth, const std::vector<double>& distance_m) {
  const algos::VisualFrontEnd& visual = engine.visual();
  const algos::VisualCounters& c = visual.counters();
  std::uint64_t false_closures = 0;
  double worst_m = 0.0, worst_rad = 0.0;
  std::vector<char> closed(truth.size(), 0);
  for (const algos::VisualLoopClosure& closure : visual.closures()) {
    if (closure.from >= truth.size() || closure.to >= truth.size()) continue;
    const Pose2 error = truth[closure.from].between(truth[closure.to]).between(closure.measurement);
    const double e_m = std::hypot(error.x, error.y), e_rad = std::fabs(wrap_angle(error.yaw));
    worst_m = std::max(worst_m, e_m);
    worst_rad = std::max(worst_rad, e_rad);
    if (tools::pose_is_wrong(closure.measurement, truth[closure.from].between(truth[closure.to])))
      ++false_closures;
    closed[closure.to] = 1;
  }
  std::vector<char> stored(truth.size(), 0);
  for (std::size_t slot = 0; slot < visual.store().size(); ++slot)
    if (visual.slot_keyframe(slot) < stored.size()) stored[visual.slot_keyframe(slot)] = 1;
  std::uint64_t revisits = 0, revisits_closed = 0;
  const double separation_m = visual.options().min_path_separation_m;
  for (std::size_t k = 0; k < truth.size() && k < distance_m.size(); ++k) {
    if (!stored[k]) continue;
    bool revisit = false;
    for (std::size_t j = 0; j < k && !revisit; ++j) {
      if (!stored[j] || distance_m[k] - distance_m[j] < separation_m) continue;
      const Pose2 d = truth[j].between(truth[k]);
      revisit = std::hypot(d.x, d.y) <= 0.5 && std::fabs(wrap_angle(d.yaw)) <= 20.0 * kPi / 180.0;
    }
    if (!revisit) continue;
    ++revisits;
    revisits_closed += closed[k] ? 1 : 0;
  }
  // Odometry edges (wheel, fused with visual odometry where it verified) against the true
  // relative motion: the bias shows as a mean, the noise as an RMS.
  double yaw_sum = 0.0, yaw_sq = 0.0, along_sum = 0.0, along_sq = 0.0;
  std::uint64_t edges = 0;
  const auto& graph = engine.slam().graph();
  for (std::size_t e = 0; e < graph.edge_count(); ++e) {
    const auto& edge = graph.edge(e);
    if (edge.kind != algos::slam::EdgeKind::odometry) continue;
    const auto from = static_cast<std::size_t>(edge.from), to = static_cast<std::size_t>(edge.to);
    if (from >= truth.size() || to >= truth.size()) continue;
    const Pose2 t = truth[from].between(truth[to]);
    const double yaw_error = wrap_angle(edge.measurement.yaw - t.yaw);
    const double along_error =
        std::hypot(edge.measurement.x, edge.measurement.y) - std::hypot(t.x, t.y);
    yaw_sum += yaw_error;
    yaw_sq += yaw_error * yaw_error;
    along_sum += along_error;
    along_sq += along_error * along_error;
    ++edges;
  }
  const double n_edges = std::max<double>(1.0, static_cast<double>(edges));
  std::vector<double> scores;
  for (std::size_t k = 0; k < engine.keyframes().size(); ++k)
    if (visual.view_score(k) >= 0) scores.push_back(visual.view_score(k));
  std::sort(scores.begin(), scores.end());
  const auto quantile = [&scores](double q) {
    return scores.empty() ? 0.0 : scores[static_cast<std::size_t>(q * (scores.size() - 1))];
  };
  json.value("loop_closures_visual", c.accepted)
      .value("loop_closures_false", false_closures)
      .value("loop_closure_worst_error_m", worst_m)
      .value("loop_closure_worst_error_deg", worst_rad * 180.0 / kPi)
      .value("loop_closure_revisit_keyframes", revisits)
      .value("loop_closure_revisit_keyframes_closed", revisits_closed)
      .value("loop_closure_recall",
             revisits == 0 ? 0.0 : static_cast<double>(revisits_closed) / revisits)
      .begin_object("odometry_edge_error")
      .value("edges", edges)
      .value("yaw_mean_deg", yaw_sum / n_edges * 180.0 / kPi)
      .value("yaw_rms_deg", std::sqrt(yaw_sq / n_edges) * 180.0 / kPi)
      .value("length_mean_m", along_sum / n_edges)
      .value("length_rms_m", std::sqrt(along_sq / n_edges))
      .end_object()
      .begin_object("view_score")
      .value("keyframes_scored", static_cast<std::uint64_t>(scores.size()))
      .value("min", quantile(0.0))
      .value("median", quantile(0.5))
      .value("p90", quantile(0.9))
      .value("max", quantile(1.0))
      .end_object()
      .begin_object("visual")
      .value("frames", c.frames)
      .value("missing_frames", c.missing_frames)
      .value("bad_frames", c.bad_frames)
      .value("stored_keyframes", c.stored)
      .value("store_full", c.store_full)
      .value("culled", c.culled)
      .value("attempts", c.attempts)
      .value("candidates_found", c.candidates_found)
      .value("verifications", c.verifications)
      .value("rejected_geometry", c.rejected_geometry)
      .value("rejected_consistency", c.rejected_consistency)
      .value("rejected_uncertain", c.rejected_uncertain)
      .value("accepted", c.accepted)
      .value("skipped_busy", c.skipped_busy)
      .value("searches_skipped_behind", c.searches_skipped_behind)
      .value("pipeline_slices", c.slices)
      .value("max_latency_ticks", c.max_latency_ticks)
      .end_object();
}

// Relocalisations against a loaded map: a relocalisation is false when the pose it gives is off
// from the truth (both in the map frame anchored at the home start) by more than 0.3 m or 10
// degrees.
void write_relocalisation_summary(tools::JsonWriter& json, const engine::Engine& engine,
                                  const std::vector<Pose2>& truth, bool map_loaded) {
  const algos::MapRelocaliser& r = engine.relocaliser();
  std::uint64_t false_relocalisations = 0;
  double worst_error_m = 0.0, worst_error_rad = 0.0;
  for (const algos::RelocalisationEvent& event : r.events()) {
    if (event.keyframe >= truth.size()) continue;
    const Pose2 error = truth[event.keyframe].between(event.pose);
    worst_error_m = std::max(worst_error_m, std::hypot(error.x, error.y));
    worst_error_rad = std::max(worst_error_rad, std::fabs(wrap_angle(error.yaw)));
    if (tools::pose_is_wrong(event.pose, truth[event.keyframe])) ++false_relocalisations;
  }
  json.value("map_loaded", map_loaded)
      .value("relocalisations", r.counters().relocalised)
      .value("relocalisations_false", false_relocalisations)
      .value("relocalisation_queries", r.counters().queries)
      .value("relocalisation_failures", r.counters().failed)
      .value("relocalisation_rejected_uncertain", r.counters().rejected_uncertain)
      .value("relocalisation_worst_error_m", worst_error_m)
      .value("relocalisation_worst_error_deg", worst_error_rad * 180.0 / kPi);
  // The first false ones, to tell a wrong match (few inliers, large sigma) from a wrong map pose.
  json.begin_array("relocalisation_false_events");
  std::size_t listed = 0;
  for (const algos::RelocalisationEvent& event : r.events()) {
    if (event.keyframe >= truth.size() || listed == 16) continue;
    if (!tools::pose_is_wrong(event.pose, truth[event.keyframe])) continue;
    const Pose2 error = truth[event.keyframe].between(event.pose);
    json.begin_object()
        .value("keyframe", static_cast<std::uint64_t>(event.keyframe))
        .value("saved_keyframe", static_cast<std::uint64_t>(event.saved_keyframe))
        .value("inliers", static_cast<std::uint64_t>(event.inliers))
        .value("sigma_m", event.sigma_m)
        .value("sigma_deg", event.sigma_rad * 180.0 / kPi)
        .value("error_m", std::hypot(error.x, error.y))
        .value("error_deg", wrap_angle(error.yaw) * 180.0 / kPi)
        .end_object();
    ++listed;
  }
  json.end_array();
}

namespace {

void write_phase(tools::JsonWriter& json, const char* name, const fsm::SaePhaseStatistics& phase) {
  json.begin_object(name)
      .value("keyframes", phase.keyframes)
      .value("loop_closures", phase.loop_closures)
      .value("time_s", phase.time_s)
      .value("ended", phase.ended)
      .end_object();
}

}  // namespace

void write_goal_statistics(tools::JsonWriter& json, const fsm::GoalLoopStatistics& st) {
  json.value("goals", st.goals)
      .value("goal_switches", st.goal_switches)
      .value("goals_reached", st.goals_reached)
      .value("goals_failed", st.goals_failed)
      .value("blacklisted", st.blacklisted)
      .value("evaluations", st.evaluations);
}

void write_step_statistics(tools::JsonWriter& json, const fsm::StepStatistics& st,
                           const fsm::MissionMachine& mission) {
  json.value("plans_sent", st.plans_sent)
      .value("motion_failures", st.motion_failures)
      .value("planning_failures", st.planning_failures)
      .value("final_state", std::string(mission.state_name(mission.current_state())));
}

void write_sae_summary(tools::JsonWriter& json, const fsm::SaeMission& sae) {
  const fsm::SaeStatistics& st = sae.statistics();
  const fsm::AlcStatistics& alc = sae.alc_statistics();
  const fsm::LighthouseRegistry& lighthouses = sae.lighthouses();
  json.value("exploration_time_s", st.exploration_time_with_ggs_s)
      .value("exploration_time_without_ggs_s", st.exploration_time_without_ggs_s);
  write_goal_statistics(json, sae.goal_statistics());
  json.value("ggs_legs", st.ggs_legs)
      .value("ggs_legs_skipped", st.ggs_legs_skipped)
      .value("steps_abandoned", st.steps_abandoned)
      .value("home_returns_abandoned", st.home_returns_abandoned);
  write_step_statistics(json, st, sae);
  json.value("lighthouse_count", static_cast<std::uint64_t>(lighthouses.size()));
  json.begin_array("lighthouses");
  for (std::size_t i = 0; i < lighthouses.size(); ++i) {
    const fsm::Lighthouse& l = lighthouses[i];
    json.begin_object()
        .value("id", static_cast<std::uint64_t>(l.id))
        .value("x_m", l.position.x)
        .value("y_m", l.position.y)
        .value("keyframes", static_cast<std::uint64_t>(l.keyframe_count))
        .value("revisits", static_cast<std::uint64_t>(l.revisits))
        .value("revisits_with_loop_closure",
               static_cast<std::uint64_t>(l.revisits_with_loop_closure));
    json.begin_array("connections");
    for (const auto& c : lighthouses.connections())
      if (c.from == l.id || c.to == l.id)
        json.value(nullptr, static_cast<std::uint64_t>(c.from == l.id ? c.to : c.from));
    json.end_array().end_object();
  }
  json.end_array();
  json.begin_object("alc")
      .value("timer", alc.timer)
      .value("uncertainty", alc.uncertainty)
      .value("with_loop_closure", alc.with_loop_closure)
      .value("revisits_completed", alc.revisits_completed)
      .value("view_score_triggers", alc.view_score_triggers)
      .value("connect_visits", alc.connect_visits)
      .value("connect_with_loop_closure", alc.connect_with_loop_closure)
      .end_object();
  json.begin_array("transitions");
  for (std::size_t i = 0; i < sae.transition_count(); ++i) {
    const fsm::SaeTransition& t = sae.transition(i);
    char line[256];
    std::snprintf(line, sizeof line, "%.1f s %s -> %s [%s]: %s", hal::to_seconds(t.time_ns),
                  sae.state_name(t.from), sae.state_name(t.to), sae.signal_name(t.signal),
                  t.reason);
    json.value(nullptr, std::string(line));
  }
  json.end_array();
  json.value("transitions_dropped", sae.transitions_dropped());
  json.begin_object("phases");
  write_phase(json, "discovery", st.discovery);
  write_phase(json, "refinement", st.refinement);
  json.end_object();
}

}  // namespace sae::tools::sae_sim
