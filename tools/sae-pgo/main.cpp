// sae-pgo FILE [--out FILE] [--init odometry|rotation|file] [--robust none|huber|cauchy|dcs]
//             [--max-iterations N] [--algorithm lm|gn]
// Optimises a 2D pose graph (g2o or TORO) and prints exactly one line:
// vertices=.. edges=.. chi2_initial=.. chi2_final=.. iterations=.. time_s=..
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "algos/slam/graph_io.hpp"
#include "algos/slam/optimizer.hpp"

namespace {

int fail(const std::string& message) {
  std::fprintf(stderr, "sae-pgo: %s\n", message.c_str());
  return 2;
}

const char* kUsage =
    "usage: sae-pgo FILE [--out FILE] [--init odometry|rotation|file] "
    "[--robust none|huber|cauchy|dcs] [--max-iterations N] [--algorithm lm|gn]";

}  // namespace

int main(int argc, char** argv) {
  using namespace sae::algos::slam;
  std::string input, output, init = "file", robust = "none", algorithm = "lm";
  long max_iterations = 100;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&](const char* flag, std::string* out) {
      if (i + 1 >= argc) return false;
      *out = argv[++i];
      (void)flag;
      return true;
    };
    if (arg == "--out" || arg == "--init" || arg == "--robust" || arg == "--max-iterations" ||
        arg == "--algorithm") {
      std::string v;
      if (!value(arg.c_str(), &v)) return fail(arg + " needs a value\n" + kUsage);
      if (arg == "--out") output = v;
      if (arg == "--init") init = v;
      if (arg == "--robust") robust = v;
      if (arg == "--algorithm") algorithm = v;
      if (arg == "--max-iterations") {
        char* end = nullptr;
        max_iterations = std::strtol(v.c_str(), &end, 10);
        if (v.empty() || *end != '\0' || max_iterations < 0 || max_iterations > 1000000) {
          return fail("--max-iterations '" + v + "' must be an integer in [0, 1000000]");
        }
      }
    } else if (arg == "--help" || arg == "-h") {
      std::printf("%s\n", kUsage);
      return 0;
    } else if (!arg.empty() && arg[0] == '-') {
      return fail("unknown flag '" + arg + "'\n" + kUsage);
    } else if (input.empty()) {
      input = arg;
    } else {
      return fail("more than one input file ('" + input + "', '" + arg + "')\n" + kUsage);
    }
  }
  if (input.empty()) return fail(std::string("no input file\n") + kUsage);
  if (init != "odometry" && init != "rotation" && init != "file") {
    return fail("--init '" + init + "' must be odometry, rotation or file");
  }
  OptimizerOptions options;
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
  const sae::Status loaded = read_graph_file(input, GraphFileFormat::automatic, &graph, &info);
  if (!loaded) return fail(loaded.message());
  sae::Status initialised = sae::Status::ok();
  if (init == "odometry") initialised = initialize_odometry(graph);
  if (init == "rotation") initialised = initialize_rotation_first(graph);
  if (!initialised) return fail(initialised.with_context(input).message());
  options.max_nodes = graph.node_count();
  options.max_edges = graph.edge_count();
  Optimizer optimizer;
  const sae::Status reserved = optimizer.reserve(options);
  if (!reserved) return fail(reserved.message());
  const double chi2_initial = chi2(graph);
  const OptimizeSummary summary = optimizer.optimize(graph, static_cast<int>(max_iterations));
  if (summary.state == OptimizerState::invalid_graph ||
      summary.state == OptimizerState::numerical_failure ||
      summary.state == OptimizerState::capacity_reached) {
    return fail(input + ": " + optimizer.last_error());
  }
  const double chi2_final = chi2(graph);
  const double time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!output.empty()) {
    const sae::Status written = write_g2o(output, graph);
    if (!written) return fail(written.message());
  }
  std::printf(
      "vertices=%zu edges=%zu chi2_initial=%.9g chi2_final=%.9g iterations=%d time_s=%.3f\n",
      graph.node_count(), graph.edge_count(), chi2_initial, chi2_final, summary.iterations, time_s);
  return 0;
}
