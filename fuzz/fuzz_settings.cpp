// Fuzzes the run settings every tool applies (tools/common/settings: the engine's configuration
// file of `key = value` lines, then --set KEY=VALUE in order, "sae." keys for the SAE mission).
// The bytes up to the first NUL are the configuration file (written to a scratch file; none
// when empty), each line after it one --set argument. abort() on any violated invariant:
//  - a refusal names the configuration file or the --set argument;
//  - accepted settings hold only finite numbers, and their exact text (config_text,
//    sae_setting_text, what a replay log records) applied to fresh options gives the same text;
//  - a whole-number setting accepted from text holding a minus sign is wrong (strtoull wraps
//    " -5" to 18446744073709551611 without an error);
//  - validate() answers (it may refuse) without crashing.
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "engine/engine_options.hpp"
#include "fsm/sae_options.hpp"
#include "fuzz/fuzz_input.hpp"
#include "tools/common/settings.hpp"

using namespace sae;
using sae::fuzz::require;

namespace {

// No value of the "key = value" lines is a NaN or an infinity (keys may hold "inf":
// odometry_calibration.measurement_inflation).
bool finite_text(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const std::string value = line.substr(line.find(" = ") + 3);
    if (value.find("nan") != std::string::npos || value.find("inf") != std::string::npos)
      return false;
  }
  return true;
}

// Applies "key = value" lines as a replay does.
template <class Options, class Apply>
void reapply(const std::string& text, Options& options, Apply apply) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const auto eq = line.find(" = ");
    require(eq != std::string::npos);
    require(static_cast<bool>(apply(line.substr(0, eq), line.substr(eq + 3), options)));
  }
}

bool is_count_key(const std::string& key) {
  // Count keys print without a decimal point or exponent in config_keys(): "%zu".
  const engine::EngineOptions defaults;
  std::istringstream in(engine::config_keys(defaults));
  std::string line;
  while (std::getline(in, line)) {
    const auto eq = line.find(" = ");
    if (line.substr(0, eq) != key) continue;
    const std::string value = line.substr(eq + 3);
    return value != "true" && value != "false" &&
           value.find_first_not_of("0123456789") == std::string::npos;
  }
  return false;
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
  fsm::SaeOptions sae_options;
  const Status s = tools::apply_run_settings(path, sets, engine_options, sae_options);
  if (!s) {
    require(!s.message().empty());
    require((!path.empty() && s.message().find(path) != std::string::npos) ||
            s.message().find("--set ") != std::string::npos);
    return 0;
  }
  for (const std::string& kv : sets) {
    const std::string key = kv.substr(0, kv.find('='));
    if (key.rfind("sae.", 0) != 0 && is_count_key(key))
      require(kv.find('-', key.size()) == std::string::npos);
  }
  const std::string engine_text = engine::config_text(engine_options);
  const std::string sae_text = fsm::sae_setting_text(sae_options);
  require(finite_text(engine_text) && finite_text(sae_text));
  engine::EngineOptions engine_again;
  fsm::SaeOptions sae_again;
  reapply(engine_text, engine_again,
          [](const std::string& k, const std::string& v, engine::EngineOptions& o) {
            return engine::apply_config_value(k, v, o, "replay");
          });
  reapply(sae_text, sae_again, [](const std::string& k, const std::string& v, fsm::SaeOptions& o) {
    return fsm::apply_sae_setting(k, v, o, "replay");
  });
  require(engine::config_text(engine_again) == engine_text);
  require(fsm::sae_setting_text(sae_again) == sae_text);
  (void)engine_options.validate();
  (void)sae_options.validate();
  return 0;
}
