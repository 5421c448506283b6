// sae-run as a user runs it without the hardware: --probe lists every device with what is
// missing and exits non-zero; bad arguments and bad board files are refused with what and where.
#include <sys/stat.h>
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "tests/qcs605/fake_kernel.hpp"
#include "tests/support.hpp"
#include "tools/common/exit_codes.hpp"

using namespace sae;

namespace {
using Result = test::ToolRun;

Result run(const std::string& arguments) { return test::run_built_tool("sae-run", arguments); }

std::string example_board() {
  return test::source_dir() + "/platform/qcs605/boards/qcs605-devkit.board";
}
}  // namespace

TEST_CASE("sae-run --probe lists each device of the board and exits 1 when one is missing") {
  // A board whose every device path points into an empty folder.
  test::TemporaryFolder folder;
  std::ifstream in(example_board());
  std::stringstream text;
  text << in.rdbuf();
  std::string board = text.str();
  for (const std::string node : {"/dev/video2", "/dev/video4", "/dev/video5", "/dev/ttyHS1"})
    board.replace(board.find(node), node.size(), folder.path() + node);
  board += "sysfs_root = " + folder.path() + "/sys\n";
  folder.write("probe.board", board);
  folder.write("sys/bus/iio/devices/iio:device0/name", "ak8975\n");

  const Result r = run("--board " + folder.path() + "/probe.board --probe");
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.output, Catch::Contains("board qcs605-devkit") &&
                           Catch::Contains(folder.path() + "/dev/video2: cannot open: ENOENT") &&
                           Catch::Contains("no IIO device named 'bmi160'") &&
                           Catch::Contains("iio:device0 'ak8975'") &&
                           Catch::Contains(folder.path() + "/dev/ttyHS1") &&
                           Catch::Contains("5 of 5 devices missing or wrong"));
}

TEST_CASE("sae-run refuses bad arguments and bad board files (exit 2) by name") {
  Result r = run("");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("--board FILE is required"));
  r = run("--board x --frobnicate");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("unknown argument '--frobnicate'"));

  test::TemporaryFolder folder;
  folder.write("bad.board", "board.name = x\n\ndepth.width_px = -3\n");
  r = run("--board " + folder.path() + "/bad.board --probe");
  CHECK(r.exit_code == tools::kExitBadInput);
  CHECK_THAT(r.output, Catch::Contains("bad.board:3: key 'depth.width_px': '-3'"));

  r = run("--board " + example_board() + " --set engine.no_such_key=1");
  CHECK(r.exit_code == tools::kExitBadInput);
  CHECK_THAT(r.output, Catch::Contains("--set engine.no_such_key=1"));

  r = run("--list-board-keys");
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("base.command_time_to_live_s = 0.3  # s"));
}

TEST_CASE(
    "sae-run refuses a board or configuration that is not a file (exit 2) and checks --out "
    "before the devices (exit 3)") {
  test::TemporaryFolder folder;
  folder.write("folder.board/x", "");
  REQUIRE(::mkfifo((folder.path() + "/pipe.board").c_str(), 0644) == 0);
  const std::pair<std::string, std::string> refused[] = {
      {"--board " + folder.path() + "/folder.board --probe",
       "board file: " + folder.path() + "/folder.board: a folder, not a file"},
      {"--board /dev/zero --probe", "board file: /dev/zero: a character device, not a file"},
      {"--board " + folder.path() + "/pipe.board --probe", "pipe.board: a FIFO (named pipe)"},
      {"--board " + example_board() + " --config /dev/zero --probe",
       "configuration file: /dev/zero: a character device, not a file"},
      {"--board " + example_board() + " --config " + folder.path() + "/folder.board",
       "configuration file: " + folder.path() + "/folder.board: a folder, not a file"}};
  for (const auto& [arguments, message] : refused) {
    const Result r = run(arguments);
    INFO(arguments << "\n" << r.output);
    CHECK(r.exit_code == tools::kExitBadInput);
    CHECK_THAT(r.output, Catch::Contains(message));
  }
  folder.write("a-file", "x");
  const Result r = run("--board " + example_board() + " --out " + folder.path() + "/a-file");
  CHECK(r.exit_code == tools::kExitRunError);
  CHECK_THAT(r.output, Catch::Contains("--out " + folder.path() + "/a-file: not a folder"));
  CHECK_THAT(r.output, !Catch::Contains("/dev/video2"));  // refused before any device is opened
}
