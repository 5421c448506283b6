#include "platform/qcs605/realtime.hpp"

#include <sys/mman.h>

#include <cstring>

#include "hal/support/enum_name.hpp"

namespace sae::qcs605 {

bool parse_realtime_policy(const std::string& text, RealtimePolicy& policy) {
  if (text == "off")
    policy = RealtimePolicy::off;
  else if (text == "best_effort")
    policy = RealtimePolicy::best_effort;
  else if (text == "required")
    policy = RealtimePolicy::required;
  else
    return false;
  return true;
}

const char* realtime_policy_name(RealtimePolicy policy) {
  return enum_name(policy, {"off", "best_effort", "required"});
}

Status RealtimeOptions::validate() const {
  ValidationReport r("realtime");
  r.require_range("realtime.fifo_priority", fifo_priority, 1, 99, "");
  r.require(policy == RealtimePolicy::off || !cpus.empty(),
            "realtime.cpus is empty (list the CPUs the tick thread may run on)");
  for (const int cpu : cpus)
    r.require(cpu >= 0 && cpu < CPU_SETSIZE, "realtime.cpus holds " + std::to_string(cpu) +
                                                 ", outside [0, " +
                                                 std::to_string(CPU_SETSIZE - 1) + "]");
  r.require(prefault_stack_bytes <= 8u * 1024u * 1024u,
            "realtime.prefault_stack_bytes = " + std::to_string(prefault_stack_bytes) +
                " exceeds 8 MiB (the default thread stack)");
  return r.status();
}

std::string RealtimeReport::text() const {
  std::string out;
  for (const RealtimeStepResult& s : steps) {
    out += s.step;
    out += ": ";
    out += !s.tried ? "not tried" : s.succeeded ? "ok" : "FAILED";
    if (!s.detail.empty()) out += " (" + s.detail + ")";
    out += "\n";
  }
  return out;
}

namespace {

// Touches `bytes` of stack below the caller so the pages are mapped (and, after mlockall, locked)
// before the first tick instead of faulting in during one. noinline keeps the array on this
// frame; the volatile writes cannot be optimised away.
__attribute__((noinline)) void prefault_stack(std::size_t bytes) {
  constexpr std::size_t kChunk = 16 * 1024;
  volatile unsigned char block[kChunk];
  for (std::size_t i = 0; i < kChunk; i += 64) block[i] = 0;
  if (bytes > kChunk) prefault_stack(bytes - kChunk);
  block[0] = block[kChunk - 1];
}

}  // namespace

Status apply_realtime(Kernel& kernel, const RealtimeOptions& options, RealtimeReport& report) {
  report.steps.clear();
  const bool attempt = options.policy != RealtimePolicy::off;
  std::string failed;
  const auto record = [&](RealtimeStepResult step) {
    if (step.tried && !step.succeeded)
      failed += (failed.empty() ? "" : ", ") + std::string(step.step);
    report.steps.push_back(std::move(step));
  };

  RealtimeStepResult lock{"mlockall", attempt, false, ""};
  if (attempt) {
    const int r = kernel.mlockall(MCL_CURRENT | MCL_FUTURE);
    lock.succeeded = r == 0;
    lock.detail = r == 0 ? "MCL_CURRENT | MCL_FUTURE" : errno_text(r);
  }
  record(lock);

  RealtimeStepResult stack{"prefault_stack", attempt, false, ""};
  if (attempt) {
    prefault_stack(options.prefault_stack_bytes);
    stack.succeeded = true;
    stack.detail = std::to_string(options.prefault_stack_bytes) + " bytes";
  }
  record(stack);

  RealtimeStepResult fifo{"sched_fifo", attempt, false, ""};
  if (attempt) {
    sched_param parameter{};
    parameter.sched_priority = options.fifo_priority;
    const int r = kernel.sched_setscheduler(0, SCHED_FIFO, parameter);
    fifo.succeeded = r == 0;
    fifo.detail = r == 0 ? "priority " + std::to_string(options.fifo_priority)
                         : errno_text(r) + (r == -EPERM ? ", needs CAP_SYS_NICE" : "");
  }
  record(fifo);

  RealtimeStepResult pin{"cpu_affinity", attempt, false, ""};
  if (attempt) {
    cpu_set_t set;
    CPU_ZERO(&set);
    std::string list;
    const int online = kernel.online_cpu_count();
    for (const int cpu : options.cpus) {
      CPU_SET(cpu, &set);
      list += (list.empty() ? "" : ",") + std::to_string(cpu);
    }
    int highest = 0;
    for (const int cpu : options.cpus) highest = cpu > highest ? cpu : highest;
    if (online > 0 && highest >= online) {
      pin.detail = "CPU " + std::to_string(highest) + " is not online (" + std::to_string(online) +
                   " CPUs online)";
    } else {
      const int r = kernel.sched_setaffinity(0, set);
      pin.succeeded = r == 0;
      pin.detail = r == 0 ? "CPUs " + list : "CPUs " + list + ": " + errno_text(r);
    }
  }
  record(pin);

  if (options.policy == RealtimePolicy::required && !failed.empty())
    return Status::error("real-time set-up required but failed: " + failed + "\n" + report.text());
  return Status::ok();
}

}  // namespace sae::qcs605
