#include "tests/support.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "engine/engine_options.hpp"

namespace sae::test {

std::string shared_data_dir() {
  if (const char* env = std::getenv("SAE_SHARED_DATA")) return env;
  return SAE_SHARED_DATA_DIR;
}

namespace {
int g_skipped = 0;
}

bool shared_data_required() {
  const char* env = std::getenv("SAE_REQUIRE_SHARED_DATA");
  return env != nullptr && std::string(env) == "1";
}

bool shared_data_available(const std::string& relative) {
  const std::string path = shared_data_dir() + "/" + relative;
  if (std::filesystem::exists(path)) return true;
  if (shared_data_required())
    FAIL("shared dataset " << path << " is absent (SAE_REQUIRE_SHARED_DATA=1: it must be there)");
  std::printf("SKIPPED: shared dataset %s is absent\n", path.c_str());
  ++g_skipped;
  return false;
}

int skipped_count() { return g_skipped; }

std::string source_dir() { return SAE_SOURCE_DIR; }
std::string tools_dir() { return SAE_TOOLS_DIR; }

std::string temporary_dir(const std::string& name) {
  const auto path = std::filesystem::temp_directory_path() / ("sae-test-" + name);
  std::filesystem::remove_all(path);
  std::filesystem::create_directories(path);
  return path.string();
}

std::string run_sae_sim_summary(const std::string& arguments, const std::string& name) {
  const std::string out = temporary_dir(name);
  const std::string command = tools_dir() + "/sae-sim " + arguments + " --quiet --out " + out +
                              " > " + out + "/log.txt 2>&1";
  const int status = std::system(command.c_str());
  REQUIRE(WIFEXITED(status));
  REQUIRE(WEXITSTATUS(status) == 0);
  std::ifstream in(out + "/summary.json");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

ToolRun run_tool(const std::string& command_line) {
  const std::string log = temporary_dir("tool-run-" + std::to_string(::getpid())) + "/log.txt";
  const int status = std::system((command_line + " > " + log + " 2>&1").c_str());
  ToolRun r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  r.output = ss.str();
  return r;
}

ToolRun run_built_tool(const std::string& tool, const std::string& arguments) {
  return run_tool(tools_dir() + "/" + tool + " " + arguments);
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
  REQUIRE(out.good());
}

double number_after(const std::string& json, const std::string& key) {
  const auto at = json.find("\"" + key + "\": ");
  // A key that disappeared fails the test by name: no stand-in value for `<=` or `>=` to pass on.
  if (at == std::string::npos) FAIL("summary has no key \"" << key << "\"");
  return std::atof(json.c_str() + at + key.size() + 4);
}

double number_at(const std::string& json, std::initializer_list<const char*> path) {
  std::size_t at = 0;
  for (const char* key : path) {
    const std::string quoted = std::string("\"") + key + "\": ";
    at = json.find(quoted, at);
    if (at == std::string::npos) return std::nan("");
    at += quoted.size();
  }
  return std::atof(json.c_str() + at);
}

void check_tick_budgets(const std::string& summary) {
  const engine::EngineOptions defaults;
  const auto budgets =
      engine::stage_budgets(defaults.tick_budget, defaults.visual.work_units_per_tick);
  for (std::size_t i = 0; i < engine::kTickStageCount; ++i) {
    const char* stage = engine::to_string(static_cast<engine::TickStage>(i));
    INFO("stage " << stage << ", budget " << budgets[i]);
    CHECK(number_at(summary, {"tick_stage_work_budget", stage}) == static_cast<double>(budgets[i]));
    CHECK(number_at(summary, {"tick_stage_work_units", stage, "max"}) <=
          static_cast<double>(budgets[i]));
    CHECK(number_at(summary, {"tick_stage_budget_overruns", stage}) == 0.0);
  }
}

}  // namespace sae::test
