#include "tools/sae-eval/fault_sweep.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

namespace sae::tools::eval {

Status read_fault_sets(const std::string& path, std::vector<FaultSet>& out) {
  std::ifstream in(path);
  if (!in) return Status::error(path + ": cannot open the fault file");
  std::set<std::string> names{"none"};
  std::string line;
  for (std::size_t n = 1; std::getline(in, line); ++n) {
    const std::string where = path + " line " + std::to_string(n);
    std::istringstream words(line);
    FaultSet set;
    if (!(words >> set.name) || set.name[0] == '#') continue;
    if (set.name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                   "0123456789._-") != std::string::npos)
      return Status::error(where + ": fault name '" + set.name +
                           "' may hold only letters, digits, '.', '_' and '-'");
    if (!names.insert(set.name).second)
      return Status::error(where + ": fault name '" + set.name +
                           (set.name == "none" ? "' is the fault-free run's" : "' appears twice"));
    std::string pair;
    while (words >> pair) {
      const auto eq = pair.find('=');
      if (eq == std::string::npos || eq == 0)
        return Status::error(where + ": '" + pair + "' is not KEY=VALUE");
      set.settings.push_back(pair);
    }
    if (set.settings.empty())
      return Status::error(where + ": fault '" + set.name + "' has no KEY=VALUE setting");
    out.push_back(set);
  }
  if (out.empty()) return Status::error(path + ": no fault setting in the file");
  return Status::ok();
}

FaultRow fault_row(const std::string& name, const std::vector<EpisodeResult>& results,
                   const SuccessRule& rule) {
  FaultRow row;
  row.name = name;
  row.aggregate = aggregate(results, rule);
  for (const EpisodeResult& r : results) {
    if (!r.ok) continue;
    if (const JsonValue* tick = r.summary.find("tick_compute_ms"))
      row.max_tick_ms = std::max(row.max_tick_ms, tick->number("max", 0.0));
    if (const JsonValue* work = r.summary.find("tick_work_units"))
      row.max_tick_work_units = std::max(row.max_tick_work_units, work->number("max", 0.0));
    row.max_tick_overruns = std::max(row.max_tick_overruns, r.summary.number("tick_overruns", 0.0));
  }
  return row;
}

std::string fault_table(const std::vector<FaultRow>& rows, double budget_points) {
  std::set<std::string> strategies;
  for (const FaultRow& r : rows)
    for (const auto& [name, figures] : r.aggregate.by_strategy) strategies.insert(name);
  std::string out =
      "| fault | strategy | episodes | errors | success | change (points) | worst tick ms | "
      "worst tick work units | overruns |\n|---|---|---|---|---|---|---|---|---|\n";
  char buffer[256];
  for (const FaultRow& r : rows) {
    for (const std::string& s : strategies) {
      const auto it = r.aggregate.by_strategy.find(s);
      if (it == r.aggregate.by_strategy.end()) continue;
      const StrategyFigures& f = it->second;
      std::string change = "-";
      if (&r != &rows.front()) {
        const auto base = rows.front().aggregate.by_strategy.find(s);
        if (base != rows.front().aggregate.by_strategy.end()) {
          const double points = 100.0 * (f.success_rate() - base->second.success_rate());
          std::snprintf(buffer, sizeof buffer, "%+.1f%s", points,
                        s == "sae" && points < -budget_points ? " (over budget)" : "");
          change = buffer;
        }
      }
      std::snprintf(buffer, sizeof buffer,
                    "| %s | %s | %zu | %zu | %.1f %% | %s | %.2f | %.0f | %.0f |\n", r.name.c_str(),
                    s.c_str(), f.episodes + f.errors, f.errors, 100.0 * f.success_rate(),
                    change.c_str(), r.max_tick_ms, r.max_tick_work_units, r.max_tick_overruns);
      out += buffer;
    }
  }
  return out;
}

}  // namespace sae::tools::eval
