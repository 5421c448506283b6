// sae-pgo FILE [--out FILE] [--init rotation|file|odometry|best] [--robust none|huber|cauchy|dcs]
//             [--dcs-phi PHI] [--max-iterations N] [--algorithm lm|gn]
// Optimises a 2D pose graph (g2o or TORO) and prints exactly one line:
// vertices=.. edges=.. chi2_initial=.. chi2_final=.. iterations=.. time_s=.. init=.. state=..
//
// The default start is the rotation-first (chordal) initialisation: from it Levenberg-Marquardt
// reaches the lowest chi2 known on every shared 2D graph (tests/test_slam_datasets.cpp), while
// from the file's own guess it stops in local minima on sesync/MIT (770.66 against 41.163) and
// carlone/input_INTEL (13326 against 215.830). `--init best` runs the three starts and keeps the
// lowest final chi2 (ties go to the earlier of rotation, file, odometry).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "algos/slam/graph_io.hpp"
#include "algos/slam/optimizer.hpp"
#include "hal/support/number_text.hpp"
#include "tools/common/exit_codes.hpp"
#include "tools/common/preflight.hpp"
#include "tools/common/version.hpp"

namespace {

int fail(const std::string& message) {
  std::fprintf(stderr, "sae-pgo: %s\n", message.c_str());
  return sae::tools::kExitBadInput;
}

const char* kUsage =
    "usage: sae-pgo FILE [--out FILE] [--init rotation|file|odometry|best] "
    "[--robust none|huber|cauchy|dcs] [--dcs-phi PHI] [--max-iterations N] [--algorithm lm|gn]\n"
    "  defaults: --init rotation --robust none --dcs-phi 1 --max-iterations 300 --algorithm lm\n"
    "  (kernels act on loop closures only; the engine's back-end runs dcs with phi 100)\n"
    "  --version: the version and the source tree it was built from\n"
    "Exit status: 0 optimised (the line printed), 2 bad arguments or a graph file refused (the\n"
    "message names the file and line), 3 the optimiser failed or --out cannot be written.";

// The optimiser's names, but for a run the iteration limit ended (still `running` then).
const char* state_name(sae::algos::slam::OptimizerState state) {
  return state == sae::algos::slam::OptimizerState::running ? "iteration_limit"
                                                            : sae::algos::slam::to_string(state);
}

struct Outcome {
  sae::algos::slam::PoseGraph graph;
  sae::algos::slam::OptimizeSummary summary;
  double chi2_initial = 0.0;
  double chi2_final = 0.0;
};

// Copies `loaded`, applies the start `init` and optimises; a non-empty return is the error.
std::string solve(const sae::algos::slam::PoseGraph& loaded, const std::string& init,
                  const sae::algos::slam::OptimizerOptions& options, int max_iterations,
                  Outcome* out) {
  using namespace sae::algos::slam;
  PoseGraphOptions capacity;
  capacity.max_nodes = loaded.node_count();
  capacity.max_edges = loaded.edge_count();
  const sae::Status reserved_graph = out->graph.reserve(capacity);
  if (!reserved_graph) return reserved_graph.message();
  for (std::size_t i = 0; i < loaded.node_count(); ++i) {
    const PoseNode& n = loaded.node(i);
    out->graph.add_node(n.pose, n.timestamp_ns, n.phase, nullptr, n.external_id);
  }
  for (std::size_t k = 0; k < loaded.edge_count(); ++k) {
    const PoseEdge& e = loaded.edge(k);
    out->graph.add_edge(e.from, e.to, e.measurement, e.information, e.kind);
  }
  out->graph.set_anchor(loaded.anchor());
  sae::Status initialised = sae::Status::ok();
  if (init == "odometry") initialised = initialize_odometry(out->graph);
  if (init == "rotation") initialised = initialize_rotation_first(out->graph);
  if (!initialised) return initialised.message();
  Optimizer optimizer;
  const sae::Status reserved = optimizer.reserve(options);
  if (!reserved) return reserved.message();
  out->chi2_initial = chi2(out->graph);
  out->summary = optimizer.optimize(out->graph, max_iterations);
  if (out->summary.state == OptimizerState::invalid_graph ||
      out->summary.state == OptimizerState::numerical_failure ||
      out->summary.state == OptimizerState::capacity_reached) {
    return optimizer.last_error();
  }
  out->chi2_final = chi2(out->graph);
  return std::string();
}

}  // namespace

int main(int argc, char** argv) {
  using namespace sae::algos::slam;
  std::string input, output, init = "rotation", robust = "none", algorithm = "lm";
  long max_iterations = 300;
  double dcs_phi = 1.0;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&](const char* flag, std::string* out) {
      if (i + 1 >= argc) return false;
      *out = argv[++i];
      (void)flag;
      return true;
    };
    if (arg == "--out" || arg == "--init" || arg == "--robust" || arg == "--max-iterations" ||
        arg == "--algorithm" || arg == "--dcs-phi") {
      std::string v;
      if (!value(arg.c_str(), &v)) return fail(arg + " needs a value\n" + kUsage);
      if (arg == "--out") output = v;
      if (arg == "--init") init = v;
      if (arg == "--robust") robust = v;
      if (arg == "--algorithm") algorithm = v;
      if (arg == "--dcs-phi") {
        if (!sae::parse_real(v, dcs_phi) || !(dcs_phi >= 1e-3 && dcs_phi <= 1e9)) {
          return fail("--dcs-phi '" + v + "' must be a number in [0.001, 1e9] (chi2 units)");
        }
      }
      if (arg == "--max-iterations") {
        std::int64_t n = -1;
        const bool ok = sae::parse_integer(v, n, 0, 1000000);
        max_iterations = static_cast<decltype(max_iterations)>(n);
        if (!ok) {
          return fail("--max-iterations '" + v + "' must be an integer in [0, 1000000]");
        }
      }
    } else if (arg == "--help" || arg == "-h") {
      std::printf("%s\n", kUsage);
      return sae::tools::kExitOk;
    } else if (arg == "--version") {
      sae::tools::print_version("sae-pgo");
      return sae::tools::kExitOk;
    } else if (!arg.empty() && arg[0] == '-') {
      return fail("unknown flag '" + arg + "'\n" + kUsage);
    } else if (input.empty()) {
      input = arg;
    } else {
      return fail("more than one input file ('" + input + "', '" + arg + "')\n" + kUsage);
    }
  }
  if (input.empty()) return fail(std::string("no input file\n") + kUsage);
  if (init != "odometry" && init != "rotation" && init != "file" && init != "best") {
    return fail("--init '" + init + "' must be rotation, file, odometry or best");
  }
  OptimizerOptions options;
  options.dcs_phi = dcs_phi;
  if (robust == "none") {
    options.robust_kernel = RobustKernel::none;
  } else if (robust == "huber") {
    options.robust_kernel = RobustKernel::huber;
  } else if (robust == "cauchy") {
    options.robust_kernel = RobustKernel::cauchy;
  } else if (robust == "dcs") {
    options.robust_kernel = RobustKernel::dcs;
  } else {
    return fail("--robust '" + robust + "' must be none, huber, cauchy or dcs");
  }
  if (algorithm == "lm") {
    options.algorithm = Algorithm::levenberg_marquardt;
  } else if (algorithm == "gn") {
    options.algorithm = Algorithm::gauss_newton;
  } else {
    return fail("--algorithm '" + algorithm + "' must be lm or gn");
  }

  const auto start = std::chrono::steady_clock::now();
  PoseGraph graph;
  GraphFileInfo info;
  // --out is checked before the optimisation, which can take minutes on a large graph.
  if (!output.empty()) {
    const sae::Status writable = sae::tools::check_output_file(output, "--out");
    if (!writable) {
      fail(writable.message());
      return sae::tools::kExitRunError;
    }
  }
  const sae::Status loaded = read_graph_file(input, GraphFileFormat::automatic, &graph, &info);
  if (!loaded) return fail(loaded.message());
  options.max_nodes = graph.node_count();
  options.max_edges = graph.edge_count();
  const std::vector<std::string> starts =
      init == "best" ? std::vector<std::string>{"rotation", "file", "odometry"}
                     : std::vector<std::string>{init};
  std::unique_ptr<Outcome> best;
  std::string best_init;
  for (const std::string& start_name : starts) {
    auto outcome = std::make_unique<Outcome>();
    const std::string error =
        solve(graph, start_name, options, static_cast<int>(max_iterations), outcome.get());
    if (!error.empty()) {
      fail(input + ": " + error);
      return sae::tools::kExitRunError;
    }
    if (!best || outcome->chi2_final < best->chi2_final) {
      best = std::move(outcome);
      best_init = start_name;
    }
  }
  const double time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!output.empty()) {
    const sae::Status written = write_g2o(output, best->graph);
    if (!written) {
      fail(written.message());
      return sae::tools::kExitRunError;
    }
  }
  std::printf(
      "vertices=%zu edges=%zu chi2_initial=%.9g chi2_final=%.9g iterations=%d time_s=%.3f "
      "init=%s state=%s\n",
      graph.node_count(), graph.edge_count(), best->chi2_initial, best->chi2_final,
      best->summary.iterations, time_s, best_init.c_str(), state_name(best->summary.state));
  return 0;
}
