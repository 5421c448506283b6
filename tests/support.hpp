#pragma once
// Helpers shared by the tests: where the shared datasets and the built tools are.
#include <initializer_list>
#include <string>

namespace sae::test {

// ../shared/data, or $SAE_SHARED_DATA when set.
std::string shared_data_dir();
// True when `relative` exists under shared_data_dir(). Otherwise: with SAE_REQUIRE_SHARED_DATA=1
// the test fails naming the file; without, it prints why the caller skips and counts the skip, and
// the executable then exits with kSkipReturnCode (ctest's SKIP_RETURN_CODE: reported as skipped,
// never as passed), even when only one of its datasets is absent.
bool shared_data_available(const std::string& relative);
bool shared_data_required();
int skipped_count();
constexpr int kSkipReturnCode = 77;
std::string source_dir();
std::string tools_dir();
// A fresh empty folder under the build tree for one test's outputs.
std::string temporary_dir(const std::string& name);
// Runs `sae-sim <arguments> --quiet --out <fresh folder named name>`; requires exit 0 (Catch
// REQUIRE) and returns summary.json's text.
std::string run_sae_sim_summary(const std::string& arguments, const std::string& name);
// A tool run as a user runs it: `command_line` through the shell, stdout and stderr together.
struct ToolRun {
  int exit_code = -1;  // -1 when the tool died of a signal (a crash is never a refusal)
  std::string output;
};
// The log goes to a folder of this process's own (its id in the name), so tests running at the
// same time never share one.
ToolRun run_tool(const std::string& command_line);
// The same for one of the built tools: `<tools dir>/<tool> <arguments>`.
ToolRun run_built_tool(const std::string& tool, const std::string& arguments);
// The whole of a file ("" when it cannot be read).
std::string read_file(const std::string& path);
// Writes `bytes` to `path` (binary), replacing it.
void write_file(const std::string& path, const std::string& bytes);
// The number after "key": in a summary.json text; a missing key fails the test (Catch FAIL).
double number_after(const std::string& json, const std::string& key);
// The number at a path of nested keys ({"tick_stage_work_units", "visual", "max"}): each key is
// looked for after the previous one. NaN when any is absent, so every comparison fails.
double number_at(const std::string& json, std::initializer_list<const char*> path);
// Real time, counted: in a whole run's summary, every stage's budget is the default
// configuration's (engine/tick_budget.hpp, visual.work_units_per_tick), no tick's work in any
// stage passed it (the largest tick at most the budget) and no overrun was counted.
void check_tick_budgets(const std::string& summary);

}  // namespace sae::test
