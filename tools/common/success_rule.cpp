#include "tools/common/success_rule.hpp"

#include <cmath>
#include <cstdio>

namespace sae::tools {

namespace {
std::string unmet(const char* what, double value, const char* relation, double threshold) {
  char text[160];
  std::snprintf(text, sizeof text, "%s %.4f %s %.2f", what, value, relation, threshold);
  return text;
}
void append(std::string& out, const std::string& reason) {
  if (!out.empty()) out += "; ";
  out += reason;
}
}  // namespace

SuccessVerdict judge_success(const RunOutcome& run, const SuccessRule& rule) {
  SuccessVerdict v;
  if (!run.mission_completed) append(v.failure_reason, "mission not completed");
  // NaN figures fail (the comparisons are written so that NaN never passes).
  if (!(run.return_home_error_m <= rule.max_home_error_m))
    append(v.failure_reason,
           unmet("return_home_error_m", run.return_home_error_m, ">", rule.max_home_error_m));
  if (!(run.coverage >= rule.min_coverage))
    append(v.failure_reason, unmet("coverage", run.coverage, "<", rule.min_coverage));
  if (!(run.map_accuracy >= rule.min_map_accuracy))
    append(v.failure_reason, unmet("map_accuracy", run.map_accuracy, "<", rule.min_map_accuracy));
  v.success = v.failure_reason.empty();
  return v;
}

double goals_reached_fraction(const NavigationOutcome& run) {
  return run.goals == 0 ? 1.0
                        : static_cast<double>(run.goals_reached) / static_cast<double>(run.goals);
}

SuccessVerdict judge_navigation(const NavigationOutcome& run, const NavigationRule& rule) {
  SuccessVerdict v;
  const double fraction = goals_reached_fraction(run);
  if (!(fraction >= rule.min_goal_fraction))
    append(v.failure_reason,
           unmet("goals_reached_fraction", fraction, "<", rule.min_goal_fraction));
  if (!run.home_reached) append(v.failure_reason, "home not reached");
  if (!(run.return_home_error_m <= rule.max_home_error_m))
    append(v.failure_reason,
           unmet("return_home_error_m", run.return_home_error_m, ">", rule.max_home_error_m));
  v.success = v.failure_reason.empty();
  return v;
}

}  // namespace sae::tools
