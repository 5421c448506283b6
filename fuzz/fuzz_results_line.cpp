// Fuzzes what sae-eval reads back from disk: a results.jsonl record (the JSON reader, the record
// checks) and the aggregate over it. abort() on any violated invariant: a refusal names where it
// was read; an accepted record has its identity fields and aggregates into figures in range.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "fuzz/fuzz_input.hpp"
#include "tools/common/json_reader.hpp"
#include "tools/sae-eval/episodes.hpp"

using namespace sae;
using namespace sae::tools;
using sae::fuzz::require;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  JsonValue any;
  const Status parsed = parse_json(text, any, "input");
  if (!parsed)
    require(parsed.message().rfind("input:", 0) == 0 &&
            parsed.message().find("invalid JSON") != std::string::npos);

  eval::EpisodeResult record;
  const Status s = eval::parse_result_line(text, "results.jsonl line 1", record);
  if (!s) {
    require(s.message().rfind("results.jsonl line 1", 0) == 0);
    return 0;
  }
  require(parsed.is_ok());  // a record is JSON
  require(!record.ok || record.summary.is_object());
  const eval::Aggregate a = eval::aggregate({record}, eval::SuccessRule{});
  for (const auto& [name, f] : a.by_strategy) {
    require(f.success_rate() >= 0.0 && f.success_rate() <= 1.0);
    require(f.successes <= f.episodes);
    require(!std::isnan(f.mean_exploration_time_s) && !std::isnan(f.mean_ate_rmse_m));
  }
  require(a.time_ratio >= 0.0 && std::isfinite(a.time_ratio));
  return 0;
}
