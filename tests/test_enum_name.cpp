// enum_name (hal/support/enum_name.hpp): a name per enumerator from one table, and the fallback
// for a value no enumerator has, which is what a corrupt log's byte cast to the enum reads as.
#include <catch2/catch.hpp>
#include <cstdint>
#include <string>

#include "algos/motion/motion_planner.hpp"
#include "engine/tick_budget.hpp"
#include "hal/support/enum_name.hpp"

namespace {
enum class Colour : std::uint8_t { red, green, blue };
enum class Signed : int { minus_is_not_an_enumerator, zero_is_the_first };

const char* name_of(Colour colour) { return sae::enum_name(colour, {"red", "green", "blue"}); }
}  // namespace

TEST_CASE("enum_name: each enumerator's name is at its index") {
  CHECK(std::string(name_of(Colour::red)) == "red");
  CHECK(std::string(name_of(Colour::green)) == "green");
  CHECK(std::string(name_of(Colour::blue)) == "blue");
}

TEST_CASE("enum_name: a value past the table, or below zero, is the fallback") {
  CHECK(std::string(name_of(static_cast<Colour>(3))) == "?");
  CHECK(std::string(name_of(static_cast<Colour>(255))) == "?");
  CHECK(std::string(sae::enum_name(static_cast<Signed>(-1), {"a", "b"}, "unknown")) == "unknown");
  CHECK(std::string(sae::enum_name(static_cast<Signed>(1), {"a", "b"}, "unknown")) == "b");
}

TEST_CASE("enum_name: the tables the summaries print keep their names and fallbacks") {
  // By hand from the enums' declarations (algos/motion/motion_planner.hpp,
  // engine/tick_statistics.hpp).
  using sae::algos::MotionOutcome;
  CHECK(std::string(to_string(MotionOutcome::idle)) == "idle");
  CHECK(std::string(to_string(MotionOutcome::rejected)) == "rejected");
  CHECK(std::string(to_string(static_cast<MotionOutcome>(9))) == "unknown");
  CHECK(std::string(sae::engine::budget_key(sae::engine::TickStage::visual)) ==
        "visual.work_units_per_tick");
  CHECK(std::string(sae::engine::budget_key(sae::engine::TickStage::calibration)) ==
        "tick_budget.calibration_work_units");
}
