#include <catch2/catch.hpp>
#include <fstream>

#include "engine/engine_options.hpp"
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
