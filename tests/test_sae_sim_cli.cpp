// sae-sim as a user runs it: outputs on success, a message naming what and where plus a non-zero
// exit on bad input.
#include <sys/stat.h>
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "algos/slam/graph_io.hpp"
#include "tests/support.hpp"
#include "tests/turtlebot_map.hpp"
#include "tools/common/alignment.hpp"
#include "tools/common/exit_codes.hpp"
#include "tools/common/version.hpp"

using namespace sae;

namespace {
using Result = test::ToolRun;

Result run(const std::string& arguments) { return test::run_built_tool("sae-sim", arguments); }

std::string read(const std::string& path) { return test::read_file(path); }

struct TumPose {
  double t = 0.0, x = 0.0, y = 0.0;
};

// The stamp and position of every line of a TUM file (`t x y z qx qy qz qw`), read on its own so
// the check does not share the writer's code.
std::vector<TumPose> read_tum(const std::string& path) {
  std::vector<TumPose> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    TumPose p;
    double z = 0.0, qx = 0.0, qy = 0.0, qz = 0.0, qw = 0.0;
    fields >> p.t >> p.x >> p.y >> z >> qx >> qy >> qz >> qw;
    REQUIRE_FALSE(fields.fail());
    out.push_back(p);
  }
  return out;
}
}  // namespace

TEST_CASE("sae-sim writes every output file of a run") {
  const std::string out = test::temporary_dir("cli-ok");
  const Result r = run("--generate 3 --seed 2 --duration-s 40 --quiet --out " + out);
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  for (const char* f :
       {"map.png", "map.pgm", "map.yaml", "trajectory.tum", "trajectory_gt.tum",
        "keyframes_optimised.tum", "keyframes_gt.tum", "pose_graph.g2o", "summary.json"})
    CHECK(std::filesystem::file_size(out + "/" + f) > 0);
  const std::string summary = read(out + "/summary.json");
  for (const char* key :
       {"\"world\": \"generated:3\"", "\"seed\": 2", "\"strategy\"", "\"sim_time_s\"",
        "\"ticks\": ", "\"distance_m\"", "\"coverage\"", "\"map_accuracy\"", "\"ate_rmse_m\"",
        "\"collisions\"", "\"tick_compute_ms\"", "\"p99\"", "\"peak_memory_bytes\"",
        "\"output_hash\""})
    CHECK(summary.find(key) != std::string::npos);
  // 40 s at 10 Hz, ticks at 0.0 .. 40.0 s.
  CHECK(summary.find("\"ticks\": 401") != std::string::npos);
  // TUM lines: one per tick.
  const std::string tum = read(out + "/trajectory.tum");
  CHECK(std::count(tum.begin(), tum.end(), '\n') == 401);
  CHECK(read(out + "/map.pgm").rfind("P5", 0) == 0);
  CHECK(read(out + "/map.yaml").find("resolution: 0.050000") != std::string::npos);

  // ate_rmse_m recomputed from the two keyframe files as evo_ape (tum, no alignment) does:
  // poses matched by stamp, RMS of the position differences. With the similarity fitted to the
  // files' positions, ate_rmse_aligned_m and the scale (evo_ape --align --correct_scale).
  const std::vector<TumPose> estimate = read_tum(out + "/keyframes_optimised.tum");
  const std::vector<TumPose> truth = read_tum(out + "/keyframes_gt.tum");
  REQUIRE(estimate.size() == truth.size());
  REQUIRE(static_cast<double>(estimate.size()) == test::number_after(summary, "keyframes"));
  REQUIRE(estimate.size() >= 3);
  double sum = 0.0;
  std::vector<Point2> from, to;
  for (std::size_t i = 0; i < estimate.size(); ++i) {
    CHECK(estimate[i].t == truth[i].t);
    if (i > 0) CHECK(estimate[i].t > estimate[i - 1].t);
    sum += (estimate[i].x - truth[i].x) * (estimate[i].x - truth[i].x) +
           (estimate[i].y - truth[i].y) * (estimate[i].y - truth[i].y);
    from.push_back({estimate[i].x, estimate[i].y});
    to.push_back({truth[i].x, truth[i].y});
  }
  const double ate_from_files = std::sqrt(sum / static_cast<double>(estimate.size()));
  // The files print 6 decimals (half a micrometre of rounding per coordinate).
  CHECK(std::abs(ate_from_files - test::number_after(summary, "ate_rmse_m")) < 2e-6);
  CHECK(test::number_after(summary, "ate_rmse_m") > 0.0);
  const tools::Similarity2 fit = tools::fit_similarity(from, to);
  CHECK(std::abs(tools::rms_error_m(from, to, fit) -
                 test::number_after(summary, "ate_rmse_aligned_m")) < 2e-6);
  CHECK(test::number_after(summary, "ate_rmse_aligned_m") <= ate_from_files + 2e-6);
  CHECK(std::abs(fit.scale - test::number_after(summary, "alignment_scale")) < 1e-4);

  // The back-end's graph, readable by sae-pgo's reader: one vertex per keyframe.
  algos::slam::PoseGraph graph;
  algos::slam::GraphFileInfo info;
  REQUIRE(algos::slam::read_graph_file(out + "/pose_graph.g2o",
                                       algos::slam::GraphFileFormat::automatic, &graph, &info));
  CHECK(static_cast<double>(graph.node_count()) == test::number_after(summary, "keyframes"));
  CHECK(static_cast<double>(graph.edge_count()) ==
        test::number_at(summary, {"slam", "graph_edges"}));

  // 40 s is not a whole mission: success is false and says why, with the raw figures.
  CHECK(summary.find("\"success\": false") != std::string::npos);
  CHECK(summary.find("\"mission_completed\": false") != std::string::npos);
  CHECK(summary.find("\"failure_reason\": \"mission not completed") != std::string::npos);
  CHECK(test::number_after(summary, "map_accuracy_aligned") >= 0.0);
}

TEST_CASE("sae-sim refuses bad input with a message naming what and where") {
  Result r = run("--world /nonexistent/world.yaml --quiet");
  CHECK(r.exit_code != 0);
  CHECK(r.output.find("/nonexistent/world.yaml") != std::string::npos);

  const std::string dir = test::temporary_dir("cli-bad");
  std::ofstream(dir + "/broken.yaml") << "image: map.pgm\nresolution: fast\norigin: [0, 0, 0]\n";
  r = run("--world " + dir + "/broken.yaml --quiet");
  CHECK(r.exit_code != 0);
  CHECK(r.output.find("broken.yaml:2") != std::string::npos);

  std::ofstream(dir + "/plan.json") << "{\"verts\": [[0, 0], [4, 0], [4, 3]\n";  // unterminated
  r = run("--world " + dir + "/plan.json --quiet");
  CHECK(r.exit_code != 0);
  CHECK(r.output.find("plan.json:") != std::string::npos);

  std::ofstream(dir + "/cut.yaml")
      << "image: cut.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n"
         "occupied_thresh: 0.65\nfree_thresh: 0.196\n";
  std::ofstream(dir + "/cut.pgm", std::ios::binary) << "P5\n10 10\n255\n"
                                                    << std::string(20, '\xfe');  // truncated
  r = run("--world " + dir + "/cut.yaml --quiet");
  CHECK(r.exit_code != 0);
  CHECK(r.output.find("cut.pgm") != std::string::npos);

  r = run("--drift -1");
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("--drift") != std::string::npos);

  r = run("--frobnicate");
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("unknown argument '--frobnicate'") != std::string::npos);

  r = run("--set engine.memory_budget_bytes=2000000 --duration-s 1 --quiet --out " + dir);
  CHECK(r.exit_code != 0);
  CHECK(r.output.find("memory budget exceeded") != std::string::npos);
  CHECK(r.output.find("occupancy grid") != std::string::npos);

  r = run("--set map.resolution_m=-0.05 --quiet --out " + dir);
  CHECK(r.exit_code != 0);
  CHECK(r.output.find("resolution_m = -0.05 m") != std::string::npos);

  std::ofstream(dir + "/bad.conf") << "engine.control_rate_hz = 10\nengine.warp_drive = 1\n";
  r = run("--config " + dir + "/bad.conf --quiet --out " + dir);
  CHECK(r.exit_code != 0);
  CHECK(r.output.find("bad.conf:2: unknown setting 'engine.warp_drive'") != std::string::npos);
  // A file sets the mission's keys too, and names them as --set does.
  std::ofstream(dir + "/mission.conf") << "sae.max_discovery_s = 10\nexplore.beta = fast\n";
  r = run("--config " + dir + "/mission.conf --quiet --out " + dir);
  CHECK(r.exit_code == tools::kExitBadInput);
  CHECK(r.output.find("mission.conf:2: value 'fast' for explore.beta is not a finite number") !=
        std::string::npos);
  // A value the options refuse is named by the key as typed and where, before the struct field
  // the validation reports (beta_m_per_rad).
  r = run("--set explore.beta=-1 --duration-s 1 --quiet --out " + dir);
  CHECK(r.exit_code == tools::kExitBadInput);
  CHECK(r.output.find("--set explore.beta=-1: ") != std::string::npos);
  CHECK(r.output.find("beta_m_per_rad = -1 m/rad") != std::string::npos);
  std::ofstream(dir + "/refused.conf") << "map.width_m = 30\nexplore.beta = -2\n";
  r = run("--config " + dir + "/refused.conf --duration-s 1 --quiet --out " + dir);
  CHECK(r.exit_code == tools::kExitBadInput);
  CHECK(r.output.find("refused.conf:2: explore.beta = -2: ") != std::string::npos);
  // SAE's beta moved to explore.beta, which FE reads as well: the old key says where it went.
  r = run("--set sae.beta=0.7 --duration-s 1 --quiet --out " + dir);
  CHECK(r.exit_code == tools::kExitBadInput);
  CHECK(r.output.find("--set sae.beta=0.7: setting 'sae.beta' is now 'explore.beta'") !=
        std::string::npos);
  // Valid alone, meaningless together across modules: no keyframe scores above the extractor's
  // cap, so no lighthouse could be made.
  r = run("--set sae.view_score_threshold=600 --duration-s 1 --quiet --out " + dir);
  CHECK(r.exit_code == tools::kExitBadInput);
  CHECK(r.output.find("--set sae.view_score_threshold=600: sae.view_score_threshold = 600 "
                      "features is not below visual.max_features = 500") != std::string::npos);
  r =
      run("--set sae.view_score_threshold=600 --set visual.max_features=800 --duration-s 1 "
          "--quiet --out " +
          dir);
  CHECK(r.exit_code == 0);
  // Two settings each valid alone that meet wrongly: both named, with where each was set.
  r =
      run("--set map.log_odds_max=0.5 --set map.occupied_threshold=0.6 --duration-s 1 --quiet "
          "--out " +
          dir);
  CHECK(r.exit_code == tools::kExitBadInput);
  CHECK(r.output.find("the settings --set map.log_odds_max=0.5, --set "
                      "map.occupied_threshold=0.6 together: ") != std::string::npos);
  // The documented configuration for the industrial halls starts within its own budget (its
  // 72 m map alone would exceed the home's 64 MiB).
  r = run("--config " + test::source_dir() +
          "/tools/sae-eval/configs/halls.conf --duration-s 1 --quiet --out " + dir + "/halls");
  INFO(r.output);
  CHECK(r.exit_code == 0);
  r = run("--config " + test::source_dir() +
          "/tools/sae-eval/configs/halls.conf --set engine.memory_budget_bytes=67108864 "
          "--duration-s 1 --quiet --out " +
          dir + "/halls");
  CHECK(r.output.find("memory budget exceeded") != std::string::npos);

  // Saved maps: not a map, and a map cut short, are refused with what and where.
  std::ofstream(dir + "/notamap.saemap") << "hello, I am a text file\n";
  r = run("--load-map " + dir + "/notamap.saemap --duration-s 1 --quiet --out " + dir);
  CHECK(r.exit_code == tools::kExitBadInput);
  CHECK(r.output.find("notamap.saemap") != std::string::npos);
  CHECK(r.output.find("byte 0: not a saved map") != std::string::npos);
  r = run("--duration-s 5 --quiet --save-map " + dir + "/whole.saemap --out " + dir);
  REQUIRE(r.exit_code == 0);
  const std::string whole = read(dir + "/whole.saemap");
  REQUIRE(whole.size() > 1000);
  std::ofstream(dir + "/cut.saemap", std::ios::binary) << whole.substr(0, whole.size() / 2);
  r = run("--load-map " + dir + "/cut.saemap --duration-s 1 --quiet --out " + dir);
  CHECK(r.exit_code == tools::kExitBadInput);
  CHECK(r.output.find("cut.saemap") != std::string::npos);
  r = run("--load-map " + dir + "/whole.saemap --duration-s 5 --quiet --out " + dir);
  CHECK(r.exit_code == 0);
  CHECK(read(dir + "/summary.json").find("\"map_loaded\": true") != std::string::npos);
  test::check_tick_budgets(read(dir + "/summary.json"));  // the relocaliser's among them

  r = run("--textures plaid");
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("--textures") != std::string::npos);
  r = run("--set visual.loop_closure_enabled=sometimes --quiet --out " + dir);
  CHECK(r.exit_code == tools::kExitBadInput);
  CHECK(r.output.find("is not true or false") != std::string::npos);
  r = run("--set sae.gamma=fast --quiet --out " + dir);
  CHECK(r.exit_code == tools::kExitBadInput);
  CHECK(r.output.find("sae.gamma") != std::string::npos);
}

TEST_CASE("sae-sim runs on the AWS small-house ROS map") {
  if (!test::shared_data_available("maps/ros/aws_small_house/map.yaml")) return;
  const std::string out = test::temporary_dir("cli-aws");
  const Result r = run("--world " + test::shared_data_dir() +
                       "/maps/ros/aws_small_house/map.yaml --duration-s 60 --quiet --out " + out);
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK(read(out + "/summary.json").find("aws_small_house") != std::string::npos);
}

TEST_CASE("sae-sim relocalises at the world's fixed poses in a saved map") {
  CHECK(run("--relocalise-poses 5 --quiet").output.find("needs --load-map") != std::string::npos);
  if (!test::shared_data_available(test::kTurtlebotWorld)) return;
  const std::string world = test::turtlebot_world_argument();
  const std::string dir = test::temporary_dir("cli-reloc");
  test::explore_and_save_turtlebot_map(dir);
  // Two tests of the same map with other run seeds: the poses belong to the world, so both
  // place the robot at the same ten places.
  std::string outcomes[2];
  for (int k = 0; k < 2; ++k) {
    const std::string out = dir + "/reloc" + std::to_string(k);
    const Result r =
        run(world + " --load-map " + dir + "/map.saemap --relocalise-poses 10 --seed " +
            std::to_string(7 + k) + " --quiet --out " + out);
    REQUIRE(r.exit_code == 0);
    const std::string summary = read(out + "/summary.json");
    INFO(summary);
    CHECK(test::number_after(summary, "poses") == 10);
    CHECK(test::number_after(summary, "correct") >= 1);  // tb3 gave 15 of 50
    CHECK(test::number_after(summary, "wrong") == 0);
    CHECK(std::filesystem::exists(out + "/relocalisation.png"));
    const auto at = summary.find("\"outcomes\"");
    REQUIRE(at != std::string::npos);
    std::string places;
    for (auto p = summary.find("\"x_m\"", at); p != std::string::npos;
         p = summary.find("\"x_m\"", p + 1))
      places += summary.substr(p, 24);
    outcomes[k] = places;
  }
  CHECK(outcomes[0] == outcomes[1]);
}

TEST_CASE("sae-sim refuses what is not a file, empty, cut off, extra or absurd, by name (exit 2)") {
  const std::string dir = test::temporary_dir("cli-refuse");
  const std::string sim =
      test::tools_dir() + "/sae-sim --duration-s 1 --quiet --out " + dir + "/out ";
  const auto refused = [&](const std::string& arguments, const std::string& message) {
    const test::ToolRun r = test::run_tool(sim + arguments);
    INFO(arguments << "\n" << r.output);
    CHECK(r.exit_code == tools::kExitBadInput);
    CHECK(r.output.find(message) != std::string::npos);
  };
  const std::string yaml_tail = "resolution: 0.05\norigin: [0, 0, 0]\n";
  std::filesystem::create_directories(dir + "/folder.yaml");
  REQUIRE(::mkfifo((dir + "/pipe.yaml").c_str(), 0644) == 0);
  test::write_file(dir + "/device.yaml", "image: /dev/zero\n" + yaml_tail);
  test::write_file(dir + "/image-folder.yaml", "image: folder.yaml\n" + yaml_tail);
  test::write_file(dir + "/empty.yaml", "");
  test::write_file(dir + "/empty.json", "");
  test::write_file(dir + "/typo.yaml", "image: room.pgm\n" + yaml_tail + "ocupied_thresh: 0.6\n");
  test::write_file(dir + "/extra.yaml", "image: extra.pgm\n" + yaml_tail);
  test::write_file(dir + "/extra.pgm", "P5\n10 10\n255\n" + std::string(100, '\xfe') + "more");
  test::write_file(dir + "/extra2.yaml", "image: extra2.pgm\n" + yaml_tail);
  test::write_file(dir + "/extra2.pgm", "P2\n2 1\n255\n254 254 7\n");
  test::write_file(dir + "/huge.yaml", "image: huge.pgm\n" + yaml_tail);
  test::write_file(dir + "/huge.pgm", "P5\n100000 2000\n255\n");
  // 1 km x 1 km at 0.05 m: 4e8 cells, which would take minutes and gigabytes before a tick.
  test::write_file(dir + "/huge.json", "{\"verts\": [[0, 0], [1000, 0], [1000, 1000], [0, 1000]]}");

  refused("--world " + dir + "/folder.yaml", dir + "/folder.yaml: a folder, not a file");
  refused("--world " + dir + "/pipe.yaml", dir + "/pipe.yaml: a FIFO (named pipe), not a file");
  refused("--world " + dir + "/device.yaml",
          "device.yaml:1: image: /dev/zero: a character device, not a file");
  refused("--world " + dir + "/image-folder.yaml", "image-folder.yaml:1: image: ");
  refused("--world " + dir + "/empty.yaml", "empty.yaml: missing key 'image'");
  refused("--world " + dir + "/empty.json", "empty.json:1:1: unexpected end of input");
  refused("--world " + dir + "/typo.yaml", "typo.yaml:4: unknown key 'ocupied_thresh'");
  refused("--world " + dir + "/extra.yaml", "extra.pgm: byte 113: 4 bytes after the raster");
  refused("--world " + dir + "/extra2.yaml", "extra2.pgm: byte 19: data '7' after the 2 pixels");
  refused("--world " + dir + "/huge.yaml",
          "huge.pgm: image 100000 x 2000 pixels is more than the 16000000 cells");
  refused("--world " + dir + "/huge.json", "more than the 16000000 cells a world may have");
  refused("--config " + dir + "/folder.yaml", dir + "/folder.yaml: a folder, not a file");
  refused("--config /dev/zero", "configuration file: /dev/zero: a character device, not a file");
  refused("--load-map " + dir + "/folder.yaml", "--load-map: " + dir + "/folder.yaml: a folder");
  refused("--load-map /dev/zero", "--load-map: /dev/zero: a character device, not a file");
  refused("--load-map " + dir + "/pipe.yaml", "--load-map: " + dir + "/pipe.yaml: a FIFO");
  refused("--load-map " + dir + "/empty.json", "byte 0: truncated header");
}

TEST_CASE("sae-sim checks its outputs before the run and writes its own outputs first (exit 3)") {
  const std::string dir = test::temporary_dir("cli-outputs");
  const std::string sim = test::tools_dir() + "/sae-sim --quiet ";
  test::write_file(dir + "/a-file", "x");
  test::ToolRun r = test::run_tool(sim + "--duration-s 1 --out " + dir + "/a-file");
  CHECK(r.exit_code == tools::kExitRunError);
  CHECK(r.output.find("--out " + dir + "/a-file: not a folder") != std::string::npos);
  // A 600 s run would take minutes; refused at once, before the run, with nothing written.
  r = test::run_tool(sim + "--duration-s 600 --out " + dir + "/run --save-map " + dir +
                     "/no/such/folder/map.saemap");
  CHECK(r.exit_code == tools::kExitRunError);
  CHECK(r.output.find("--save-map " + dir + "/no/such/folder/map.saemap: its folder") !=
        std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir + "/run/summary.json"));
  r = test::run_tool(sim + "--duration-s 1 --out " + dir + "/run --save-map " + dir);
  CHECK(r.exit_code == tools::kExitRunError);
  CHECK(r.output.find("--save-map " + dir + ": a folder, not a file") != std::string::npos);
  r = test::run_tool(sim + "--duration-s 1 --out " + dir + "/run --save-frames " + dir + "/a-file");
  CHECK(r.exit_code == tools::kExitRunError);
  CHECK(r.output.find("--save-frames " + dir + "/a-file: not a folder") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir + "/run/summary.json"));
}

TEST_CASE("every tool answers --help and --version with exit 0, and an unknown flag with exit 2") {
  for (const char* tool : {"sae-sim", "sae-eval", "sae-run", "sae-replay", "sae-pgo"}) {
    const std::string path = test::tools_dir() + "/" + tool;
    test::ToolRun r = test::run_tool(path + " --version");
    INFO(tool << ": " << r.output);
    CHECK(r.exit_code == tools::kExitOk);
    CHECK(r.output.rfind(std::string(tool) + " " + tools::version_text() + "\n", 0) == 0);
    r = test::run_tool(path + " --help");
    CHECK(r.exit_code == tools::kExitOk);
    CHECK(r.output.find("usage: ") != std::string::npos);
    CHECK(r.output.find("Exit status: 0 ") != std::string::npos);
    r = test::run_tool(path + " --frobnicate");
    CHECK(r.exit_code == tools::kExitBadInput);
    CHECK(r.output.find("--frobnicate") != std::string::npos);
  }
}

TEST_CASE(
    "the tools' --version names the commit they were built from, not the one last configured") {
  // The description is written at build time into tools/common/generated/sae_git_describe.h of
  // the build tree (cmake/git_describe.cmake); --version must report that one. It once came from
  // configure time, so a build folder rebuilt after commits named an older commit, and sae-eval's
  // refusal of results from another build compares that name.
  const std::string header =
      test::read_file(test::tools_dir() + "/../tools/common/generated/sae_git_describe.h");
  const std::string key = "#define SAE_GIT_DESCRIBE \"";
  const std::size_t at = header.find(key);
  REQUIRE(at != std::string::npos);
  const std::size_t begin = at + key.size();
  const std::string built = header.substr(begin, header.find('"', begin) - begin);
  REQUIRE(!built.empty());
  const std::string version = tools::version_text();
  INFO("built from: " << built << ", version: " << version);
  const std::string suffix = " (" + built + ")";
  CHECK(version.size() > suffix.size());
  CHECK(version.compare(version.size() - suffix.size(), suffix.size(), suffix) == 0);
  // The checkout now, as git names it: another commit means these binaries were built before the
  // last commit (rebuild to compare); said, not failed.
  const test::ToolRun git = test::run_tool("git -C " + test::source_dir() + " describe --always");
  if (git.exit_code == 0 && !git.output.empty() &&
      built.rfind(git.output.substr(0, git.output.find('\n')), 0) != 0)
    WARN("the checkout is at " << git.output << "the tools were built from " << built);
}

TEST_CASE("sae-sim --load-map refuses a map of another world or settings (exit 2)") {
  const std::string dir = test::temporary_dir("cli-map-origin");
  const std::string sim = test::tools_dir() + "/sae-sim --quiet --duration-s 3 ";
  test::ToolRun r = test::run_tool(sim + "--generate 2 --save-map " + dir + "/home2.saemap --out " +
                                   dir + "/save");
  INFO(r.output);
  REQUIRE(r.exit_code == tools::kExitOk);
  r = test::run_tool(sim + "--generate 3 --load-map " + dir + "/home2.saemap --out " + dir + "/w");
  CHECK(r.exit_code == tools::kExitBadInput);
  CHECK(r.output.find("--load-map: " + dir +
                      "/home2.saemap: a map of world generated:2 (raster ") != std::string::npos);
  CHECK(r.output.find("this run's world is generated:3") != std::string::npos);
  r = test::run_tool(sim + "--generate 2 --set map.log_odds_hit=0.9 --load-map " + dir +
                     "/home2.saemap --out " + dir + "/s");
  CHECK(r.exit_code == tools::kExitBadInput);
  CHECK(r.output.find("home2.saemap: saved with settings 'map.resolution_m = 0.05") !=
        std::string::npos);
  CHECK(r.output.find("this run has 'map.resolution_m = 0.05") != std::string::npos);
  CHECK(r.output.find("map.log_odds_hit = 0.9") != std::string::npos);
  // The same world and settings load (another run seed is another run, not another map).
  r = test::run_tool(sim + "--generate 2 --seed 5 --load-map " + dir + "/home2.saemap --out " +
                     dir + "/ok");
  CHECK(r.exit_code == tools::kExitOk);
}

TEST_CASE("sae-sim --list-settings prints a file that --config reads back unchanged") {
  const std::string dir = test::temporary_dir("sae-sim-list-settings");
  const Result defaults = run("--list-settings");
  REQUIRE(defaults.exit_code == 0);
  // Every kind of key is in it, FE's and the shared exploration's among them (issue 19).
  for (const char* line : {"map.resolution_m = 0.05  # m\n", "keyframe.capacity = 6144  #",
                           "visual.enabled = true\n", "explore.beta = 0.5  # m/rad\n",
                           "fe.initial_look_around = true\n", "sae.T0_s = 120  # s\n"})
    CHECK(defaults.output.find(line) != std::string::npos);
  std::ofstream(dir + "/defaults.conf") << defaults.output;
  const Result again = run("--config " + dir + "/defaults.conf --list-settings");
  REQUIRE(again.exit_code == 0);
  CHECK(again.output == defaults.output);

  // Changed values through --set, printed, read back by --config: the same text again, and only
  // the lines that were set differ from the defaults.
  const Result changed =
      run("--set explore.beta=0.3333333333333333 --set keyframe.capacity=4096 --set "
          "slam.scan_match_edges=true --set sae.lighthouse_turns=2 --list-settings");
  REQUIRE(changed.exit_code == 0);
  CHECK(changed.output.find("explore.beta = 0.3333333333333333  # m/rad\n") != std::string::npos);
  std::ofstream(dir + "/changed.conf") << changed.output;
  const Result changed_again = run("--config " + dir + "/changed.conf --list-settings");
  REQUIRE(changed_again.exit_code == 0);
  CHECK(changed_again.output == changed.output);
  std::istringstream a(defaults.output), b(changed.output);
  std::string line_a, line_b;
  int differing = 0;
  while (std::getline(a, line_a) && std::getline(b, line_b)) differing += line_a != line_b;
  CHECK(differing == 4);
}
