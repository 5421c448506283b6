#include <catch2/catch.hpp>
#include <memory>

#include "engine/allocation_counter.hpp"

TEST_CASE("the counting allocator sees a heap allocation and nothing else") {
  REQUIRE(sae::engine::allocation_counting_enabled());
  sae::engine::AllocationScope scope;
  CHECK(scope.allocations() == 0);
  auto p = std::make_unique<int>(7);
  CHECK(scope.allocations() == 1);
  CHECK(scope.bytes() == sizeof(int));
}
