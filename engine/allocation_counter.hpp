#pragma once
// Counts heap allocations made through the global operator new. The counting operator new lives in
// its own library (sae_counting_new) that only tests and benchmarks link, so product binaries keep
// the standard allocator. Without that library linked, counting_enabled() is false.
#include <cstddef>
#include <cstdint>

namespace sae::engine {

struct AllocationCounts {
  std::uint64_t allocations = 0;
  std::uint64_t bytes = 0;
};

bool allocation_counting_enabled();
// True when malloc, calloc and realloc are counted as well (glibc, no AddressSanitizer).
bool malloc_counting_enabled();
AllocationCounts allocation_counts();

// Counts the allocations made while it is alive.
class AllocationScope {
 public:
  AllocationScope() : start_(allocation_counts()) {}
  std::uint64_t allocations() const { return allocation_counts().allocations - start_.allocations; }
  std::uint64_t bytes() const { return allocation_counts().bytes - start_.bytes; }

 private:
  AllocationCounts start_;
};

}  // namespace sae::engine
