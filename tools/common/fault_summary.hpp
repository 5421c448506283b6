#pragma once
// The fault sweep's side of a simulated run: `--set sim.faults.KEY=VALUE` settings taken out of a
// tool's settings into the simulator's fault options, and summary.json's "faults" object (what the
// simulator injected, from its ground-truth counters, beside what the engine detected).
#include <string>
#include <vector>

#include "engine/engine.hpp"
#include "hal/core/status.hpp"
#include "platform/sim/sim_backend.hpp"
#include "tools/common/run_files.hpp"

namespace sae::tools {

// Removes every "sim.faults.KEY=VALUE" from `settings` (the order of the rest is kept) and applies
// it to `faults`; an unknown key or a bad value is an error naming the --set argument.
Status take_fault_settings(std::vector<std::string>& settings, sim::FaultOptions& faults);

// "faults": {"injected": {...}, "detected": {...}}.
void write_fault_summary(JsonWriter& json, const sim::SimBackend& sim,
                         const engine::Engine& engine);

}  // namespace sae::tools
