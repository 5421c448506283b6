#pragma once
// Real-time set-up of the tick thread, done once after configuration (when every reservation is
// made) and before the first tick: lock every page in memory, pre-fault the stack, SCHED_FIFO,
// and pin the thread to the big cores (the QCS605's two Cortex-A75 are CPUs 6 and 7).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "hal/support/status.hpp"
#include "platform/qcs605/kernel.hpp"

namespace sae::qcs605 {

// required: a step that fails refuses the start; best_effort: it is reported and the run goes
// on; off: the step is not tried.
enum class RealtimePolicy { off, best_effort, required };

bool parse_realtime_policy(const std::string& text, RealtimePolicy& policy);
const char* realtime_policy_name(RealtimePolicy policy);

struct RealtimeOptions {
  RealtimePolicy policy = RealtimePolicy::best_effort;
  int fifo_priority = 50;                         // SCHED_FIFO priority, 1..99
  std::vector<int> cpus = {6, 7};                 // CPUs the tick thread may run on
  std::size_t prefault_stack_bytes = 256 * 1024;  // stack touched before the first tick

  Status validate() const;
};

struct RealtimeStepResult {
  const char* step = "";  // "mlockall", "prefault_stack", "sched_fifo", "cpu_affinity"
  bool tried = false;
  bool succeeded = false;
  std::string detail;  // what was done or why it failed
};

struct RealtimeReport {
  std::vector<RealtimeStepResult> steps;
  // One line per step: "mlockall: ok (MCL_CURRENT | MCL_FUTURE)".
  std::string text() const;
};

// Runs each step the policy asks for and reports every result; the status is an error only
// under `required` when a step failed (and names the step).
Status apply_realtime(Kernel& kernel, const RealtimeOptions& options, RealtimeReport& report);

}  // namespace sae::qcs605
