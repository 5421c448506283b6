// Validation on the public pose graphs of shared/data (MANIFEST.md section 6.3): the loader plus
// chi2 at the file's initial guess, the optimum reached from the file's own guess (odometry
// chaining where the file has no vertices) with Gauss-Newton, and the chi2 that sae-pgo with no
// options (rotation-first start, Levenberg-Marquardt) reaches, which must be the lowest known on
// every graph within 1e-4 relative. Prints one row per dataset; skips when the data is absent.
#include <algorithm>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "algos/slam/graph_io.hpp"
#include "algos/slam/optimizer.hpp"
#include "algos/slam/restarting_optimizer.hpp"
#include "tests/support.hpp"
#include "tests/test_slam_synthetic.hpp"

using namespace sae;
using namespace sae::algos::slam;

namespace {

struct Reference {
  const char* file;
  std::size_t poses, edges;
  double chi2_initial;  // at the file's initial guess (odometry chaining without vertices)
  double chi2_optimum;  // "g2o chi2 (start: file/odometry)", the lowest chi2 known
  // Whether Gauss-Newton from the file's own guess reaches chi2_optimum (sesync/MIT: it does not).
  bool file_start_reaches_optimum = true;
};

constexpr double kNoReference = std::numeric_limits<double>::quiet_NaN();

// MANIFEST.md 6.3, last two columns. The two files without VERTEX lines (CSAIL, manhattan) do not
// reproduce the table's "chi2 at the file's initial guess" (12149.1 and 5.97708e+08): chaining
// X0 = 0, X_{k+1} = X_k Z_{k,k+1} gives 2218642.0858308 and 23318531317.473213, here and in an
// independent Python script (math module only, written for this check); every odometry edge then
// has zero error, so the difference cannot be a chaining mistake. Those two rows therefore check
// the independently computed values; the optimum columns match the table.
const Reference kReferences[] = {
    {"posegraph/sesync/CSAIL.g2o", 1045, 1172, 2218642.0858308, 40.555129},
    // Not in MANIFEST 6.3 (no independent chi2 at the file's guess). 41.1632688 is the lowest chi2
    // any start reaches here (rotation-first with LM or GN; the file's guess and odometry chaining
    // end at 770.663502 with both); uncertified, like every chi2 of 6.3.
    {"posegraph/sesync/MIT.g2o", 808, 827, kNoReference, 41.1632688, false},
    {"posegraph/sesync/ais2klinik.g2o", 15115, 16727, 1.29739e+06, 172.81558},
    {"posegraph/sesync/city10000.g2o", 10000, 20687, 6.54163e+08, 511.98516},
    {"posegraph/sesync/intel.g2o", 1728, 2512, 551.736, 45.004696},
    {"posegraph/sesync/manhattan.g2o", 3500, 5453, 23318531317.473213, 3549.0368},
    {"posegraph/carlone/input_INTEL_g2o.g2o", 1228, 1483, 5.14972e+06, 215.83023},
    {"posegraph/carlone/input_M3500_g2o.g2o", 3500, 5453, 2.56667e+06, 137.91295},
    {"posegraph/g2o/intel.g2o", 943, 1837, 1331.5, 546.46111},
    {"posegraph/g2o/manhattanOlson3500.g2o", 3500, 5598, 69142.9, 146.07661},
    {"posegraph/hogman/w10000.graph", 10000, 64311, 6.88089e+06, 171545.45},
    {"posegraph/gtsam/w100.graph", 100, 300, 76.9527, 1.1378252},
    {"posegraph/gtsam/noisyToyGraph.txt", 4, 5, 0.783275, 0.13665202},
    {"posegraph/gtsam/pose2example.txt", 11, 12, 6.85239, 1.0989337},
};

// The table prints 6 significant digits for the initial chi2 and 8 for the optimum; compare to
// half a unit in the last printed digit (plus the 1e-6 / 1e-5 relative targets of the brief).
double printed_tolerance(double value, int digits) {
  const double exponent = std::floor(std::log10(std::abs(value)));
  return 0.5 * std::pow(10.0, exponent - (digits - 1));
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

OptimizeSummary run(PoseGraph& graph, Algorithm algorithm, Optimizer* optimizer) {
  OptimizerOptions o = test::options_for_size(graph);
  o.algorithm = algorithm;
  REQUIRE(optimizer->reserve(o));
  return optimizer->optimize(graph, 200);
}

struct PgoRun {
  int exit_code = -1;
  std::string line;  // the one summary line
  double chi2_final = std::numeric_limits<double>::quiet_NaN();
  double seconds = 0.0;
};

// Runs the sae-pgo binary with no options on `path` (the default is what is under test).
PgoRun run_sae_pgo(const std::string& path) {
  PgoRun run;
  const std::string tool = test::tools_dir() + "/sae-pgo";
  REQUIRE(std::filesystem::exists(tool));
  const std::string out = test::temporary_dir("slam_datasets_pgo") + "/stdout";
  const auto start = std::chrono::steady_clock::now();
  run.exit_code = std::system((tool + " '" + path + "' >" + out + " 2>&1").c_str());
  run.seconds = seconds_since(start);
  std::ifstream f(out);
  std::getline(f, run.line);
  const std::size_t at = run.line.find("chi2_final=");
  if (at != std::string::npos) run.chi2_final = std::strtod(run.line.c_str() + at + 11, nullptr);
  return run;
}

}  // namespace

TEST_CASE(
    "datasets: chi2 at the initial guess, GN from the file, and sae-pgo's default reach MANIFEST "
    "6.3") {
  for (const Reference& ref : kReferences) {
    if (!test::shared_data_available(ref.file)) continue;
    INFO(ref.file);
    const std::string path = test::shared_data_dir() + "/" + ref.file;
    PoseGraph graph;
    GraphFileInfo info;
    auto start = std::chrono::steady_clock::now();
    const Status loaded = read_graph_file(path, GraphFileFormat::automatic, &graph, &info);
    const double load_s = seconds_since(start);
    INFO(loaded.message());
    REQUIRE(loaded);
    CHECK(graph.node_count() == ref.poses);
    CHECK(graph.edge_count() == ref.edges);
    const double chi2_initial = chi2(graph);
    if (!std::isnan(ref.chi2_initial)) {
      const double initial_tolerance =
          std::max(1e-6 * ref.chi2_initial, printed_tolerance(ref.chi2_initial, 6));
      CHECK(std::abs(chi2_initial - ref.chi2_initial) <= initial_tolerance);
    }

    // Gauss-Newton from the file's own guess.
    PoseGraph gn = test::copy_of(graph);
    Optimizer gn_optimizer;
    start = std::chrono::steady_clock::now();
    const OptimizeSummary gn_summary = run(gn, Algorithm::gauss_newton, &gn_optimizer);
    const double gn_s = seconds_since(start);
    const double gn_chi2 = chi2(gn);
    CHECK(gn_summary.state == OptimizerState::converged);
    if (ref.file_start_reaches_optimum) {
      CHECK(std::abs(gn_chi2 - ref.chi2_optimum) <= 1e-5 * ref.chi2_optimum);
    } else {
      // A local minimum: what the default start exists to avoid.
      CHECK(gn_chi2 > 10.0 * ref.chi2_optimum);
    }

    // The optimiser's own rotation-first start (no allocation, one factorisation per phase, what
    // the engine's back-end runs) equals initialize_rotation_first's.
    {
      PoseGraph reference = test::copy_of(graph);
      REQUIRE(initialize_rotation_first(reference));
      PoseGraph in_place = test::copy_of(graph);
      OptimizerOptions o = test::options_for_size(in_place);
      Optimizer optimizer;
      REQUIRE(optimizer.reserve(o));
      REQUIRE(optimizer.rotation_first_phase(in_place, 0));
      REQUIRE(optimizer.rotation_first_phase(in_place, 1));
      double worst_m = 0.0, worst_rad = 0.0;
      for (std::size_t i = 0; i < graph.node_count(); ++i) {
        const Pose2 a = reference.pose(i), b = in_place.pose(i);
        worst_m = std::max(worst_m, std::hypot(a.x - b.x, a.y - b.y));
        worst_rad = std::max(worst_rad, std::abs(wrap_angle(a.yaw - b.yaw)));
      }
      INFO("rotation-first in place: worst " << worst_m << " m, " << worst_rad << " rad");
      // The translation system is ill-conditioned on some files (carlone/input_INTEL: 0.17 mm
      // between the two factorisation orders) while the chi2 agrees to 1e-9.
      CHECK(worst_m < 1e-3);
      CHECK(worst_rad < 1e-9);
      CHECK(std::abs(chi2(in_place) - chi2(reference)) <= 1e-9 * chi2(reference));
    }

    // sae-pgo with no options.
    const PgoRun pgo = run_sae_pgo(path);
    INFO(pgo.line);
    REQUIRE(pgo.exit_code == 0);
    CHECK(pgo.line.find(" init=rotation state=converged") != std::string::npos);
    CHECK(std::abs(pgo.chi2_final - ref.chi2_optimum) <= 1e-4 * ref.chi2_optimum);
    std::printf(
        "%-40s load=%.3fs chi2_file=%.9g | GN/file: chi2=%.9g it=%d t=%.3fs | sae-pgo default: "
        "chi2=%.9g t=%.3fs | ref=%.9g\n",
        ref.file, load_s, chi2_initial, gn_chi2, gn_summary.iterations, gn_s, pgo.chi2_final,
        pgo.seconds, ref.chi2_optimum);
  }
}

// Levenberg-Marquardt from odometry chaining on sesync/manhattan: with g2o-style identity damping
// (lambda0 = 1e-5 max diag H) it stops in a local minimum (146120.669 on this machine); with the
// default Marquardt damping (D = diag H) it reaches the optimum of MANIFEST 6.3.
TEST_CASE("datasets: LM damping on sesync/manhattan from odometry chaining") {
  const char* file = "posegraph/sesync/manhattan.g2o";
  if (!test::shared_data_available(file)) return;
  PoseGraph loaded;
  GraphFileInfo info;
  REQUIRE(read_graph_file(test::shared_data_dir() + "/" + file, GraphFileFormat::automatic, &loaded,
                          &info));
  for (bool marquardt : {false, true}) {
    PoseGraph graph = test::copy_of(loaded);
    OptimizerOptions o = test::options_for_size(graph);
    o.lm_marquardt_scaling = marquardt;
    o.lm_initial_lambda_scale = marquardt ? 1e-8 : 1e-5;
    Optimizer optimizer;
    REQUIRE(optimizer.reserve(o));
    const OptimizeSummary summary = optimizer.optimize(graph, 200);
    CHECK(summary.state == OptimizerState::converged);
    if (marquardt) {
      CHECK(std::abs(chi2(graph) - 3549.0368) <= 1e-5 * 3549.0368);
    } else {
      CHECK(chi2(graph) > 10.0 * 3549.0368);
    }
  }
}

// The engine's back-end (algos/slam/slam_backend.cpp) never starts over from scratch: each keyframe
// enters at the previous estimate composed with its odometry, each loop closure warm-starts
// Levenberg-Marquardt from the current estimate, with the engine's options (DCS on loop closures,
// phi 100), one factorisation per tick. Replayed here on the mid-sized shared graphs (500-2000
// poses; the larger ones take 15-20 s each), keyframe by keyframe, optimising to convergence
// after each keyframe that brings a loop closure (the engine merges closures that arrive during
// an optimisation, so it optimises at most this often).
// Warm starts alone end at the optimum on every one but sesync/MIT: there the closures of Killian
// Court's long loops arrive against a drift so large that DCS takes them for outliers and keeps
// them switched off, ending at robust cost 636.59 (chi2 2.55e7), a local minimum of the engine's
// own cost; without a kernel the same replay reaches 41.163. The back-end's RestartingOptimizer
// sees the converged cost far above 3 (m - n + 1), tries the rotation-first start and keeps it:
// 41.163, the optimum.
TEST_CASE("datasets: the engine's back-end strategy, replayed keyframe by keyframe") {
  for (const Reference& ref : kReferences) {
    if (ref.poses < 500 || ref.poses > 2000) continue;
    if (!test::shared_data_available(ref.file)) continue;
    INFO(ref.file);
    PoseGraph loaded;
    GraphFileInfo info;
    REQUIRE(read_graph_file(test::shared_data_dir() + "/" + ref.file, GraphFileFormat::automatic,
                            &loaded, &info));
    const std::size_t n = loaded.node_count();
    std::vector<std::vector<std::size_t>> arriving(n);  // edges by their later node
    std::vector<std::int32_t> odometry_edge(n, -1);
    for (std::size_t k = 0; k < loaded.edge_count(); ++k) {
      const PoseEdge& e = loaded.edge(k);
      arriving[static_cast<std::size_t>(std::max(e.from, e.to))].push_back(k);
      if (e.kind == EdgeKind::odometry && e.to == e.from + 1)
        odometry_edge[static_cast<std::size_t>(e.to)] = static_cast<std::int32_t>(k);
    }
    const bool warm_reaches_optimum = ref.file_start_reaches_optimum;  // all but MIT
    for (const bool with_restarts : {true, false}) {
      if (!with_restarts && warm_reaches_optimum) continue;  // only MIT needs the contrast
      PoseGraph graph;
      PoseGraphOptions capacity;
      capacity.max_nodes = n;
      capacity.max_edges = loaded.edge_count();
      REQUIRE(graph.reserve(capacity));
      OptimizerOptions o;  // the engine's (algos/slam/slam_backend.cpp, SlamOptions defaults)
      o.max_nodes = n;
      o.max_edges = loaded.edge_count();
      o.robust_kernel = RobustKernel::dcs;
      o.dcs_phi = 100.0;
      o.robust_loop_closures_only = true;
      o.relative_decrease_tolerance = 1e-9;
      RestartOptions restart;
      restart.enabled = with_restarts;
      RestartingOptimizer optimizer;
      REQUIRE(optimizer.reserve(o, restart));
      // Slices of one factorisation until the state is no longer running, as the engine ticks.
      auto optimise = [&] {
        StepReport r;
        for (int slice = 0; slice < 2000; ++slice) {
          r = optimizer.step(graph, 1);
          if (r.state != OptimizerState::running) break;
        }
        return r;
      };
      const auto start = std::chrono::steady_clock::now();
      int optimisations = 0;
      for (std::size_t k = 0; k < n; ++k) {
        Pose2 pose = loaded.pose(0);
        if (k > 0) {
          REQUIRE(odometry_edge[k] >= 0);
          pose = graph.pose(k - 1).compose(
              loaded.edge(static_cast<std::size_t>(odometry_edge[k])).measurement);
        }
        graph.add_node(pose, 0, 0, nullptr, loaded.node(k).external_id);
        bool closure = false;
        for (std::size_t e : arriving[k]) {
          const PoseEdge& edge = loaded.edge(e);
          graph.add_edge(edge.from, edge.to, edge.measurement, edge.information, edge.kind);
          closure = closure || edge.kind == EdgeKind::loop_closure;
        }
        if (closure) {
          optimise();
          ++optimisations;
        }
      }
      const StepReport last = optimise();
      const double seconds = seconds_since(start);
      const double final_chi2 = chi2(graph);
      std::printf(
          "%-40s replay, %s: chi2=%.9g robust cost=%.9g optimisations=%d restarts %llu tried, "
          "%llu kept t=%.3fs | optimum=%.9g\n",
          ref.file, with_restarts ? "back-end" : "warm starts only", final_chi2, last.cost,
          optimisations, static_cast<unsigned long long>(optimizer.restarts_tried()),
          static_cast<unsigned long long>(optimizer.restarts_kept()), seconds, ref.chi2_optimum);
      CHECK(last.state == OptimizerState::converged);
      if (with_restarts) {
        CHECK(std::abs(final_chi2 - ref.chi2_optimum) <= 1e-4 * ref.chi2_optimum);
        if (warm_reaches_optimum) CHECK(optimizer.restarts_kept() == 0);
        if (!warm_reaches_optimum) CHECK(optimizer.restarts_kept() >= 1);
      } else {
        CHECK(final_chi2 > 1000.0 * ref.chi2_optimum);
        CHECK(last.cost > 10.0 * ref.chi2_optimum);
        CHECK(optimizer.restarts_tried() == 0);
      }
    }
  }
}
