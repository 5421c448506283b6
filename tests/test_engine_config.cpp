#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>

#include "engine/engine_options.hpp"
#include "engine/exploration_mission.hpp"
#include "engine/run_settings.hpp"
#include "fsm/missions/mission_options.hpp"
#include "hal/support/number_text.hpp"
#include "hal/support/settings_registry.hpp"
#include "tests/support.hpp"

using namespace sae;

namespace {
std::string write_file(const std::string& name, const std::string& text) {
  const std::string path = test::temporary_dir("config") + "/" + name;
  std::ofstream(path) << text;
  return path;
}
}  // namespace

TEST_CASE("a configuration file sets values and ignores comments") {
  const std::string path = write_file("ok.conf",
                                      "# a comment\n"
                                      "engine.control_rate_hz = 20   # faster\n"
                                      "\n"
                                      "keyframe.capacity=100\n"
                                      "map.resolution_m = 0.1\n");
  engine::EngineOptions o;
  REQUIRE(engine::apply_config_file(path, o));
  CHECK(o.control_rate_hz == 20.0);
  CHECK(o.keyframes.capacity == 100);
  CHECK(o.map.resolution_m == 0.1);
}

TEST_CASE("configuration errors name the file and line") {
  engine::EngineOptions o;
  Status s = engine::apply_config_file(
      write_file("a.conf", "engine.control_rate_hz = 10\nbogus.key = 1\n"), o);
  REQUIRE_FALSE(s);
  CHECK(s.message().find("a.conf:2: unknown setting 'bogus.key'") != std::string::npos);

  s = engine::apply_config_file(write_file("b.conf", "map.resolution_m = fast\n"), o);
  REQUIRE_FALSE(s);
  CHECK(s.message().find("b.conf:1: value 'fast' for map.resolution_m is not a finite number") !=
        std::string::npos);

  s = engine::apply_config_file(write_file("c.conf", "keyframe.capacity = -3\n"), o);
  REQUIRE_FALSE(s);
  CHECK(s.message().find(
            "c.conf:1: value '-3' for keyframe.capacity is not a non-negative whole number") !=
        std::string::npos);

  s = engine::apply_config_file(write_file("d.conf", "just words\n"), o);
  REQUIRE_FALSE(s);
  CHECK(s.message().find("d.conf:1: expected 'key = value'") != std::string::npos);

  s = engine::apply_config_file("/nonexistent/sae.conf", o);
  REQUIRE_FALSE(s);
  CHECK(s.message().find("/nonexistent/sae.conf: cannot open") != std::string::npos);

  s = engine::apply_config_value("map.width_m", "inf", o, "--set");
  CHECK_FALSE(s);

  // strtoull skips leading blanks and wraps a negative number: a --set value (not trimmed, unlike
  // a file's) of " -5" read 18446744073709551611 without an error (found by fuzz_settings).
  const std::size_t capacity = o.keyframes.capacity;
  s = engine::apply_config_value("keyframe.capacity", " -5", o, "--set keyframe.capacity= -5");
  REQUIRE_FALSE(s);
  CHECK(s.message().find("value ' -5' for keyframe.capacity is not a non-negative whole number") !=
        std::string::npos);
  CHECK(o.keyframes.capacity == capacity);
  CHECK_FALSE(engine::apply_config_value("keyframe.capacity", "+5", o, "--set"));
  CHECK_FALSE(engine::apply_config_value("keyframe.capacity", "0x10", o, "--set"));
  REQUIRE(engine::apply_config_value("keyframe.capacity", "4096", o, "--set"));
  CHECK(o.keyframes.capacity == 4096);
}

TEST_CASE("an absurd value passes the parser but not validation") {
  engine::EngineOptions o;
  REQUIRE(engine::apply_config_value("map.width_m", "100000", o, "--set"));
  const Status s = o.validate();
  REQUIRE_FALSE(s);
  CHECK(s.message().find("width_m = 100000 m is outside [1, 500] m") != std::string::npos);
}

TEST_CASE("one number parser: what it takes and refuses, and exact round trips") {
  double v = 7.0;
  CHECK(parse_real("-1.5", v));
  CHECK(v == -1.5);
  CHECK(parse_real("2e-3", v));
  CHECK(v == 0.002);
  CHECK(parse_real(".5", v));
  CHECK(v == 0.5);
  // Refused, and the value left alone.
  for (const char* text :
       {"", " 1", "1 ", "+1", "0x10", "inf", "-inf", "nan", "1e400", "1,5", "1.5m", "--1", "e5"}) {
    v = 7.0;
    INFO(text);
    CHECK_FALSE(parse_real(text, v));
    CHECK(v == 7.0);
  }
  std::size_t count = 3;
  CHECK(parse_count("4096", count));
  CHECK(count == 4096);
  for (const char* text : {"", "-5", " 5", "+5", "5.0", "0x10", "99999999999999999999999"}) {
    INFO(text);
    CHECK_FALSE(parse_count(text, count));
  }
  CHECK(count == 4096);
  std::int64_t i = 0;
  CHECK(parse_integer("-12", i));
  CHECK(i == -12);
  CHECK_FALSE(parse_integer("-", i));
  CHECK_FALSE(parse_integer("2147483648", i, INT32_MIN, INT32_MAX));
  CHECK(parse_integer("-2147483648", i, INT32_MIN, INT32_MAX));
  bool flag = false;
  CHECK((parse_flag("true", flag) && flag));
  CHECK((parse_flag("0", flag) && !flag));
  CHECK_FALSE(parse_flag("yes", flag));

  // The shortest form, worked out by hand, and the bits back for doubles drawn over the whole
  // range (the oracle is the bit pattern itself).
  CHECK(format_real(0.05) == "0.05");
  CHECK(format_real(3600.0) == "3600");
  CHECK(format_real(2e6) == "2e+06");
  CHECK(format_real(-0.4) == "-0.4");
  std::uint64_t state = 0x9e3779b97f4a7c15ull;
  for (int n = 0; n < 20000; ++n) {
    state ^= state << 13;
    state ^= state >> 7;
    state ^= state << 17;
    double x = 0.0;
    std::memcpy(&x, &state, sizeof x);
    if (!std::isfinite(x)) continue;
    double back = 0.0;
    REQUIRE(parse_real(format_real(x), back));
    std::uint64_t bits_back = 0;
    std::memcpy(&bits_back, &back, sizeof back);
    REQUIRE(bits_back == state);
  }
}

TEST_CASE("the settings registry: scopes, kinds, renamed keys, text that reads back") {
  struct Inner {
    double width_m = 1.25;
    std::size_t cells = 4;
    void declare_settings(SettingsScope scope) {
      scope.real("width_m", width_m, "m");
      scope.count("cells", cells, "cells");
    }
  };
  struct Outer {
    Inner inner;
    bool enabled = true;
    std::int32_t turns = -2;
    void declare_settings(SettingsScope root) {
      SettingsScope own = root.scope("outer");
      own.flag("enabled", enabled);
      own.integer("turns", turns, "turns");
      own.renamed("old_width_m", "outer.inner.width_m");
      inner.declare_settings(own.scope("inner"));
    }
  };
  Outer o;
  SettingsRegistry registry;
  o.declare_settings(registry.root());
  CHECK(registry.size() == 5);
  CHECK(registry.duplicate_key().empty());
  CHECK(registry.contains("outer.inner.width_m"));
  CHECK_FALSE(registry.contains("outer.old_width_m"));
  CHECK(registry.text() ==
        "outer.enabled = true\nouter.turns = -2  # turns\nouter.inner.width_m = 1.25  # m\n"
        "outer.inner.cells = 4  # cells\n");
  REQUIRE(registry.apply("outer.inner.width_m", "0.1", "a.conf:1"));
  CHECK(o.inner.width_m == 0.1);
  Status s = registry.apply("outer.old_width_m", "3", "--set outer.old_width_m=3");
  REQUIRE_FALSE(s);
  CHECK(s.message() ==
        "--set outer.old_width_m=3: setting 'outer.old_width_m' is now "
        "'outer.inner.width_m'");
  CHECK(o.inner.width_m == 0.1);
  s = registry.apply("outer.turns", "2147483648", "b.conf:4");
  CHECK(s.message() == "b.conf:4: value '2147483648' for outer.turns is not a whole number");
  s = registry.apply("outer.enabled", "yes", "b.conf:5");
  CHECK(s.message() == "b.conf:5: value 'yes' for outer.enabled is not true or false");
  s = registry.apply("outer.inner", "1", "b.conf:6");
  CHECK(s.message() ==
        "b.conf:6: unknown setting 'outer.inner' (sae-sim --list-settings lists them)");
  // A record written before the rename (a replay log) still sets the value.
  registry.follow_renamed_keys();
  REQUIRE(registry.apply("outer.old_width_m", "3", "log line 2"));
  CHECK(o.inner.width_m == 3.0);

  CHECK(registry.missing_rename_target().empty());
  SettingsRegistry dangling;
  dangling.root().renamed("gone", "nowhere");
  CHECK(dangling.missing_rename_target() == "gone");
  dangling.follow_renamed_keys();
  CHECK(dangling.apply("gone", "1", "log").message() == "log: setting 'gone' is now 'nowhere'");

  Outer twice;
  SettingsRegistry duplicated;
  twice.declare_settings(duplicated.root());
  twice.inner.declare_settings(duplicated.root().scope("outer").scope("inner"));
  CHECK(duplicated.duplicate_key() == "outer.inner.width_m");
}

TEST_CASE("every key of a run is declared once, and its text is a file that reads back exactly") {
  engine::EngineOptions engine;
  fsm::MissionOptions mission;
  SettingsRegistry registry;
  engine::declare_run_settings(engine, mission, registry);
  CHECK(registry.duplicate_key().empty());
  CHECK(registry.missing_rename_target().empty());
  CHECK(std::string(registry.kind_of("sae.beta")) == "renamed");
  CHECK(std::string(registry.kind_of("sae.lighthouse_turns")) == "integer");
  // The keys the issue names: FE's own, the shared beta, the extractor's cap.
  for (const char* key : {"explore.beta", "explore.zeta", "fe.max_exploration_s",
                          "fe.initial_look_around", "sae.T0_s", "visual.max_features",
                          "kidnap.tolerance_cells", "keyframe.capacity", "odometry.wheel_base_m"})
    CHECK(registry.contains(key));

  // Odd values in every kind, through a file, then the text again: the same bytes.
  engine.map.resolution_m = 0.1 + 0.2;  // 0.30000000000000004
  engine.keyframes.capacity = 12345;
  engine.visual.enabled = false;
  mission.exploration.explorer.cost.beta_m_per_rad = 1.0 / 3.0;
  mission.sae.lighthouse_turns = 3;
  const std::string text = engine::run_settings_text(engine, mission);
  CHECK(text.find("map.resolution_m = 0.30000000000000004  # m\n") != std::string::npos);
  CHECK(text.find("explore.beta = 0.3333333333333333  # m/rad\n") != std::string::npos);
  engine::EngineOptions engine_back;
  fsm::MissionOptions mission_back;
  SettingsRegistry back;
  engine::declare_run_settings(engine_back, mission_back, back);
  REQUIRE(engine::read_config_lines(
      write_file("list.conf", text),
      [&back](const std::string& k, const std::string& v, const std::string& where) {
        return back.apply(k, v, where);
      }));
  CHECK(engine::run_settings_text(engine_back, mission_back) == text);
  CHECK(engine_back.map.resolution_m == engine.map.resolution_m);
  CHECK(mission_back.exploration.explorer.cost.beta_m_per_rad == 1.0 / 3.0);
  CHECK(engine_back.keyframes.capacity == 12345);
  CHECK_FALSE(engine_back.visual.enabled);
  CHECK(mission_back.sae.lighthouse_turns == 3);
}

TEST_CASE("settings valid alone but meaningless together are refused where the modules meet") {
  engine::EngineOptions engine;
  fsm::MissionOptions mission;
  REQUIRE(engine::check_settings_together(engine, mission));
  mission.sae.alc.view_score_threshold = 500;  // the extractor keeps at most 500 features
  const Status s = engine::check_settings_together(engine, mission);
  REQUIRE_FALSE(s);
  CHECK(s.message().find("sae.view_score_threshold = 500 features is not below "
                         "visual.max_features = 500") != std::string::npos);
  engine.visual.perception.features.max_features = 501;
  CHECK(engine::check_settings_together(engine, mission));
}
