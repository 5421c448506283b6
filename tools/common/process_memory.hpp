#pragma once
// This process's memory as the operating system counts it (Linux), for the tools' summaries and
// the benchmarks' figures: the engine's own budget is engine/memory_budget.hpp.
#include <cstdint>

namespace sae::tools {

// Peak resident set size of this process so far (bytes).
std::uint64_t peak_memory_bytes();
// Resident set size of this process now (bytes; 0 where /proc/self/statm cannot be read).
std::uint64_t resident_memory_bytes();

}  // namespace sae::tools
