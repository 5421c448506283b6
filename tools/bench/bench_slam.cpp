// SLAM back-end: per public dataset the load time, time to the optimum, iterations, chi2 and peak
// memory; the per-slice cost (time, heap allocations) of incremental updates on a ~6000-keyframe
// synthetic graph; exact vs chain-compounded marginals on a dataset. Prints, never asserts.

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "algos/slam/graph_io.hpp"
#include "algos/slam/marginals.hpp"
#include "algos/slam/optimizer.hpp"
#include "engine/allocation_counter.hpp"
#include "tests/test_slam_synthetic.hpp"
#include "tools/bench/support.hpp"
#include "tools/common/process_memory.hpp"

using namespace sae;
using namespace sae::algos::slam;

namespace {

// What 1-factorisation slices cost until the optimiser converges after one change, over many
// changes: each slice's wall and CPU time and heap allocations, and the slices each change took.
struct SliceCosts {
  std::vector<double> wall_ms, cpu_ms, allocations, slices_per_update;

  // Runs slices on `graph` until converged (50 at most), recording each.
  void converge(Optimizer& optimizer, PoseGraph& graph) {
    int slices = 0;
    StepReport r;
    do {
      engine::AllocationScope scope;
      const double t0 = bench::host_time_ms();
      const double c0 = bench::thread_cpu_time_ms();
      r = optimizer.step(graph, 1);
      const double cpu = bench::thread_cpu_time_ms() - c0, wall = bench::host_time_ms() - t0;
      // Read before the bookkeeping below grows its own vectors.
      const auto counted = static_cast<double>(scope.allocations());
      cpu_ms.push_back(cpu);
      wall_ms.push_back(wall);
      allocations.push_back(counted);
      ++slices;
    } while (r.state == OptimizerState::running && slices < 50);
    slices_per_update.push_back(slices);
  }

  void print(const std::string& label) const {
    bench::print_row(label + ": slice", bench::summarize(wall_ms), "ms");
    bench::print_row(label + ": slice CPU", bench::summarize(cpu_ms), "ms");
    bench::print_row(label + ": allocations/slice", bench::summarize(allocations), "allocations");
    bench::print_row(label + ": slices to converge", bench::summarize(slices_per_update), "slices");
  }
};

void datasets() {
  struct Entry {
    const char* file;
    bool rotation;       // LM from rotation-first instead of GN from the file's guess
    bool eigen = false;  // LinearSolver::eigen_ldlt instead of the block LDL'
  };
  const Entry entries[] = {
      {"posegraph/carlone/input_M3500_g2o.g2o", false},
      {"posegraph/sesync/manhattan.g2o", false},
      {"posegraph/carlone/input_M3500_g2o.g2o", true},
      {"posegraph/sesync/manhattan.g2o", true},
      {"posegraph/sesync/CSAIL.g2o", false},
      {"posegraph/sesync/intel.g2o", false},
      {"posegraph/carlone/input_INTEL_g2o.g2o", false},
      {"posegraph/g2o/intel.g2o", false},
      {"posegraph/g2o/manhattanOlson3500.g2o", false},
      {"posegraph/sesync/ais2klinik.g2o", false},
      {"posegraph/sesync/city10000.g2o", false},
      {"posegraph/hogman/w10000.graph", false},
      {"posegraph/sesync/city10000.g2o", true},
      {"posegraph/hogman/w10000.graph", true},
      {"posegraph/carlone/input_M3500_g2o.g2o", false, true},
      {"posegraph/sesync/city10000.g2o", false, true},
      {"posegraph/hogman/w10000.graph", false, true},
  };
  std::printf(
      "# datasets (3 runs each; times in ms; GN = Gauss-Newton from the file's guess, "
      "LM+rot = rotation-first then Levenberg-Marquardt, GN/eig = GN with Eigen SimplicialLDLT)\n");
  for (const Entry& entry : entries) {
    const std::string path = bench::shared_data_dir() + "/" + entry.file;
    std::vector<double> load_ms, optimize_ms, optimize_cpu_ms;
    double chi2_final = 0.0;
    int iterations = 0, factorizations = 0;
    std::size_t factor_blocks = 0, edges = 0;
    bool ok = true;
    for (int run = 0; run < 3 && ok; ++run) {
      PoseGraph graph;
      GraphFileInfo info;
      double t0 = bench::host_time_ms();
      const Status loaded = read_graph_file(path, GraphFileFormat::automatic, &graph, &info);
      load_ms.push_back(bench::host_time_ms() - t0);
      if (!loaded) {
        std::printf("%s: %s\n", entry.file, loaded.message().c_str());
        ok = false;
        break;
      }
      OptimizerOptions o = test::options_for_size(graph);
      o.algorithm = entry.rotation ? Algorithm::levenberg_marquardt : Algorithm::gauss_newton;
      o.linear_solver = entry.eigen ? LinearSolver::eigen_ldlt : LinearSolver::block_ldlt;
      Optimizer optimizer;
      optimizer.reserve(o);
      t0 = bench::host_time_ms();
      const double c0 = bench::thread_cpu_time_ms();
      if (entry.rotation) initialize_rotation_first(graph);
      const OptimizeSummary summary = optimizer.optimize(graph, 200);
      optimize_cpu_ms.push_back(bench::thread_cpu_time_ms() - c0);
      optimize_ms.push_back(bench::host_time_ms() - t0);
      chi2_final = chi2(graph);
      iterations = summary.iterations;
      factorizations = summary.factorizations;
      // Off-diagonal 3x3 blocks of L (scalar factor: its non-zeros / 9, diagonal blocks included).
      factor_blocks = entry.eigen ? optimizer.factor_nonzeros() / 9 : optimizer.factor_blocks();
      edges = graph.edge_count();
    }
    if (!ok) continue;
    const bench::Summary load = bench::summarize(load_ms), opt = bench::summarize(optimize_ms);
    const bench::Summary cpu = bench::summarize(optimize_cpu_ms);
    std::printf(
        "%-40s %-6s load_ms=%-8.2f optimum_ms=%-8.1f (max %.1f, cpu %.1f) iterations=%-3d "
        "factorizations=%-3d chi2=%.9g fill_blocks=%zu (%.2f per edge) peak_mem_MB=%.1f\n",
        entry.file, entry.rotation ? "LM+rot" : (entry.eigen ? "GN/eig" : "GN"), load.median,
        opt.median, opt.max, cpu.median, iterations, factorizations, chi2_final, factor_blocks,
        static_cast<double>(factor_blocks) / static_cast<double>(std::max<std::size_t>(edges, 1)),
        static_cast<double>(tools::peak_memory_bytes()) / 1048576.0);
  }
}

// Optimises the first `base` keyframes of `source`, then adds keyframes base .. base+added-1
// one at a time with their edges and runs 1-factorisation slices until converged; then closes 20
// extra loops between existing keyframes (i, j) given by `loop_pair`.
template <typename LoopPair>
void incremental_on(const PoseGraph& source, std::size_t base, std::size_t added,
                    const std::string& label, LoopPair loop_pair) {
  PoseGraph graph = test::copy_of(source, 0, base);
  OptimizerOptions o = test::options_for_capacity(graph);
  o.algorithm = Algorithm::gauss_newton;
  Optimizer optimizer;
  optimizer.reserve(o);
  initialize_rotation_first(graph);
  double t0 = bench::host_time_ms();
  const OptimizeSummary summary = optimizer.optimize(graph, 100);
  std::printf(
      "# incremental on %s: %zu keyframes, %zu edges; full optimisation %.1f ms, %d "
      "iterations, chi2 %.6g\n",
      label.c_str(), graph.node_count(), graph.edge_count(), bench::host_time_ms() - t0,
      summary.iterations, summary.cost_final);
  SliceCosts new_keyframe, loop_closure;
  for (std::size_t k = base; k < base + added && k < source.node_count(); ++k) {
    // New keyframe at its odometry guess, with every edge of the source that ends at it.
    Pose2 guess = graph.pose(k - 1);
    for (std::size_t m = 0; m < source.edge_count(); ++m) {
      const PoseEdge& e = source.edge(m);
      if (e.from == static_cast<std::int32_t>(k - 1) && e.to == static_cast<std::int32_t>(k)) {
        guess = graph.pose(k - 1).compose(e.measurement);
        break;
      }
    }
    graph.add_node(guess, 0, 0);
    for (std::size_t m = 0; m < source.edge_count(); ++m) {
      const PoseEdge& e = source.edge(m);
      if (static_cast<std::size_t>(std::max(e.from, e.to)) == k) {
        graph.add_edge(e.from, e.to, e.measurement, e.information, e.kind);
      }
    }
    new_keyframe.converge(optimizer, graph);
  }
  for (int trial = 0; trial < 20; ++trial) {
    std::int32_t i = 0, j = 0;
    Pose2 z;
    loop_pair(graph, trial, &i, &j, &z);
    graph.add_edge(i, j, z, graph.edge(0).information, EdgeKind::loop_closure);
    loop_closure.converge(optimizer, graph);
  }
  new_keyframe.print(label + " new keyframe");
  loop_closure.print(label + " loop closure");
  std::printf(
      "# symbolic analyses over the run: %d; factor %zu blocks (%.2f per edge) of %zu reserved\n",
      optimizer.analyze_count(), optimizer.factor_blocks(),
      static_cast<double>(optimizer.factor_blocks()) / static_cast<double>(graph.edge_count()),
      optimizer.factor_block_capacity());
}

void incremental() {
  // Manhattan-like: the first 6000 keyframes of city10000 (Manhattan grid, iSAM's benchmark),
  // then its keyframes 6000..6049 one by one; extra loop closures re-observe an optimised
  // relative pose between keyframes 300 apart (consistent with the current estimate).
  const std::string city = bench::shared_data_dir() + "/posegraph/sesync/city10000.g2o";
  PoseGraph source;
  GraphFileInfo info;
  if (read_graph_file(city, GraphFileFormat::automatic, &source, &info)) {
    incremental_on(
        source, 6000, 50, "city10000[0,6000)",
        [](const PoseGraph& g, int trial, std::int32_t* i, std::int32_t* j, Pose2* z) {
          *j = static_cast<std::int32_t>(g.node_count()) - 1 - trial;
          *i = *j - 300 - 7 * trial;
          *z = g.pose(static_cast<std::size_t>(*i)).between(g.pose(static_cast<std::size_t>(*j)));
          z->x += 0.05;  // a slightly different measurement: real work to do
        });
  }
  // Dense revisits: a 30 x 30 m square driven 50 times (6000 keyframes), every keyframe closes a
  // loop with the first lap: the worst case for fill-in.
  test::SyntheticOptions so;
  so.nodes = 6000;
  so.side_steps = 30;
  so.sigma_yaw_rad = 0.005;
  const test::SyntheticGraph s = test::make_synthetic(so);
  incremental_on(
      s.graph, 5950, 50, "synthetic-revisits",
      [&s](const PoseGraph& g, int trial, std::int32_t* i, std::int32_t* j, Pose2* z) {
        *j = static_cast<std::int32_t>(g.node_count()) - 1 - trial;
        *i = *j - 240;  // two laps back: the same place
        *z = s.truth[static_cast<std::size_t>(*i)].between(s.truth[static_cast<std::size_t>(*j)]);
      });
}

void marginals() {
  const std::string path = bench::shared_data_dir() + "/posegraph/carlone/input_M3500_g2o.g2o";
  PoseGraph graph;
  GraphFileInfo info;
  if (!read_graph_file(path, GraphFileFormat::automatic, &graph, &info)) return;
  OptimizerOptions o = test::options_for_size(graph);
  o.algorithm = Algorithm::gauss_newton;
  Optimizer optimizer;
  optimizer.reserve(o);
  optimizer.optimize(graph, 100);
  Marginals marginals;
  double t0 = bench::host_time_ms();
  marginals.factorize(graph, optimizer);
  const double factorize_ms = bench::host_time_ms() - t0;
  std::printf("# marginals on input_M3500 at the optimum (factorise %.1f ms)\n", factorize_ms);
  const std::int32_t target = static_cast<std::int32_t>(graph.node_count() - 1);
  for (std::int32_t reference : {target - 1, target - 10, target - 100, target - 500, 0}) {
    Eigen::Matrix3d exact, chain;
    t0 = bench::host_time_ms();
    marginals.relative_covariance(reference, target, &exact);
    const double exact_ms = bench::host_time_ms() - t0;
    t0 = bench::host_time_ms();
    const Status cs = chain_covariance(graph, reference, target, &chain);
    const double chain_ms = bench::host_time_ms() - t0;
    std::printf(
        "  node %d rel. %d: exact sigma(x,y,th)=(%.4g m, %.4g m, %.4g rad) %.2f ms | "
        "chain (%.4g m, %.4g m, %.4g rad) %.3f ms%s\n",
        target, reference, std::sqrt(exact(0, 0)), std::sqrt(exact(1, 1)), std::sqrt(exact(2, 2)),
        exact_ms, std::sqrt(chain(0, 0)), std::sqrt(chain(1, 1)), std::sqrt(chain(2, 2)), chain_ms,
        cs ? "" : " (chain broken)");
  }
  // The latest keyframe at least 5 keyframes after its last loop closure.
  for (std::int32_t node = target; node > target - 300; --node) {
    std::int32_t since = -1;
    Eigen::Matrix3d c, exact;
    covariance_since_last_loop_closure(graph, node, &since, &c);
    if (since > node - 5) continue;
    marginals.relative_covariance(since, node, &exact);
    std::printf(
        "  node %d since its last loop closure (node %d): chain sigma (%.4g m, %.4g m, "
        "%.4g rad), exact (%.4g m, %.4g m, %.4g rad)\n",
        node, since, std::sqrt(c(0, 0)), std::sqrt(c(1, 1)), std::sqrt(c(2, 2)),
        std::sqrt(exact(0, 0)), std::sqrt(exact(1, 1)), std::sqrt(exact(2, 2)));
    break;
  }
}

}  // namespace

// Optional argument: datasets, incremental or marginals (default: all three).
int main(int argc, char** argv) {
  const std::string only = argc > 1 ? argv[1] : "";
  std::printf("allocation counting %s\n", engine::allocation_counting_enabled() ? "on" : "off");
  if (only.empty() || only == "datasets") datasets();
  if (only.empty() || only == "incremental") incremental();
  if (only.empty() || only == "marginals") marginals();
  return 0;
}
