#pragma once
// The paper's success rule, against ground truth, in one place: sae-sim writes it into
// summary.json ("success", "failure_reason") and sae-eval scores every episode with it, so the two
// tools can never disagree about a run.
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

}  // namespace sae::tools
