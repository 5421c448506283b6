#include <sys/wait.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "algos/slam/graph_io.hpp"
#include "algos/slam/optimizer.hpp"
#include "hal/support/random.hpp"
#include "tests/refusal_check.hpp"
#include "tests/support.hpp"
#include "tools/common/exit_codes.hpp"

using namespace sae;
using namespace sae::algos::slam;

namespace {

Status read(const std::string& text, PoseGraph* graph, GraphFileInfo* info,
            GraphFileFormat format = GraphFileFormat::automatic) {
  return read_graph_text(text, "mem.g2o", format, graph, info);
}

// A graph and what its reader said of it.
struct ReadGraph {
  PoseGraph graph;
  GraphFileInfo info;
};

// Reads `text` (the format told by its tags), requiring it to be accepted.
ReadGraph read_accepted(const std::string& text) {
  ReadGraph read_back;
  REQUIRE(read(text, &read_back.graph, &read_back.info));
  return read_back;
}

void require_error(const std::string& text, const std::string& fragment) {
  PoseGraph graph;
  GraphFileInfo info;
  const Status s = read(text, &graph, &info);
  INFO(text);
  REQUIRE_FALSE(s);
  INFO(s.message());
  CHECK(s.message().find(fragment) != std::string::npos);
}

// The information both example files give their first edge: g2o's upper triangle 10 1 2 20 3 30,
// TORO's I_xx I_xy I_yy I_tt I_xt I_yt 10 1 20 30 2 3.
Eigen::Matrix3d first_edge_information() {
  Eigen::Matrix3d information;
  information << 10, 1, 2, 1, 20, 3, 2, 3, 30;
  return information;
}

}  // namespace

TEST_CASE("g2o reader: vertices, edges, information upper triangle, kinds") {
  const std::string text =
      "# comment\n"
      "VERTEX_SE2 0 0 0 0\n"
      "\n"
      "VERTEX_SE2 1 1.5 0.25 0.1\n"
      "VERTEX_SE2 5 2 1 -0.5\n"
      "EDGE_SE2 0 1 1.5 0.25 0.1 10 1 2 20 3 30\n"
      "EDGE_SE2 1 5 0.5 0.75 -0.6 1 0 0 1 0 1\n"
      "FIX 0\n";
  auto [graph, info] = read_accepted(text);
  CHECK(info.format == GraphFileFormat::g2o);
  CHECK(info.vertices == 3);
  CHECK(info.edges == 2);
  CHECK(info.skipped_records == 1);
  CHECK(info.has_vertices);
  REQUIRE(graph.node_count() == 3);
  CHECK(graph.node(2).external_id == 5);
  CHECK(graph.pose(1).x == 1.5);
  CHECK(graph.pose(2).yaw == -0.5);
  CHECK(graph.anchor() == 0);
  const PoseEdge& e = graph.edge(0);
  CHECK(e.from == 0);
  CHECK(e.to == 1);
  CHECK(e.kind == EdgeKind::odometry);
  CHECK(e.information == first_edge_information());
  CHECK(graph.edge(1).kind == EdgeKind::loop_closure);  // ids 1 -> 5
  CHECK(graph.edge(1).to == 2);
}

TEST_CASE("TORO reader: information order I_xx I_xy I_yy I_tt I_xt I_yt, unknown tags skipped") {
  const std::string text =
      "VERTEX2 0 0 0 0\n"
      "VERTEX2 1 1 0 0\n"
      "EDGE2 0 1 1 0 0 10 1 20 30 2 3\n"
      "EQUIV 0 1\n"
      "EQUIV 1 0\n";
  auto [graph, info] = read_accepted(text);
  CHECK(info.format == GraphFileFormat::toro);
  CHECK(info.skipped_records == 2);
  CHECK(graph.edge(0).information == first_edge_information());
  // A TORO tag is refused when the file is explicitly read as g2o.
  PoseGraph other;
  test::check_refusal_names(read(text, &other, &info, GraphFileFormat::g2o), {"mem.g2o:1:"});
}

TEST_CASE("reader: a file without vertices is chained from odometry") {
  // Square: 0 -> 1 -> 2 -> 3, each 1 m then a left turn; loop closure 3 -> 0.
  const double h = kPi / 2;
  char buffer[512];
  std::snprintf(buffer, sizeof(buffer),
                "EDGE_SE2 0 1 1 0 %.17g 1 0 0 1 0 1\n"
                "EDGE_SE2 1 2 1 0 %.17g 1 0 0 1 0 1\n"
                "EDGE_SE2 2 3 1 0 %.17g 1 0 0 1 0 1\n"
                "EDGE_SE2 3 0 1 0 %.17g 1 0 0 1 0 1\n",
                h, h, h, h);
  auto [graph, info] = read_accepted(buffer);
  CHECK_FALSE(info.has_vertices);
  REQUIRE(graph.node_count() == 4);
  CHECK(graph.pose(0).x == 0.0);
  CHECK(graph.pose(1).x == Approx(1.0));
  CHECK(graph.pose(2).x == Approx(1.0));
  CHECK(graph.pose(2).y == Approx(1.0));
  CHECK(graph.pose(3).x == Approx(0.0).margin(1e-12));
  CHECK(graph.pose(3).y == Approx(1.0));
  CHECK(graph.pose(3).yaw == Approx(-h));
  CHECK(chi2(graph) == Approx(0.0).margin(1e-20));
  CHECK(graph.edge(3).kind == EdgeKind::loop_closure);
}

TEST_CASE("reader: bad input is an error naming file:line and the problem") {
  const std::string v01 = "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\n";
  require_error("", "no VERTEX or EDGE records");
  require_error("# only a comment\n\n", "no VERTEX or EDGE records");
  require_error(v01 + "EDGE_SE2 0 1 nan 0 0 1 0 0 1 0 1\n",
                "mem.g2o:3: EDGE_SE2: field 3 'nan' is not finite");
  require_error(v01 + "EDGE_SE2 0 1 1 0 0 inf 0 0 1 0 1\n", "mem.g2o:3:");
  require_error("VERTEX_SE2 0 0 -inf 0\n", "mem.g2o:1: VERTEX_SE2: field 3 '-inf' is not finite");
  require_error(v01 + "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 -1\n",
                "mem.g2o:3: EDGE_SE2 0 1: information matrix is not positive definite");
  require_error(v01 + "EDGE_SE2 0 1 1 0 0 1 2 0 1 0 1\n", "not positive definite");
  // Finite and positive definite, but absurd: an entry of 1e300 (its square overflows in the
  // normal equations), in either format, and a matrix whose eigenvalues span 1e20.
  require_error(v01 + "EDGE_SE2 0 1 1 0 0 1e300 0 0 1e300 0 1e300\n",
                "mem.g2o:3: EDGE_SE2 0 1: information field 6 '1e300' is beyond 1e15");
  require_error(v01 + "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 2e15\n", "field 11 '2e15' is beyond 1e15");
  require_error("VERTEX2 0 0 0 0\nVERTEX2 1 1 0 0\nEDGE2 0 1 1 0 0 1 0 1 -1e16 0 0\n",
                "mem.g2o:3: EDGE2 0 1: information field 9 '-1e16' is beyond 1e15");
  require_error(v01 + "EDGE_SE2 0 1 1 0 0 1e10 0 0 1e-10 0 1\n",
                "mem.g2o:3: EDGE_SE2 0 1: information matrix is nearly singular (eigenvalues "
                "1e-10 to 1e+10, a ratio under 1e-15)");
  require_error(v01 + "EDGE_SE2 0 1 1 0 0 -5 0 0 1 0 1\n",
                "mem.g2o:3: EDGE_SE2 0 1: information matrix is not positive definite");
  require_error(v01 + "EDGE_SE2 0 7 1 0 0 1 0 0 1 0 1\n",
                "mem.g2o:3: edge 0 -> 7 references vertex id 7");
  require_error(v01 + "VERTEX_SE2 1 2 0 0\n",
                "mem.g2o:3: duplicate vertex id 1 (first defined on line 2)");
  require_error(v01 + "EDGE_SE2 1 1 1 0 0 1 0 0 1 0 1\n",
                "mem.g2o:3: EDGE_SE2: edge from vertex 1 to itself");
  require_error(v01 + "EDGE_SE2 0 1 1 0 0 1 0 0 1 0\n",
                "mem.g2o:3: EDGE_SE2 needs 11 fields, found 10");
  require_error("VERTEX_SE2 -3 0 0 0\n",
                "mem.g2o:1: VERTEX_SE2: id '-3' is not a non-negative integer");
  require_error("VERTEX_SE2 1.5 0 0 0\n", "id '1.5'");
  require_error("VERTEX_SE2 0 0 0 abc\n", "mem.g2o:1: VERTEX_SE2: field 4 'abc' is not a number");
  require_error("VERTEX_SE2 0 0 0 0\nVERTEX2 1 0 0 0\n",
                "mem.g2o:2: tag VERTEX2 mixes g2o and TORO");
  // Disconnected, no vertices: chaining cannot reach node 2.
  require_error("EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\nEDGE_SE2 2 3 1 0 0 1 0 0 1 0 1\n", "disconnected");
  PoseGraph graph;
  GraphFileInfo info;
  const Status missing =
      read_graph_file("/nonexistent/x.g2o", GraphFileFormat::automatic, &graph, &info);
  REQUIRE_FALSE(missing);
  CHECK(missing.message().find("/nonexistent/x.g2o: cannot open") != std::string::npos);
}

TEST_CASE("g2o writer: round trip is bit-identical") {
  const std::string text =
      "VERTEX_SE2 3 0.1 0.2 0.3\n"
      "VERTEX_SE2 4 1.123456789012345 -2.5 3.0\n"
      "EDGE_SE2 3 4 0.333333333333333 0.1 -0.2 11 0.5 0.25 12 0.125 13\n";
  auto [graph, info] = read_accepted(text);
  const std::string dir = test::temporary_dir("slam_graph_io");
  const std::string path = dir + "/out.g2o";
  REQUIRE(write_g2o(path, graph));
  PoseGraph again;
  REQUIRE(read_graph_file(path, GraphFileFormat::g2o, &again, &info));
  REQUIRE(again.node_count() == 2);
  for (std::size_t i = 0; i < 2; ++i) {
    CHECK(again.node(i).external_id == graph.node(i).external_id);
    CHECK(again.pose(i).x == graph.pose(i).x);
    CHECK(again.pose(i).y == graph.pose(i).y);
    CHECK(again.pose(i).yaw == graph.pose(i).yaw);
  }
  CHECK(again.edge(0).information == graph.edge(0).information);
  CHECK(again.edge(0).measurement.x == graph.edge(0).measurement.x);
  CHECK(write_g2o(dir + "/no/such/dir.g2o", graph).message().find("cannot open") !=
        std::string::npos);
}

TEST_CASE("sae-pgo: one summary line, non-zero exit on bad input and bad flags") {
  const std::string tool = test::tools_dir() + "/sae-pgo";
  // Built with the tests (a dependency in tests/CMakeLists.txt): its absence is a failure.
  INFO(tool << " not built");
  REQUIRE(std::filesystem::exists(tool));
  const std::string dir = test::temporary_dir("slam_pgo");
  {
    std::ofstream f(dir + "/square.g2o");
    f << "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1.2 0.1 0.05\nVERTEX_SE2 2 1.1 0.9 1.7\n"
         "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\nEDGE_SE2 1 2 0 1 1.5707963267948966 1 0 0 1 0 1\n"
         "EDGE_SE2 0 2 1 1 1.5707963267948966 1 0 0 1 0 1\n";
    std::ofstream bad(dir + "/bad.g2o");
    bad << "VERTEX_SE2 0 0 0 0\nEDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n";
  }
  auto run = [&](const std::string& args, std::string* out) {
    const std::string command = tool + " " + args + " >" + dir + "/stdout 2>" + dir + "/stderr";
    const int rc = std::system(command.c_str());
    std::ifstream o(dir + "/stdout"), e(dir + "/stderr");
    std::string line, all;
    while (std::getline(o, line)) all += line + "\n";
    while (std::getline(e, line)) all += "ERR " + line + "\n";
    *out = all;
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  };
  std::string out;
  CHECK(run(dir + "/square.g2o --out " + dir + "/opt.g2o --robust dcs --init rotation", &out) ==
        tools::kExitOk);
  CHECK(out.rfind("vertices=3 edges=3 chi2_initial=", 0) == 0);
  CHECK(out.find("chi2_final=") != std::string::npos);
  CHECK(out.find("iterations=") != std::string::npos);
  CHECK(out.find("time_s=") != std::string::npos);
  CHECK(std::count(out.begin(), out.end(), '\n') == 1);
  CHECK(std::filesystem::exists(dir + "/opt.g2o"));
  CHECK(run(dir + "/bad.g2o", &out) != 0);
  CHECK(out.find("bad.g2o:2: edge 0 -> 1 references vertex id 1") != std::string::npos);
  CHECK(run(dir + "/square.g2o --robust tukey", &out) != 0);
  CHECK(out.find("--robust 'tukey'") != std::string::npos);
  CHECK(run(dir + "/square.g2o --max-iterations -3", &out) != 0);
  CHECK(run(dir + "/square.g2o --init", &out) != 0);
  CHECK(run(dir + "/square.g2o --frobnicate", &out) == tools::kExitBadInput);
  CHECK(run("", &out) == tools::kExitBadInput);
  // What is not a graph file is refused by name (exit 2), never read: a folder, a device that
  // never ends, an empty file, a record cut off, a record with an extra field.
  std::filesystem::create_directories(dir + "/folder.g2o");
  test::write_file(dir + "/empty.g2o", "");
  test::write_file(dir + "/cut.g2o", "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2 0 1 1 0");
  test::write_file(dir + "/extra.g2o",
                   "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2 0 1 1 0 0 1 0 0 1 0 1 9\n");
  test::write_file(dir + "/far.g2o",
                   "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1e308 0 0\nEDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n");
  test::write_file(dir + "/spin.g2o",
                   "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2 0 1 1 0 1e5 1 0 0 1 0 1\n");
  test::write_file(dir + "/heavy.g2o",
                   "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2 0 1 1 0 0 1e300 0 0 1 0 1\n");
  const std::pair<std::string, std::string> refused[] = {
      {dir + "/folder.g2o", dir + "/folder.g2o: a folder, not a file"},
      {"/dev/zero", "/dev/zero: a character device, not a file"},
      {dir + "/empty.g2o", "empty.g2o: no VERTEX or EDGE records"},
      {dir + "/cut.g2o", "cut.g2o:3: EDGE_SE2 needs 11 fields, found 4"},
      {dir + "/extra.g2o", "extra.g2o:3: EDGE_SE2 needs 11 fields, found 12"},
      {dir + "/far.g2o", "far.g2o:2: VERTEX_SE2: field 2 '1e308' is beyond 1e6 m"},
      {dir + "/spin.g2o", "spin.g2o:3: EDGE_SE2: field 5 '1e5' is beyond 1e4 rad"},
      {dir + "/heavy.g2o",
       "heavy.g2o:3: EDGE_SE2 0 1: information field 6 '1e300' is beyond 1e15"}};
  for (const auto& [file, message] : refused) {
    INFO(file);
    CHECK(run(file, &out) == tools::kExitBadInput);
    CHECK(out.find(message) != std::string::npos);
  }
  // --out that cannot be written is found before the optimisation (exit 3), not after it.
  CHECK(run(dir + "/square.g2o --out " + dir + "/no/such/folder/opt.g2o", &out) ==
        tools::kExitRunError);
  CHECK(out.find("--out " + dir + "/no/such/folder/opt.g2o: its folder") != std::string::npos);
  CHECK(out.find("vertices=") == std::string::npos);
}

TEST_CASE("reader: mutated files never crash; every failure names the file") {
  const std::string valid =
      "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0.1\nVERTEX_SE2 2 2 0.5 0.2\n"
      "EDGE_SE2 0 1 1 0 0.1 10 0 0 10 0 20\nEDGE_SE2 1 2 1 0.5 0.1 10 1 0 10 0 20\n"
      "EDGE_SE2 0 2 2 0.5 0.2 5 0 0 5 0 8\n";
  const char alphabet[] = "0123456789 .-+eE\nnaifVERTEX_SE2EDG#";
  Random random(17);
  int accepted = 0, rejected = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::string text = valid;
    const int mutations = 1 + static_cast<int>(random.below(4));
    for (int m = 0; m < mutations; ++m) {
      const std::size_t at = random.below(text.size());
      switch (random.below(3)) {
        case 0:
          text[at] = alphabet[random.below(sizeof(alphabet) - 1)];
          break;
        case 1:
          text.erase(at, 1 + random.below(8));
          break;
        default:
          text.insert(at, 1, alphabet[random.below(sizeof(alphabet) - 1)]);
          break;
      }
      if (text.empty()) text = "\n";
    }
    PoseGraph graph;
    GraphFileInfo info;
    const Status s = read(text, &graph, &info);
    if (s) {
      ++accepted;
      // Whatever was accepted is a well-formed graph: finite poses, valid edges.
      for (std::size_t k = 0; k < graph.edge_count(); ++k) {
        REQUIRE(information_is_valid(graph.edge(k).information));
        REQUIRE(graph.edge(k).from != graph.edge(k).to);
      }
      for (std::size_t i = 0; i < graph.node_count(); ++i) REQUIRE(std::isfinite(graph.pose(i).x));
    } else {
      ++rejected;
      REQUIRE(s.message().rfind("mem.g2o", 0) == 0);
    }
  }
  CHECK(accepted > 0);
  CHECK(rejected > 0);
}
