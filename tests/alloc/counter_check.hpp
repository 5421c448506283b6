#pragma once
// For an allocation test that counts with its own reads of the counter: allocations_so_far(), and
// the case that shows the counting operator new linked into the executable sees an allocation,
// so that a count of zero elsewhere in it means none was made. Include it in one source file of
// the executable.
#include <catch2/catch.hpp>
#include <cstdint>
#include <memory>

#include "engine/allocation_counter.hpp"

namespace sae::test {

inline std::uint64_t allocations_so_far() { return engine::allocation_counts().allocations; }

}  // namespace sae::test

TEST_CASE("the counter sees an allocation") {
  const std::uint64_t before = sae::test::allocations_so_far();
  auto p = std::make_unique<int>(3);
  CHECK(sae::test::allocations_so_far() == before + 1);
}
