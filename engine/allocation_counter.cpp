#include "engine/allocation_counter.hpp"

namespace sae::engine {

// Weak defaults: replaced by the strong definitions in counting_new.cpp when that is linked.
__attribute__((weak)) bool allocation_counting_enabled() { return false; }
__attribute__((weak)) bool malloc_counting_enabled() { return false; }
__attribute__((weak)) AllocationCounts allocation_counts() { return {}; }

}  // namespace sae::engine
