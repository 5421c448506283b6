#include "tools/sae-sim/navigation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "tools/common/png.hpp"
#include "tools/common/scoring.hpp"
#include "tools/common/success_rule.hpp"
#include "tools/sae-sim/run_summary.hpp"

namespace sae::tools {

NavigationObserver::NavigationObserver(const engine::Engine& engine, const sim::SimBackend& sim,
                                       const fsm::NavigateMission& mission,
                                       engine::TickObserver& recorder,
                                       const std::vector<Pose2>& goals_map)
    : engine_(engine), sim_(sim), mission_(mission), recorder_(recorder) {
  goals.resize(goals_map.size());
  for (std::size_t i = 0; i < goals_map.size(); ++i) goals[i].goal = goals_map[i].position();
}

void NavigationObserver::after_tick(hal::TimeNs now_ns) {
  recorder_.after_tick(now_ns);
  ++ticks;
  if (engine_.relocaliser().lost()) ++lost_ticks;
  const auto& records = mission_.goal_records();
  while (records_seen_ < records.size()) {
    const fsm::NavigateGoalRecord& r = records[records_seen_++];
    if (r.goal >= goals.size()) continue;
    NavigationGoalResult& g = goals[r.goal];
    const Pose2 truth = sim_.true_start_pose().inverse().compose(sim_.true_pose());
    g.ended = true;
    g.mission_reached = r.outcome == fsm::GoalOutcome::reached;
    g.true_error_m = std::hypot(truth.x - g.goal.x, truth.y - g.goal.y);
    g.collisions = sim_.collisions() - collisions_at_leg_start_;
    g.end_time_s = hal::to_seconds(now_ns);
    g.reached = g.mission_reached && g.true_error_m <= kGoalReachedM && g.collisions == 0;
    collisions_at_leg_start_ = sim_.collisions();
  }
}

void write_navigation_summary(
    JsonWriter& json, const engine::Engine& engine, const algos::map_file::LoadedMap& saved_map,
    const fsm::NavigateMission& mission, const NavigationObserver& observer,
    const std::vector<Pose2>& keyframe_truth, const std::vector<double>& keyframe_distance_m,
    double return_home_error_m, std::uint64_t collisions, double period_s) {
  const algos::MapRelocaliser& r = engine.relocaliser();
  std::uint64_t correct = 0, wrong = 0, stationary = 0;
  // By the phase of the saved keyframe matched (its id; a matched id the map's keyframes do not
  // hold would count as none, which a map written by save_map() never gives).
  std::map<std::uint32_t, std::uint8_t> saved_phase;
  for (const algos::map_file::MapKeyframe& k : saved_map.keyframes()) saved_phase[k.id] = k.phase;
  std::uint64_t correct_by_phase[algos::kKeyframePhaseCount] = {};
  std::uint64_t wrong_by_phase[algos::kKeyframePhaseCount] = {};
  double previous_distance_m = -1.0;
  for (const algos::RelocalisationEvent& e : r.events()) {
    if (e.keyframe >= keyframe_truth.size()) continue;
    const auto found = saved_phase.find(e.saved_keyframe);
    const std::uint8_t phase =
        found == saved_phase.end() || found->second >= algos::kKeyframePhaseCount ? 0
                                                                                  : found->second;
    if (pose_is_wrong(e.pose, keyframe_truth[e.keyframe])) {
      ++wrong;
      ++wrong_by_phase[phase];
    } else {
      ++correct;
      ++correct_by_phase[phase];
    }
    const double d = e.keyframe < keyframe_distance_m.size() ? keyframe_distance_m[e.keyframe] : 0;
    if (previous_distance_m >= 0.0 && d - previous_distance_m < 0.1) ++stationary;
    previous_distance_m = d;
  }
  std::uint64_t reached = 0, mission_reached = 0, ended = 0;
  double worst_goal_error_m = 0.0;
  for (const NavigationGoalResult& g : observer.goals) {
    if (g.ended) ++ended;
    if (g.mission_reached) {
      ++mission_reached;
      worst_goal_error_m = std::max(worst_goal_error_m, g.true_error_m);
    }
    if (g.reached) ++reached;
  }
  const fsm::NavigateStatistics& st = mission.statistics();
  const std::size_t n = observer.goals.size();
  const NavigationOutcome outcome{static_cast<std::uint64_t>(n), reached, st.home_reached,
                                  return_home_error_m};
  const double fraction = goals_reached_fraction(outcome);
  const SuccessVerdict verdict = judge_navigation(outcome, NavigationRule{});
  json.begin_object("navigation")
      .value("goals", static_cast<std::uint64_t>(n))
      .value("goals_ended", ended)
      .value("goals_reached", reached)
      .value("goals_reached_by_mission", mission_reached)
      .value("goals_abandoned", st.goals_abandoned)
      .value("goals_reached_fraction", fraction)
      .value("worst_goal_error_m", worst_goal_error_m)
      .value("home_reached", st.home_reached)
      .value("return_home_error_m", return_home_error_m)
      .value("success", verdict.success)
      .value("success_rule", std::string(">= 90 % of goals reached and home within 0.5 m"))
      .value("collisions", collisions)
      .value("relocalisations", r.counters().relocalised)
      .value("relocalisations_correct", correct)
      .value("relocalisations_wrong", wrong)
      .value("relocalisations_stationary_repeats", stationary);
  json.begin_object("relocalisations_by_phase");
  for (std::uint8_t p = 0; p < algos::kKeyframePhaseCount; ++p)
    json.begin_object(algos::keyframe_phase_name(static_cast<algos::KeyframePhase>(p)))
        .value("correct", correct_by_phase[p])
        .value("wrong", wrong_by_phase[p])
        .end_object();
  json.end_object();
  json.value("relocalisation_corrections_applied", engine.relocalisation_corrections())
      .value("relocalisation_queries", r.counters().queries)
      .value("relocalisation_guided_queries", r.counters().guided_queries)
      .value("relocalisation_lost_queries", r.counters().lost_queries)
      .value("relocalisation_full_queries", r.counters().full_queries)
      .value("relocalisation_failures", r.counters().failed)
      .value("relocalisation_rejected_far_from_prior", r.counters().rejected_far_from_prior)
      .value("relocalisation_rejected_uncertain", r.counters().rejected_uncertain)
      .value("lost_episodes", r.counters().lost_episodes)
      .value("time_lost_s", static_cast<double>(observer.lost_ticks) * period_s)
      .value("time_in_recovery_s", static_cast<double>(st.recovery_ticks) * period_s)
      .value("recoveries", st.recoveries)
      .value("reapproaches", st.reapproaches);
  sae_sim::write_step_statistics(json, st, mission);
  json.begin_array("goal_results");
  for (const NavigationGoalResult& g : observer.goals) {
    json.begin_object()
        .value("x_m", g.goal.x)
        .value("y_m", g.goal.y)
        .value("outcome", !g.ended             ? "not reached (run ended)"
                          : g.reached          ? "reached"
                          : !g.mission_reached ? "abandoned"
                          : g.collisions > 0   ? "reached with a collision"
                                               : "reached but off the true goal")
        .value("true_error_m", g.true_error_m)
        .value("time_s", g.end_time_s)
        .end_object();
  }
  json.end_array();
  json.begin_array("transitions");
  for (std::size_t i = 0; i < mission.transition_count() && i < 256; ++i) {
    const fsm::NavigateTransition& t = mission.transition(i);
    char line[256];
    std::snprintf(line, sizeof line, "%.1f s %s -> %s [%s]: %s", hal::to_seconds(t.time_ns),
                  t.from == fsm::kTop ? "(start)" : mission.state_name(t.from),
                  mission.state_name(t.to), mission.signal_name(t.signal), t.reason);
    json.value(nullptr, std::string(line));
  }
  json.end_array().end_object();
}

Status write_relocalisation_heatmap(const std::string& path, const algos::OccupancyGrid& map,
                                    const std::vector<Pose2>& route_map,
                                    const algos::MapRelocaliser& relocaliser,
                                    const std::vector<Pose2>& keyframe_truth,
                                    const std::vector<double>& keyframe_distance_m) {
  const int w = map.width(), h = map.height();
  if (w <= 0 || h <= 0) return Status::error(path + ": empty map");
  // Crop to the known cells and the route, with a margin.
  int x0 = w, y0 = h, x1 = -1, y1 = -1;
  const auto include = [&](int x, int y) {
    x0 = std::min(x0, x);
    y0 = std::min(y0, y);
    x1 = std::max(x1, x);
    y1 = std::max(y1, y);
  };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (map.state({x, y}) != algos::CellState::unknown) include(x, y);
  for (const Pose2& p : route_map) {
    const algos::CellIndex c = map.cell_at(p.position());
    if (map.contains(c)) include(c.x, c.y);
  }
  if (x1 < 0) return Status::error(path + ": nothing to draw");
  x0 = std::max(0, x0 - 10);
  y0 = std::max(0, y0 - 10);
  x1 = std::min(w - 1, x1 + 10);
  y1 = std::min(h - 1, y1 + 10);
  const int cw = x1 - x0 + 1, ch = y1 - y0 + 1;
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(cw) * ch * 3);
  const auto put = [&](int x, int y, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
    if (x < x0 || x > x1 || y < y0 || y > y1) return;
    // Top row first: the map's +y is up.
    const std::size_t i = (static_cast<std::size_t>(y1 - y) * cw + (x - x0)) * 3;
    rgb[i] = r;
    rgb[i + 1] = g;
    rgb[i + 2] = b;
  };
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const algos::CellState s = map.state({x, y});
      const std::uint8_t v = s == algos::CellState::occupied ? 0
                             : s == algos::CellState::free   ? 255
                                                             : 190;
      put(x, y, v, v, v);
    }
  for (const Pose2& p : route_map) {
    const algos::CellIndex c = map.cell_at(p.position());
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) put(c.x + dx, c.y + dy, 170, 210, 255);
  }
  // Relocalisations per 0.25 m square (keyed by its cell index), and the squares where one came
  // without the robot moving since the previous one.
  const int square = std::max(1, static_cast<int>(std::lround(0.25 / map.resolution_m())));
  std::map<std::pair<int, int>, std::pair<int, bool>> squares;
  double previous_distance_m = -1.0;
  int most = 1;
  for (const algos::RelocalisationEvent& e : relocaliser.events()) {
    if (e.keyframe >= keyframe_truth.size()) continue;
    const algos::CellIndex c = map.cell_at(keyframe_truth[e.keyframe].position());
    const std::pair<int, int> key{c.x / square, c.y / square};
    auto& entry = squares[key];
    ++entry.first;
    most = std::max(most, entry.first);
    const double d = e.keyframe < keyframe_distance_m.size() ? keyframe_distance_m[e.keyframe] : 0;
    if (previous_distance_m >= 0.0 && d - previous_distance_m < 0.1) entry.second = true;
    previous_distance_m = d;
  }
  for (const auto& [key, entry] : squares) {
    const double t = most <= 1 ? 1.0 : static_cast<double>(entry.first - 1) / (most - 1);
    std::uint8_t r = static_cast<std::uint8_t>(110 - 100 * t),
                 g = static_cast<std::uint8_t>(150 - 130 * t),
                 b = static_cast<std::uint8_t>(255 - 105 * t);
    if (entry.second) {
      r = 230;
      g = 30;
      b = 30;
    }
    for (int y = key.second * square; y < (key.second + 1) * square; ++y)
      for (int x = key.first * square; x < (key.first + 1) * square; ++x) put(x, y, r, g, b);
  }
  return write_png_rgb(path, rgb.data(), cw, ch);
}

}  // namespace sae::tools
