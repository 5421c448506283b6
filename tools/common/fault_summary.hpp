#pragma once
// The fault sweep's side of a simulated run: summary.json's "faults" object (what the simulator
// injected, from its ground-truth counters, beside what the engine detected). The sim.faults.*
// keys are sim::FaultOptions::declare_settings', applied with the run's (tools/common/settings).

#include "engine/engine.hpp"
#include "hal/support/status.hpp"
#include "platform/sim/sim_backend.hpp"
#include "tools/common/run_files.hpp"

namespace sae::tools {

// "faults": {"injected": {...}, "detected": {...}}.
void write_fault_summary(JsonWriter& json, const sim::SimBackend& sim,
                         const engine::Engine& engine);

}  // namespace sae::tools
