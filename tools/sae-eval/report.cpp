#include "tools/sae-eval/report.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "tools/common/outputs.hpp"
#include "tools/common/png.hpp"

namespace sae::tools::eval {

namespace {
const char* const kClasses[] = {"capacity", "collision", "drift-blocked", "timeout", "stuck"};
// The saved keyframes' phases (algos::KeyframePhase order), as the navigation summaries name them.
const char* const kPhases[3] = {"none", "discovery", "refinement"};

std::string fixed(double v, int digits) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", digits, v);
  return text;
}

void write_figures(JsonWriter& json, const char* key, const StrategyFigures& f) {
  json.begin_object(key)
      .value("episodes", static_cast<std::uint64_t>(f.episodes + f.errors))
      .value("errors", static_cast<std::uint64_t>(f.errors))
      .value("successes", static_cast<std::uint64_t>(f.successes))
      .value("success_rate", f.success_rate())
      .value("mean_exploration_time_s", f.mean_exploration_time_s)
      .value("mean_ate_rmse_m", f.mean_ate_rmse_m)
      .value("mean_coverage", f.mean_coverage)
      .value("mean_map_accuracy", f.mean_map_accuracy)
      .value("aligned_episodes", static_cast<std::uint64_t>(f.aligned_episodes))
      .value("mean_map_accuracy_aligned", f.mean_map_accuracy_aligned)
      .value("mean_ate_rmse_aligned_m", f.mean_ate_rmse_aligned_m)
      .value("mean_alignment_scale", f.mean_alignment_scale)
      .value("collisions", static_cast<std::uint64_t>(f.collisions))
      .value("relocalisations", f.relocalisations)
      .value("relocalisations_wrong", f.relocalisations_wrong)
      .value("relocalisation_poses", f.relocalisation_poses)
      .value("relocalisation_tests", static_cast<std::uint64_t>(f.relocalisation_tests))
      .value("navigation_tests", static_cast<std::uint64_t>(f.navigation_tests))
      .value("navigation_errors", static_cast<std::uint64_t>(f.navigation_errors))
      .value("navigation_successes", static_cast<std::uint64_t>(f.navigation_successes))
      .value("navigation_success_rate", f.navigation_success_rate())
      .value("navigation_goals", f.navigation_goals)
      .value("navigation_goals_reached", f.navigation_goals_reached)
      .value("navigation_relocalisations", f.navigation_relocalisations)
      .value("navigation_relocalisations_wrong", f.navigation_relocalisations_wrong);
  json.begin_object("navigation_relocalisations_by_phase");
  for (std::size_t p = 0; p < 3; ++p)
    json.begin_object(kPhases[p])
        .value("correct", f.navigation_relocalisations_by_phase[p])
        .value("wrong", f.navigation_relocalisations_wrong_by_phase[p])
        .end_object();
  json.end_object();
  json.begin_object("failures");
  for (const char* c : kClasses) {
    const auto it = f.failures.find(c);
    json.value(c, static_cast<std::uint64_t>(it == f.failures.end() ? 0 : it->second));
  }
  json.end_object().end_object();
}

// A grouped bar chart: one group per label, one bar per series, values in [0, 1].
Status bar_chart(const std::string& path, const std::string& title,
                 const std::vector<std::string>& labels, const std::vector<std::string>& series,
                 const std::vector<std::vector<double>>& values) {
  const int group_w = std::max(60, 36 * static_cast<int>(series.size()) + 24);
  const int left = 60, top = 50, plot_h = 300, bottom = 110;
  const int width = std::max(480, left + group_w * static_cast<int>(labels.size()) + 160);
  const int height = top + plot_h + bottom;
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Scalar colours[] = {{180, 119, 31}, {14, 127, 255}, {44, 160, 44}, {40, 39, 214}};
  cv::putText(image, title, {left, 30}, cv::FONT_HERSHEY_SIMPLEX, 0.6, {0, 0, 0}, 1, cv::LINE_AA);
  for (int k = 0; k <= 4; ++k) {
    const int y = top + plot_h - plot_h * k / 4;
    cv::line(image, {left, y}, {width - 150, y}, {220, 220, 220}, 1);
    cv::putText(image, fixed(0.25 * k, 2), {8, y + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0}, 1,
                cv::LINE_AA);
  }
  for (std::size_t g = 0; g < labels.size(); ++g) {
    const int x0 = left + static_cast<int>(g) * group_w + 12;
    for (std::size_t s = 0; s < series.size(); ++s) {
      const double v = std::clamp(values[s][g], 0.0, 1.0);
      const int x = x0 + static_cast<int>(s) * 36;
      const int y = top + plot_h - static_cast<int>(v * plot_h);
      cv::rectangle(image, {x, y}, {x + 30, top + plot_h}, colours[s % 4], cv::FILLED);
      cv::putText(image, fixed(values[s][g], 2), {x - 2, y - 4}, cv::FONT_HERSHEY_SIMPLEX, 0.35,
                  {0, 0, 0}, 1, cv::LINE_AA);
    }
    // Labels written downwards at an angle would need rotation; shorten them instead.
    std::string label = labels[g].size() > 12 ? labels[g].substr(0, 12) : labels[g];
    cv::putText(image, label, {x0, top + plot_h + 20 + 14 * static_cast<int>(g % 2)},
                cv::FONT_HERSHEY_SIMPLEX, 0.4, {0, 0, 0}, 1, cv::LINE_AA);
  }
  for (std::size_t s = 0; s < series.size(); ++s) {
    const int y = top + 20 + 22 * static_cast<int>(s);
    cv::rectangle(image, {width - 140, y - 12}, {width - 124, y + 2}, colours[s % 4], cv::FILLED);
    cv::putText(image, series[s], {width - 118, y}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 0}, 1,
                cv::LINE_AA);
  }
  cv::Mat rgb;
  cv::cvtColor(image, rgb, cv::COLOR_BGR2RGB);
  return write_png_rgb(path, rgb.data, rgb.cols, rgb.rows);
}

// A Markdown table's first two rows: "| first | c1 | c2 |" and its "|---|...|" rule.
template <class Columns>
void table_head(std::ostream& md, const char* first, const Columns& columns) {
  md << "| " << first << " |";
  std::size_t count = 0;
  for (const auto& c : columns) {
    md << " " << c << " |";
    ++count;
  }
  md << "\n|---|";
  for (std::size_t i = 0; i < count; ++i) md << "---|";
  md << "\n";
}

std::vector<std::string> strategies_of(const Aggregate& a) {
  std::vector<std::string> out;
  for (const auto& [name, figures] : a.by_strategy) out.push_back(name);
  // FE first, the baseline, as in the paper's figures.
  std::stable_sort(out.begin(), out.end(), [](const std::string& x, const std::string& y) {
    return x == "fe" && y != "fe";
  });
  return out;
}
}  // namespace

Status write_summary_json(const ReportInputs& in, const std::string& path) {
  const Aggregate& a = *in.aggregate;
  JsonWriter json;
  json.begin_object();
  json.begin_object("success_rule")
      .value("max_home_error_m", in.rule->max_home_error_m)
      .value("min_coverage", in.rule->min_coverage)
      .value("min_map_accuracy", in.rule->min_map_accuracy)
      .end_object();
  json.begin_object("navigation_rule")
      .value("min_goal_fraction", in.navigation_rule.min_goal_fraction)
      .value("max_home_error_m", in.navigation_rule.max_home_error_m)
      .end_object();
  json.begin_object("strategies");
  for (const auto& [name, figures] : a.by_strategy) write_figures(json, name.c_str(), figures);
  json.end_object();
  json.value("time_ratio", a.time_ratio)
      .value("time_ratio_without_ggs", a.time_ratio_without_ggs)
      .value("time_ratio_pairs", static_cast<std::uint64_t>(a.time_pairs))
      .value("navigation_relocalisation_ratio", a.navigation_relocalisation_ratio)
      .value("relocalisation_ratio", a.relocalisation_ratio);
  json.begin_object("sae_phases")
      .value("discovery_keyframes", a.discovery_keyframes)
      .value("refinement_keyframes", a.refinement_keyframes)
      .value("discovery_loop_closures", a.discovery_loop_closures)
      .value("refinement_loop_closures", a.refinement_loop_closures)
      .end_object();
  json.begin_object("worlds");
  for (const auto& [world, by] : a.by_world) {
    json.begin_object(world.c_str());
    for (const auto& [name, figures] : by) write_figures(json, name.c_str(), figures);
    json.end_object();
  }
  json.end_object();
  json.begin_array("drift_levels");
  for (const auto& [drift, by] : a.by_drift) {
    json.begin_object().value("drift", drift);
    for (const auto& [name, figures] : by) write_figures(json, name.c_str(), figures);
    json.end_object();
  }
  json.end_array();
  json.begin_array("errors");
  for (const std::string& e : a.errors) json.value(nullptr, e);
  json.end_array();
  json.begin_array("notes");
  for (const std::string& n : in.notes) json.value(nullptr, n);
  json.end_array();
  json.end_object();
  return json.write(path);
}

Status write_report(const ReportInputs& in, const std::string& dir) {
  const Aggregate& a = *in.aggregate;
  const std::vector<std::string> strategies = strategies_of(a);
  std::ostringstream md;
  md << "# sae-eval report\n\n";
  if (!in.command.empty()) md << "Command: `" << in.command << "`\n\n";
  md << "Success (the paper's rule, against simulator ground truth): the mission ended by itself "
        "(no reachable frontier left, not the time limit) and returned home, within "
     << fixed(in.rule->max_home_error_m, 2)
     << " m of home, coverage >= " << fixed(in.rule->min_coverage, 2)
     << " and map accuracy >= " << fixed(in.rule->min_map_accuracy, 2)
     << ". Navigation success (a map's worth as the robot lives in it): the run on the saved map "
        "reached at least "
     << fixed(100.0 * in.navigation_rule.min_goal_fraction, 0)
     << " % of the world's fixed goals (each within 0.3 m of the truth, no collision on its leg) "
        "and came home, within "
     << fixed(in.navigation_rule.max_home_error_m, 2)
     << " m. Errors (a crash, a hang, a world that does not load) count as failures.\n\n";

  md << "## Overall\n\n| strategy | episodes | success rate | navigation success | mean "
        "exploration time (s, successes) | mean ATE (m) | mean coverage | collisions | errors "
        "|\n|---|---|---|---|---|---|---|---|---|\n";
  for (const std::string& s : strategies) {
    const StrategyFigures& f = a.by_strategy.at(s);
    const std::size_t navigations = f.navigation_tests + f.navigation_errors;
    md << "| " << s << " | " << f.episodes + f.errors << " | " << fixed(f.success_rate(), 3)
       << " | "
       << (navigations == 0 ? std::string("-")
                            : fixed(f.navigation_success_rate(), 3) + " (" +
                                  std::to_string(f.navigation_successes) + " of " +
                                  std::to_string(navigations) + ")")
       << " | " << fixed(f.mean_exploration_time_s, 1) << " | " << fixed(f.mean_ate_rmse_m, 3)
       << " | " << fixed(f.mean_coverage, 3) << " | " << f.collisions << " | " << f.errors
       << " |\n";
  }
  md << "\nTime ratio SAE / FE (sum of exploration times over the " << a.time_pairs
     << " world-seed-drift pairs where both succeeded): **"
     << (a.time_pairs > 0 ? fixed(a.time_ratio, 2) : std::string("n/a"))
     << "** for the whole SAE mission; **"
     << (a.time_ratio_without_ggs > 0.0 ? fixed(a.time_ratio_without_ggs, 2) : std::string("n/a"))
     << "** for its discovery phase alone, without GGS (how the paper's 1.75x is measured)\n\n";

  md << "## Map accuracy and ATE, raw and after a similarity alignment\n\n"
        "Raw: the map and the final keyframes as the robot has them, in the map frame (success "
        "reads these). Aligned: after the best-fit similarity (scale, rotation, translation; "
        "Umeyama) from the final keyframe positions to the true ones, which removes what a "
        "uniform scale error (a wheel-scale bias) does to the map. Means over the episodes with a "
        "summary (aligned: over those whose summary has the aligned figures).\n\n"
        "| strategy | map accuracy raw | map accuracy aligned | ATE raw (m) | ATE aligned (m) | "
        "fitted scale | episodes (aligned) |\n|---|---|---|---|---|---|---|\n";
  for (const std::string& s : strategies) {
    const StrategyFigures& f = a.by_strategy.at(s);
    md << "| " << s << " | " << fixed(f.mean_map_accuracy, 3) << " | "
       << fixed(f.mean_map_accuracy_aligned, 3) << " | " << fixed(f.mean_ate_rmse_m, 3) << " | "
       << fixed(f.mean_ate_rmse_aligned_m, 3) << " | " << fixed(f.mean_alignment_scale, 4) << " | "
       << f.episodes << " (" << f.aligned_episodes << ") |\n";
  }
  md << "\n";

  md << "## Failures by class\n\n";
  table_head(md, "strategy", kClasses);
  for (const std::string& s : strategies) {
    const StrategyFigures& f = a.by_strategy.at(s);
    md << "| " << s << " |";
    for (const char* c : kClasses) {
      const auto it = f.failures.find(c);
      md << " " << (it == f.failures.end() ? 0 : it->second) << " |";
    }
    md << "\n";
  }
  md << "\nClasses: capacity (a configured capacity was reached), collision (the base touched an "
        "obstacle), drift-blocked (the pose the robot acted on, or the final estimate, was more "
        "than "
     << fixed(in.rule->drift_pose_error_m, 2)
     << " m off, or the map is inaccurate), timeout (the time limit ended it), stuck "
        "(everything else: frontiers left unreachable, the way home not found).\n\n";

  md << "## Success by world\n\n![success by world](success_by_world.png)\n\n";
  table_head(md, "world", strategies);
  std::vector<std::string> worlds;
  std::vector<std::vector<double>> world_rates(strategies.size());
  for (const auto& [world, by] : a.by_world) {
    worlds.push_back(world);
    md << "| " << world << " |";
    for (std::size_t k = 0; k < strategies.size(); ++k) {
      const auto it = by.find(strategies[k]);
      if (it == by.end()) {
        md << " - |";
        world_rates[k].push_back(0.0);
        continue;
      }
      md << " " << it->second.successes << "/" << it->second.episodes + it->second.errors << " |";
      world_rates[k].push_back(it->second.success_rate());
    }
    md << "\n";
  }
  worlds.push_back("overall");
  for (std::size_t k = 0; k < strategies.size(); ++k)
    world_rates[k].push_back(a.by_strategy.at(strategies[k]).success_rate());
  Status s = bar_chart(dir + "/success_by_world.png", "success rate by world (paper Fig. 5)",
                       worlds, strategies, world_rates);
  if (!s) return s;

  const double kf_total = a.discovery_keyframes + a.refinement_keyframes;
  const double lc_total = a.discovery_loop_closures + a.refinement_loop_closures;
  md << "\n## SAE keyframes and loop closures per phase (paper Table I)\n\nSummed over successful "
        "SAE episodes.\n\n| phase | keyframes | loop closures |\n|---|---|---|\n"
     << "| discovery (LH-ALC + FE) | " << fixed(a.discovery_keyframes, 0) << " | "
     << fixed(a.discovery_loop_closures, 0) << " |\n"
     << "| refinement (GGS) | " << fixed(a.refinement_keyframes, 0) << " ("
     << fixed(kf_total > 0 ? 100.0 * a.refinement_keyframes / kf_total : 0.0, 1) << "%) | "
     << fixed(a.refinement_loop_closures, 0) << " ("
     << fixed(lc_total > 0 ? 100.0 * a.refinement_loop_closures / lc_total : 0.0, 1) << "%) |\n";

  bool set_down = false;
  for (const std::string& st : strategies)
    set_down |= a.by_strategy.at(st).relocalisation_tests > 0;
  if (set_down) {
    md << "\n## Post-exploration relocalisation, set down (--relocalisation-poses)\n\nEach saved "
          "map is loaded in a new "
          "run and the robot is set down at the world's fixed test poses; a relocalisation is "
          "correct when it lands within 0.3 m and 10 degrees of the truth. Each test's "
          "`relocalisation.png` (in its episode folder) colours the poses: green correct, orange "
          "wrong, red none.\n\n| strategy | tests | poses | correct | wrong "
          "|\n|---|---|---|---|---|\n";
    for (const std::string& st : strategies) {
      const StrategyFigures& f = a.by_strategy.at(st);
      md << "| " << st << " | " << f.relocalisation_tests << " | "
         << fixed(f.relocalisation_poses, 0) << " | " << fixed(f.relocalisations, 0) << " | "
         << fixed(f.relocalisations_wrong, 0) << " |\n";
    }
    if (a.relocalisation_ratio > 0.0)
      md << "\nSAE / FE correct relocalisations: **" << fixed(a.relocalisation_ratio, 2) << "**\n";
  }

  bool navigated = false;
  for (const std::string& st : strategies)
    navigated |= a.by_strategy.at(st).navigation_tests + a.by_strategy.at(st).navigation_errors > 0;
  if (navigated) {
    md << "\n## Navigation on the saved maps (issue 15)\n\nEach saved map is loaded in a new run "
          "that drives the world's fixed poses in order and returns home, relocalising every "
          "keyframe against the map (`sae-sim --strategy navigate`). A goal is reached within "
          "0.3 m of the truth without a collision; a navigation succeeds with >= 90 % of its "
          "goals reached and home within 0.5 m. Each run's `relocalisation_heatmap.png` is the "
          "paper's Fig. 7 (the paper's relocalisations are these, counted along the route).\n\n"
          "| strategy | runs | errors | succeeded | success rate | goals | reached | "
          "relocalisations | wrong |\n|---|---|---|---|---|---|---|---|---|\n";
    for (const std::string& st : strategies) {
      const StrategyFigures& f = a.by_strategy.at(st);
      md << "| " << st << " | " << f.navigation_tests + f.navigation_errors << " | "
         << f.navigation_errors << " | " << f.navigation_successes << " | "
         << fixed(f.navigation_success_rate(), 3) << " | " << fixed(f.navigation_goals, 0) << " | "
         << fixed(f.navigation_goals_reached, 0) << " | " << fixed(f.navigation_relocalisations, 0)
         << " | " << fixed(f.navigation_relocalisations_wrong, 0) << " |\n";
    }
    md << "\nSAE / FE correct relocalisations along the route: **"
       << (a.navigation_relocalisation_ratio > 0.0 ? fixed(a.navigation_relocalisation_ratio, 2)
                                                   : std::string("n/a"))
       << "**\n";
    md << "\nBy the phase the matched saved keyframe was taken in (what GGS's views in both "
          "directions are worth): discovery is FE's whole exploration and SAE's LH-ALC + FE with "
          "its return home, refinement SAE's GGS and final return; none, maps saved before "
          "phases were recorded (format 2) or runs whose summary has no split. Correct "
          "(wrong).\n\n| strategy | discovery | "
          "refinement | none | refinement share (of discovery + refinement) "
          "|\n|---|---|---|---|---|\n";
    for (const std::string& st : strategies) {
      const StrategyFigures& f = a.by_strategy.at(st);
      const double* c = f.navigation_relocalisations_by_phase;
      const double* w = f.navigation_relocalisations_wrong_by_phase;
      const double known = c[1] + c[2];  // correct ones whose phase is recorded
      md << "| " << st;
      const std::size_t order[3] = {1, 2, 0};  // discovery, refinement, none
      for (const std::size_t p : order)
        md << " | " << fixed(c[p], 0) << " (" << fixed(w[p], 0) << ")";
      md << " | " << (known > 0 ? fixed(100.0 * c[2] / known, 1) + " %" : std::string("-"))
         << " |\n";
    }
  }

  if (a.by_drift.size() > 1) {
    md << "\n## Success against odometry drift\n\n![success by drift](success_by_drift.png)\n\n";
    table_head(md, "drift", strategies);
    std::vector<std::string> levels;
    std::vector<std::vector<double>> rates(strategies.size());
    for (const auto& [drift, by] : a.by_drift) {
      levels.push_back("drift " + fixed(drift, 2));
      md << "| " << fixed(drift, 2) << " |";
      for (std::size_t k = 0; k < strategies.size(); ++k) {
        const auto it = by.find(strategies[k]);
        const double rate = it == by.end() ? 0.0 : it->second.success_rate();
        rates[k].push_back(rate);
        md << " " << fixed(rate, 3) << " |";
      }
      md << "\n";
    }
    s = bar_chart(dir + "/success_by_drift.png", "success rate against drift", levels, strategies,
                  rates);
    if (!s) return s;
  }

  md << "\n## Errors\n\n";
  if (a.errors.empty() && in.notes.empty()) md << "None.\n";
  for (const std::string& e : a.errors) md << "- " << e << "\n";
  for (const std::string& n : in.notes) md << "- " << n << "\n";

  std::ofstream out(dir + "/report.md");
  out << md.str();
  out.close();
  if (!out) return Status::error(dir + "/report.md: cannot write");
  return Status::ok();
}

}  // namespace sae::tools::eval
