#include <catch2/catch.hpp>
#include <cstdlib>
#include <cstring>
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

TEST_CASE("the counting allocator sees malloc, calloc, realloc and the C library's own mallocs") {
  REQUIRE(sae::engine::malloc_counting_enabled());
  // volatile: the compiler may not elide a malloc whose pointer it cannot see through.
  void* volatile block = nullptr;
  sae::engine::AllocationScope scope;
  block = std::malloc(24);
  CHECK(scope.allocations() == 1);
  CHECK(scope.bytes() == 24);
  block = std::realloc(block, 4096);
  CHECK(scope.allocations() == 2);
  std::free(block);
  block = std::calloc(3, 8);
  CHECK(scope.allocations() == 3);
  CHECK(scope.bytes() == 24 + 4096 + 24);
  std::free(block);
  // strdup allocates inside glibc, through malloc: counted as well.
  char* volatile copy = ::strdup("seven");
  CHECK(scope.allocations() == 4);
  std::free(copy);
  // An operator new is counted once, not again by the malloc beneath it.
  auto p = std::make_unique<double>(1.0);
  CHECK(scope.allocations() == 5);
}
