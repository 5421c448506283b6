// Record and replay through the tools as a user runs them: sae-sim --record, then sae-replay on
// the log as written, cut off, with a flipped byte, with a changed planner setting and with an
// altered configuration record; each with its message and exit code.
#include <sys/stat.h>
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "platform/replay/log_reader.hpp"
#include "platform/replay/record_ring.hpp"
#include "tests/support.hpp"
#include "tools/common/exit_codes.hpp"

using namespace sae;

namespace {

using Result = test::ToolRun;

Result run(const std::string& command_line) { return test::run_tool(command_line); }

std::vector<std::uint8_t> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<std::uint8_t>((std::istreambuf_iterator<char>(in)),
                                   std::istreambuf_iterator<char>());
}
void write_bytes(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
}

std::string json_text(const std::string& json, const std::string& key) {
  const auto at = json.find("\"" + key + "\": \"");
  if (at == std::string::npos) return "";
  const auto start = at + key.size() + 5;
  return json.substr(start, json.find('"', start) - start);
}

// Records one run into dir/run.log; returns its summary.json.
std::string record(const std::string& arguments, const std::string& dir) {
  const Result r = run(test::tools_dir() + "/sae-sim " + arguments + " --quiet --out " + dir +
                       " --record " + dir + "/run.log");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  std::ifstream in(dir + "/summary.json");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Result run_replay(const std::string& log, const std::string& extra = "") {
  return run(test::tools_dir() + "/sae-replay " + log + " " + extra);
}

}  // namespace

TEST_CASE("sae-replay replays a recorded run tick for tick, and names what is wrong with a log") {
  const std::string dir = test::temporary_dir("replay-sae");
  const std::string summary = record("--generate 3 --seed 2 --duration-s 30", dir);
  const std::string log = dir + "/run.log";
  const std::string hash = json_text(summary, "output_hash");
  REQUIRE(hash.size() == 16);

  SECTION("recording leaves the run as it is") {
    CHECK(json_text(test::run_sae_sim_summary("--generate 3 --seed 2 --duration-s 30",
                                              "replay-unrecorded"),
                    "output_hash") == hash);
  }
  SECTION("as recorded: OK with every tick and the run's output hash") {
    const Result r = run_replay(log);
    INFO(r.output);
    CHECK(r.exit_code == 0);
    // 30 s at 10 Hz: ticks at 0.0 .. 30.0 s.
    CHECK(r.output.find("OK 301 ticks, output_hash " + hash + "\n") != std::string::npos);
  }
  SECTION("cut off: the complete ticks before the cut replay, and the offset is named") {
    const std::vector<std::uint8_t> bytes = read_bytes(log);
    replay::LogReader whole;
    REQUIRE(whole.open(bytes, log));
    // Cut inside the record that starts tick 200.
    const replay::LogEntry& first_of_200 = whole.entries()[whole.tick_end_entry(199) + 1];
    const std::string cut = dir + "/cut.log";
    write_bytes(cut, std::vector<std::uint8_t>(
                         bytes.begin(),
                         bytes.begin() + static_cast<std::ptrdiff_t>(first_of_200.offset + 10)));
    const Result r = run_replay(cut);
    INFO(r.output);
    CHECK(r.exit_code == 0);
    CHECK(r.output.find(cut + ": cut off at byte " + std::to_string(first_of_200.offset) +
                        " in tick 200 (an incomplete record): replaying the 199 complete ticks "
                        "before it") != std::string::npos);
    CHECK(r.output.find("OK 199 ticks, output_hash ") != std::string::npos);
  }
  SECTION("a flipped byte: exit 2 naming the record, its byte offset and its tick") {
    std::vector<std::uint8_t> bytes = read_bytes(log);
    replay::LogReader whole;
    REQUIRE(whole.open(bytes, log));
    const replay::LogEntry& e = whole.entries()[whole.tick_end_entry(100) + 3];  // in tick 101
    bytes[e.payload + e.length / 2] ^= 0x04;
    const std::string flipped = dir + "/flipped.log";
    write_bytes(flipped, bytes);
    const Result r = run_replay(flipped);
    INFO(r.output);
    CHECK(r.exit_code == 2);
    CHECK(r.output.find("sae-replay: " + flipped + ": record " + std::to_string(e.index) + " (" +
                        replay::record_type_name(e.type) + ") at byte " + std::to_string(e.offset) +
                        ", tick 101: CRC-32C 0x") != std::string::npos);
  }
  SECTION("a changed planner setting: exit 1 with the tick, the field and both values") {
    const Result r = run_replay(log, "--set motion.lookahead_m=0.5");
    INFO(r.output);
    CHECK(r.exit_code == 1);
    CHECK(r.output.find("DIVERGED at tick ") != std::string::npos);
    CHECK(r.output.find(": log 0x") != std::string::npos);
    CHECK(r.output.find(", replay 0x") != std::string::npos);
    CHECK(r.output.find("first differing sub-hash: motion_hash (log 0x") != std::string::npos);
  }
  SECTION("an altered configuration record: exit 1") {
    // Rewrites the config record (valid CRC) with a changed planner constant, as a log from a
    // build with another default would carry.
    const std::vector<std::uint8_t> bytes = read_bytes(log);
    replay::LogReader whole;
    REQUIRE(whole.open(bytes, log));
    replay::ConfigRecord config = whole.metadata().config;
    const std::string key = "motion.lookahead_m = ";
    const auto at = config.engine_config.find(key);
    REQUIRE(at != std::string::npos);
    const auto end = config.engine_config.find('\n', at);
    config.engine_config.replace(at, end - at, key + "0.5");
    // The config record is the second record, right after the build record.
    std::size_t offset = replay::kLogHeaderBytes;
    std::size_t config_start = 0, config_end = 0;
    for (int i = 0; i < 2; ++i) {
      const std::uint32_t length = bytes[offset + 4] | (bytes[offset + 5] << 8) |
                                   (bytes[offset + 6] << 16) |
                                   (static_cast<std::uint32_t>(bytes[offset + 7]) << 24);
      if (i == 1) config_start = offset;
      offset += replay::kRecordHeaderBytes + length + replay::kRecordTrailerBytes;
      if (i == 1) config_end = offset;
    }
    REQUIRE(bytes[config_start] == static_cast<std::uint8_t>(replay::RecordType::config));
    replay::RecordRing ring;
    REQUIRE(ring.reserve(1u << 16));
    REQUIRE(ring.write(config));
    std::vector<std::uint8_t> record;
    ring.drain_to(record);
    std::vector<std::uint8_t> altered(bytes.begin(),
                                      bytes.begin() + static_cast<std::ptrdiff_t>(config_start));
    altered.insert(altered.end(), record.begin(), record.end());
    altered.insert(altered.end(), bytes.begin() + static_cast<std::ptrdiff_t>(config_end),
                   bytes.end());
    const std::string changed = dir + "/changed.log";
    write_bytes(changed, altered);
    const Result r = run_replay(changed);
    INFO(r.output);
    CHECK(r.exit_code == 1);
    CHECK(r.output.find("DIVERGED at tick ") != std::string::npos);
    CHECK(r.output.find("motion_hash") != std::string::npos);
  }
  SECTION("not a log, and bad arguments: exit 2") {
    write_bytes(dir + "/empty.log", {});
    const Result r = run_replay(dir + "/empty.log");
    CHECK(r.exit_code == 2);
    CHECK(r.output.find("not a sae replay log (no SAELOG header at byte 0)") != std::string::npos);
    CHECK(run_replay(log, "--bogus").exit_code == 2);
  }
}

TEST_CASE("sae-replay rebuilds the fe and route missions from the log") {
  for (const char* strategy : {"fe", "route"}) {
    const std::string dir = test::temporary_dir(std::string("replay-") + strategy);
    const std::string summary = record(std::string("--generate 1 --seed 7 --duration-s 25 ") +
                                           "--set visual.enabled=false --strategy " + strategy,
                                       dir);
    const Result r = run_replay(dir + "/run.log");
    INFO(strategy << ": " << r.output);
    CHECK(r.exit_code == 0);
    CHECK(r.output.find("OK 251 ticks, output_hash " + json_text(summary, "output_hash")) !=
          std::string::npos);
  }
}

TEST_CASE("sae-sim --record refuses what it cannot record") {
  const std::string dir = test::temporary_dir("replay-refuse");
  const Result r = run(test::tools_dir() + "/sae-sim --duration-s 5 --quiet --out " + dir +
                       " --record " + dir + "/no/such/folder/run.log");
  CHECK(r.exit_code == tools::kExitRunError);  // an output that cannot be written
  CHECK(r.output.find("--record: " + dir + "/no/such/folder/run.log: cannot create the log") !=
        std::string::npos);
}

TEST_CASE("sae-replay refuses what is not a log by name (exit 2), never crashes") {
  const std::string dir = test::temporary_dir("replay-refuse-input");
  std::filesystem::create_directories(dir + "/folder.log");
  REQUIRE(::mkfifo((dir + "/pipe.log").c_str(), 0644) == 0);
  const std::pair<std::string, std::string> refused[] = {
      {dir + "/folder.log", dir + "/folder.log: a folder, not a file"},  // was std::bad_alloc
      {"/dev/zero", "/dev/zero: a character device, not a file"},
      {dir + "/pipe.log", dir + "/pipe.log: a FIFO (named pipe), not a file"},
      {dir + "/absent.log", dir + "/absent.log: cannot open: no such file"}};
  for (const auto& [file, message] : refused) {
    const Result r = run_replay(file);
    INFO(file << ": " << r.output);
    CHECK(r.exit_code == tools::kExitBadInput);
    CHECK(r.output.find(message) != std::string::npos);
  }
  // A log cut off inside its first tick has nothing to replay: refused, not "diverged".
  record("--generate 1 --duration-s 2 --set visual.enabled=false", dir);
  const std::vector<std::uint8_t> bytes = read_bytes(dir + "/run.log");
  replay::LogReader whole;
  REQUIRE(whole.open(bytes, "run.log"));
  REQUIRE(whole.complete_ticks() > 2);
  std::size_t cut = 0;
  for (std::size_t n = bytes.size() / 2; n > 0; n /= 2) {
    replay::LogReader part;
    if (part.open(std::vector<std::uint8_t>(bytes.begin(), bytes.begin() + n), "part") &&
        part.truncated() && part.complete_ticks() == 0) {
      cut = n;
      break;
    }
  }
  REQUIRE(cut > 0);
  write_bytes(dir + "/first-tick.log",
              std::vector<std::uint8_t>(bytes.begin(), bytes.begin() + cut));
  const Result r = run_replay(dir + "/first-tick.log");
  INFO(r.output);
  CHECK(r.exit_code == tools::kExitBadInput);
  CHECK(r.output.find("before its first complete tick: nothing to replay") != std::string::npos);
}
