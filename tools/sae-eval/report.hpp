#pragma once
// sae-eval's outputs from the aggregate: summary.json, report.md and the PNG plots.
#include <string>
#include <vector>

#include "hal/support/status.hpp"
#include "tools/sae-eval/episodes.hpp"

namespace sae::tools::eval {

struct ReportInputs {
  const Aggregate* aggregate = nullptr;
  const SuccessRule* rule = nullptr;
  NavigationRule navigation_rule;  // what the aggregate's navigation successes were judged by
  std::vector<std::string> notes;  // set-level problems (a missing worlds folder, bad lines)
  std::string command;             // how the set was run, for the report's header
};

Status write_summary_json(const ReportInputs& in, const std::string& path);
// report.md plus success_by_world.png and, with several drift levels, success_by_drift.png.
Status write_report(const ReportInputs& in, const std::string& dir);

}  // namespace sae::tools::eval
