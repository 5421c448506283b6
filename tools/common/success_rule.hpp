#pragma once
// The paper's success rule, against ground truth, in one place: sae-sim writes it into
// summary.json ("success", "failure_reason") and sae-eval scores every episode with it, so the two
// tools can never disagree about a run.
#include <cstdint>
#include <string>

namespace sae::tools {

// Success: the mission ended by itself (not by the time limit; for FE, exploration complete; for
// SAE, the refinement ended), back within max_home_error_m of home, coverage >= min_coverage and
// the raw map accuracy (no alignment fitted) >= min_map_accuracy.
struct SuccessRule {
  double max_home_error_m = 0.5;
  double min_coverage = 0.90;
  double min_map_accuracy = 0.90;
  // sae-eval's failure classes: a failure counts as drift-blocked when the pose the robot acted
  // on, or the final estimate, was this far off (not part of success itself).
  double drift_pose_error_m = 0.30;
};

// The figures of one run that the rule reads.
struct RunOutcome {
  bool mission_completed = false;
  double return_home_error_m = 0.0;
  double coverage = 0.0;
  double map_accuracy = 0.0;
};

struct SuccessVerdict {
  bool success = false;
  // Empty on success; otherwise every unmet condition with its figure and threshold, joined by
  // "; " in the order mission, home, coverage, map accuracy.
  std::string failure_reason;
};

SuccessVerdict judge_success(const RunOutcome& run, const SuccessRule& rule);

// A navigation on a saved map (sae-sim --strategy navigate, issue 15) succeeds when at least
// min_goal_fraction of its goals were reached (a route of no goals has reached them all) and it
// came home, within max_home_error_m of the true home. sae-sim writes it into summary.json's
// "navigation" and sae-eval judges each navigation's figures with it.
struct NavigationRule {
  double min_goal_fraction = 0.9;  // goals reached / goals
  double max_home_error_m = 0.5;
};

struct NavigationOutcome {
  std::uint64_t goals = 0;
  std::uint64_t goals_reached = 0;  // within 0.3 m of the true goal, no collision on the leg
  bool home_reached = false;        // the mission ended at home, not by the time limit
  double return_home_error_m = 0.0;
};

// Empty failure_reason on success; otherwise each unmet condition in the order goals, home.
SuccessVerdict judge_navigation(const NavigationOutcome& run, const NavigationRule& rule);
double goals_reached_fraction(const NavigationOutcome& run);

}  // namespace sae::tools
