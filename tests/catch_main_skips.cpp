// The Catch2 main of the tests that link support.cpp: a run whose every assertion passed but that
// skipped a case (a shared dataset absent) exits with kSkipReturnCode, which ctest reports as
// skipped (SKIP_RETURN_CODE), not as passed. Catch2 2.13 has no skip of its own.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include "tests/support.hpp"

int main(int argc, char** argv) {
  const int failed = Catch::Session().run(argc, argv);
  // Catch returns the failed assertion count (at most 255): never let a failure read as a skip.
  if (failed != 0) return failed == sae::test::kSkipReturnCode ? 1 : failed;
  return sae::test::skipped_count() > 0 ? sae::test::kSkipReturnCode : 0;
}
