// sae-eval --faults: the fault file's parser and the sweep's table (tools/sae-eval/fault_sweep).
#include <catch2/catch.hpp>
#include <cstdio>
#include <fstream>

#include "tools/sae-eval/fault_sweep.hpp"

using namespace sae;
using namespace sae::tools::eval;

namespace {
std::string write_file(const char* name, const std::string& text) {
  const std::string path = std::string("/tmp/sae_test_fault_sweep_") + name;
  std::ofstream(path) << text;
  return path;
}
}  // namespace

TEST_CASE("fault file: names and settings, comments and blank lines skipped") {
  std::vector<FaultSet> sets;
  const std::string path =
      write_file("good.txt",
                 "# comment\n\ncamera sim.faults.stereo_drop_probability=0.1\n"
                 "two sim.faults.kidnap_at_s=5 visual.test_wrong_candidate_fraction=0.05\n");
  REQUIRE(read_fault_sets(path, sets));
  REQUIRE(sets.size() == 2);
  CHECK(sets[0].name == "camera");
  CHECK(sets[0].settings == std::vector<std::string>{"sim.faults.stereo_drop_probability=0.1"});
  CHECK(sets[1].settings.size() == 2);
}

TEST_CASE("fault file: bad lines are refused with the file and line") {
  const auto refused = [](const char* name, const std::string& text, const char* expected) {
    std::vector<FaultSet> sets;
    const Status s = read_fault_sets(write_file(name, text), sets);
    INFO(s.message());
    CHECK(!s);
    CHECK(s.message().find(expected) != std::string::npos);
  };
  refused("none.txt", "none sim.faults.kidnap_at_s=1\n", "line 1");
  refused("twice.txt", "a x=1\na y=2\n", "appears twice");
  refused("nopair.txt", "a\n", "no KEY=VALUE");
  refused("badpair.txt", "a x=1 y\n", "'y' is not KEY=VALUE");
  refused("badname.txt", "a/b x=1\n", "may hold only");
  refused("empty.txt", "# nothing\n", "no fault setting");
  std::vector<FaultSet> sets;
  CHECK(!read_fault_sets("/nonexistent/faults.txt", sets));
}

TEST_CASE("fault table: success per set and its change from the fault-free set, in points") {
  const auto result = [](const char* strategy, bool success) {
    EpisodeResult r;
    r.world = "w";
    r.seed = 1;
    r.strategy = strategy;
    r.ok = true;
    std::string json =
        std::string("{\"success\": ") + (success ? "true" : "false") +
        ", \"mission_completed\": true, \"coverage\": " + (success ? "0.95" : "0.5") +
        ", \"map_accuracy\": 0.95, \"return_home_error_m\": 0.1, "
        "\"tick_compute_ms\": {\"max\": 3.5}, \"tick_overruns\": 0}";
    REQUIRE(tools::parse_json(json, r.summary, "test"));
    return r;
  };
  std::vector<EpisodeResult> none{result("sae", true), result("sae", true)};
  none[1].seed = 2;
  std::vector<EpisodeResult> fault{result("sae", true), result("sae", false)};
  fault[1].seed = 2;
  std::vector<FaultRow> rows{fault_row("none", none, SuccessRule{}),
                             fault_row("camera", fault, SuccessRule{})};
  const std::string table = fault_table(rows, 5.0);
  INFO(table);
  CHECK(table.find("| none | sae | 2 | 0 | 100.0 % | - | 3.50 |") != std::string::npos);
  CHECK(table.find("| camera | sae | 2 | 0 | 50.0 % | -50.0 (over budget) |") != std::string::npos);
}
