#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "engine/engine_options.hpp"
#include "engine/run_settings.hpp"
#include "fsm/missions/mission_options.hpp"
#include "hal/support/declared_ranges.hpp"
#include "hal/support/settings_registry.hpp"
#include "tests/declared_range_list.hpp"

using namespace sae;

namespace {
struct Probe {
  double max_range_m = 5.0;
  std::size_t beams = 8;
  std::int32_t turns = 1;
  double sigma_m = 0.1;
  double offset_m = 0.0;
  bool enabled = true;
  void declare_settings(SettingsScope scope) {
    scope.real("max_range_m", max_range_m, "m", {0.1, 20.0});
    scope.count("beams", beams, "beams", {1, 64});
    scope.integer("turns", turns, "turns", Range::at_least(0));
    scope.real("sigma_m", sigma_m, "m", Range::positive());
    scope.real("offset_m", offset_m, "m");
    scope.flag("enabled", enabled);
  }
  Status validate() const {
    ValidationReport report("probe");
    check_declared_ranges(*this, report, "outer.inner");
    return report.status();
  }
};
}  // namespace

TEST_CASE("a declared range is what validate() checks, naming the key; the text is unchanged") {
  Probe p;
  CHECK(p.validate());
  SettingsRegistry registry;
  p.declare_settings(registry.root());
  CHECK(registry.text() ==
        "max_range_m = 5  # m\nbeams = 8  # beams\nturns = 1  # turns\nsigma_m = 0.1  # m\n"
        "offset_m = 0  # m\nenabled = true\n");

  // Both ends are inside.
  p.max_range_m = 20.0;
  p.beams = 1;
  p.turns = 0;
  CHECK(p.validate());
  p.max_range_m = 0.1;
  p.beams = 64;
  CHECK(p.validate());

  p.max_range_m = 25.0;
  p.beams = 0;
  p.turns = -1;
  p.sigma_m = 0.0;
  p.offset_m = std::numeric_limits<double>::quiet_NaN();  // no range: not checked, as before
  const Status s = p.validate();
  REQUIRE_FALSE(s);
  CHECK(s.message() ==
        "probe options invalid: outer.inner.max_range_m = 25 m is outside [0.1, 20] m; "
        "outer.inner.beams = 0 beams is outside [1, 64] beams; "
        "outer.inner.turns = -1 turns must be >= 0 turns; "
        "outer.inner.sigma_m = 0 m must be > 0");
  // The check only read the fields.
  CHECK(p.max_range_m == 25.0);
  CHECK(p.beams == 0);
  CHECK(p.turns == -1);
  CHECK(std::isnan(p.offset_m));

  p = Probe{};
  p.beams = 65;
  p.sigma_m = std::numeric_limits<double>::infinity();
  CHECK(p.validate().message() ==
        "probe options invalid: outer.inner.beams = 65 beams is outside [1, 64] beams; "
        "outer.inner.sigma_m = inf m must be > 0");

  // Part of a declaration, named bare.
  p = Probe{};
  p.max_range_m = std::numeric_limits<double>::quiet_NaN();
  p.beams = 0;
  ValidationReport report("part");
  check_declared_ranges(
      p,
      [](Probe& o, SettingsScope scope) {
        scope.real("max_range_m", o.max_range_m, "m", {0.1, 20.0});
      },
      report, "");
  CHECK(report.status().message() ==
        "part options invalid: max_range_m = nan m is outside [0.1, 20] m");
}

TEST_CASE("every range a run declares is enforced by the options' validate(), naming the key") {
  engine::EngineOptions engine_defaults;
  fsm::MissionOptions mission_defaults;
  test::DeclaredRangeList ranges;
  engine_defaults.declare_settings(SettingsScope(ranges));
  mission_defaults.declare_settings(SettingsScope(ranges));
  REQUIRE(engine_defaults.validate());
  REQUIRE(mission_defaults.validate());
  CHECK(ranges.settings().size() >= 100);
  for (const test::OutOfRangeSetting& setting : ranges.settings()) {
    INFO(setting.key << " = " << setting.value);
    engine::EngineOptions engine;
    fsm::MissionOptions mission;
    SettingsRegistry registry;
    engine::declare_run_settings(engine, mission, registry);
    REQUIRE(registry.apply(setting.key, setting.value, "test"));
    Status s = engine.validate();
    if (s) s = mission.validate();
    REQUIRE_FALSE(s);
    // Named by its key, or by its name within its module ("resolution_m" of the occupancy grid).
    const std::string name = setting.key.substr(setting.key.rfind('.') + 1);
    CHECK(s.message().find(name + " = " + setting.value) != std::string::npos);
  }
}
