// Fuzzes the run settings every tool applies (tools/common/settings: the engine's configuration
// file of `key = value` lines, then --set KEY=VALUE in order, into one registry of the engine's and
// the mission's keys).
// The bytes up to the first NUL are the configuration file (written to a scratch file; none
// when empty), each line after it one --set argument. abort() on any violated invariant:
//  - a refusal names the configuration file or the --set argument;
//  - accepted settings hold only finite numbers, and their text (run_settings_text, what
//    --list-settings prints and a replay log records) applied to fresh options gives the same text;
//  - a whole-number setting accepted from text holding a minus sign is wrong (strtoull wraps
//    " -5" to 18446744073709551611 without an error);
//  - validate() answers (it may refuse) without crashing.
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "engine/engine_options.hpp"
#include "engine/run_settings.hpp"
#include "fsm/missions/mission_options.hpp"
#include "fuzz/fuzz_input.hpp"
#include "tools/common/settings.hpp"

using namespace sae;
using sae::fuzz::require;

namespace {

std::string value_of_line(const std::string& line, std::string& key);

// No value of the "key = value" lines is a NaN or an infinity (keys may hold "inf":
// odometry_calibration.measurement_inflation).
bool finite_text(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::string key;
    const std::string value = value_of_line(line, key);
    if (value.find("nan") != std::string::npos || value.find("inf") != std::string::npos)
      return false;
  }
  return true;
}

// Applies "key = value" lines as a replay does.
// The value of a `key = value  # unit` line of SettingsRegistry::text().
std::string value_of_line(const std::string& line, std::string& key) {
  const auto eq = line.find(" = ");
  require(eq != std::string::npos);
  key = line.substr(0, eq);
  return line.substr(eq + 3, line.find("  #", eq) - (eq + 3));
}

void reapply(const std::string& text, engine::EngineOptions& engine, fsm::MissionOptions& mission) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::string key;
    const std::string value = value_of_line(line, key);
    require(static_cast<bool>(engine::apply_run_setting(key, value, "replay", engine, mission)));
  }
}

bool is_count_key(const std::string& key) {
  engine::EngineOptions engine;
  fsm::MissionOptions mission;
  SettingsRegistry registry;
  engine::declare_run_settings(engine, mission, registry);
  return std::string(registry.kind_of(key)) == "count";
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string input(reinterpret_cast<const char*>(data), size);
  const std::size_t nul = input.find('\0');
  const std::string config = input.substr(0, nul);
  std::vector<std::string> sets;
  if (nul != std::string::npos) {
    std::istringstream in(input.substr(nul + 1));
    std::string line;
    while (std::getline(in, line)) sets.push_back(line);
  }
  const std::string path = config.empty()
                               ? std::string()
                               : fuzz::write_scratch_file("run.conf", config.data(), config.size());

  engine::EngineOptions engine_options;
  fsm::MissionOptions mission_options;
  const Status s = tools::apply_run_settings(path, sets, engine_options, mission_options);
  if (!s) {
    require(!s.message().empty());
    require((!path.empty() && s.message().find(path) != std::string::npos) ||
            s.message().find("--set ") != std::string::npos);
    return 0;
  }
  for (const std::string& kv : sets) {
    const std::string key = kv.substr(0, kv.find('='));
    if (is_count_key(key)) require(kv.find('-', key.size()) == std::string::npos);
  }
  const std::string text = engine::run_settings_text(engine_options, mission_options);
  require(finite_text(text));
  engine::EngineOptions engine_again;
  fsm::MissionOptions mission_again;
  reapply(text, engine_again, mission_again);
  require(engine::run_settings_text(engine_again, mission_again) == text);
  (void)engine_options.validate();
  (void)mission_options.validate();
  return 0;
}
