#pragma once
// The check every options test makes of a refusal: the status is an error (REQUIRE) and its
// message names each field that was set out of range (CHECK, one a field, so that every missing
// name is reported).
#include <catch2/catch.hpp>
#include <initializer_list>

#include "hal/support/status.hpp"

namespace sae::test {

inline void check_refusal_names(const Status& status, std::initializer_list<const char*> names) {
  REQUIRE_FALSE(status);
  for (const char* name : names) CHECK_THAT(status.message(), Catch::Contains(name));
}

}  // namespace sae::test
