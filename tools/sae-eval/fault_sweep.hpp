#pragma once
// sae-eval --faults FILE: the eval set run once without faults and once with each fault setting
// of FILE, each into its own folder, then one table of success with and without each fault.
// Pure functions (the file's parser and the table), unit-tested; main.cpp runs the sets.
#include <string>
#include <vector>

#include "hal/support/status.hpp"
#include "tools/sae-eval/episodes.hpp"

namespace sae::tools::eval {

// One line of a fault file: "NAME KEY=VALUE [KEY=VALUE...]" ('#' starts a comment line).
struct FaultSet {
  std::string name;                   // a folder name: letters, digits, '.', '_', '-'
  std::vector<std::string> settings;  // each passed to sae-sim as --set
};

// Reads the file; the fault-free set "none" is not in it (a line named "none" is refused, as is a
// repeated name, a pair without '=' or a line with no pair). Errors name the file and line.
Status read_fault_sets(const std::string& path, std::vector<FaultSet>& out);

// One set's figures per strategy, from its results.
struct FaultRow {
  std::string name;
  Aggregate aggregate;
  // Over its episodes' summaries: the worst tick (engine work, ms and work units) and overruns.
  double max_tick_ms = 0.0;
  double max_tick_work_units = 0.0;
  double max_tick_overruns = 0.0;
};
FaultRow fault_row(const std::string& name, const std::vector<EpisodeResult>& results,
                   const SuccessRule& rule);

// The table (markdown): per set and strategy, episodes, errors, success and its change from
// "none" (the first row) in points, the worst tick and overruns; `budget_points` marks a set
// whose SAE success falls more than that below "none".
std::string fault_table(const std::vector<FaultRow>& rows, double budget_points);

}  // namespace sae::tools::eval
