#pragma once
// Sparse nonlinear least squares on a PoseGraph: Gauss-Newton or Levenberg-Marquardt on the normal
// equations H dx = -b (H = sum J' W J, upper triangle; 3x3-block LDL' or Eigen::SimplicialLDLT,
// both with AMD ordering on the block pattern).
// g2o's convention: e = t2v(Z^-1 (Xi^-1 Xj)), chi2 = sum e' Omega e (no 1/2); the anchor node is
// held fixed; increments are additive on (x, y, theta).
//
// Anytime use: step(graph, max_factorizations) performs at most that many sparse factorisations
// (the work unit) and returns; LM state persists between calls, so the engine slices one
// optimisation over ticks. New nodes/edges are picked up at the next step() and optimised warm
// from the graph's current poses. The symbolic analysis (AMD ordering + elimination tree) is
// reused while the block sparsity pattern is unchanged (e.g. another edge between already linked
// keyframes); only a new block pattern triggers analyzePattern again.
//
// Memory: with the default LinearSolver::block_ldlt, reserve() sizes every buffer (block pattern,
// ordering workspace, elimination tree, factor storage for max_factor_blocks, permutation, rhs)
// and step()/prepare() never allocate afterwards, also when new keyframes or loop closures change
// the block pattern. A pattern whose factor would need more than max_factor_blocks is refused with
// OptimizerState::capacity_reached, leaving the graph's poses unchanged. LinearSolver::eigen_ldlt
// (Eigen's SimplicialLDLT) is the reference solver only: it allocates in its symbolic analysis
// and in every factorisation.
#include <Eigen/Core>
#include <Eigen/OrderingMethods>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "algos/slam/block_ldlt.hpp"
#include "algos/slam/pose_graph.hpp"
#include "hal/support/status.hpp"

namespace sae::algos::slam {

// Approximate minimum degree on the 3x3 block pattern, expanded to the scalars (eigen_ldlt path
// only; it allocates). The three scalars
// of a pose share one pattern, so this is the same kind of ordering as scalar AMD at about a
// ninth of the cost (scalar AMD dominated the re-analysis after a new loop closure).
struct BlockAmdOrdering {
  using PermutationType = Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int>;
  template <typename MatrixType>
  void operator()(const MatrixType& full, PermutationType& permutation) const {
    const Eigen::Index blocks = full.cols() / 3;
    Eigen::SparseMatrix<double, Eigen::ColMajor, int> pattern(blocks, blocks);
    std::vector<Eigen::Triplet<double, int>> entries;
    entries.reserve(static_cast<std::size_t>(full.nonZeros() / 9 + blocks));
    for (Eigen::Index b = 0; b < blocks; ++b) {
      for (typename MatrixType::InnerIterator it(full, 3 * b); it; ++it) {
        if (it.row() % 3 == 0) {
          entries.emplace_back(static_cast<int>(it.row() / 3), static_cast<int>(b), 1.0);
        }
      }
    }
    pattern.setFromTriplets(entries.begin(), entries.end());
    PermutationType block_permutation;
    Eigen::internal::minimum_degree_ordering(pattern, block_permutation);
    permutation.resize(3 * blocks);
    for (Eigen::Index b = 0; b < blocks; ++b) {
      for (int c = 0; c < 3; ++c) {
        permutation.indices()(3 * b + c) = 3 * block_permutation.indices()(b) + c;
      }
    }
  }
};

enum class Algorithm : std::uint8_t { gauss_newton, levenberg_marquardt };
enum class RobustKernel : std::uint8_t { none, huber, cauchy, dcs };
// block_ldlt: the 3x3-block factorisation of block_ldlt.hpp (faster); eigen_ldlt: Eigen's
// SimplicialLDLT with block AMD (reference implementation).
enum class LinearSolver : std::uint8_t { block_ldlt, eigen_ldlt };

struct OptimizerOptions {
  std::size_t max_nodes = 8192;   // workspace capacity (keyframes)
  std::size_t max_edges = 32768;  // workspace capacity (edges)
  // Off-diagonal 3x3 blocks of the factor L the block solver may hold (76 bytes each); 0 means
  // max(kFactorBlocksPerNode x max_nodes, max_edges). Fill after AMD on the public datasets is
  // 2.7-13.5 blocks per node (w10000 the most; bench_slam "fill_blocks"), so 16 per node covers
  // them; a graph that needs more is refused with OptimizerState::capacity_reached.
  std::size_t max_factor_blocks = 0;
  Algorithm algorithm = Algorithm::levenberg_marquardt;
  LinearSolver linear_solver = LinearSolver::block_ldlt;
  RobustKernel robust_kernel = RobustKernel::none;
  bool robust_loop_closures_only = true;  // odometry edges stay quadratic (they are trusted)
  double huber_delta = 2.7955;  // sqrt(chi2), = sqrt(7.815): the 95% quantile of chi2 with 3 dof
  double cauchy_scale = 1.0;    // sqrt(chi2)
  double dcs_phi = 1.0;         // chi2 units (Agarwal et al. 2013 use 1)
  // Converged when an accepted step lowers the cost by less than this fraction of it, or the
  // largest update component falls below step_tolerance (m or rad).
  double relative_decrease_tolerance = 1e-12;
  double step_tolerance = 1e-12;
  // Damping D: diag(H) (Marquardt, default) or the identity. lambda0 = scale (Marquardt) or
  // scale * max diag(H) (identity, g2o's choice).
  bool lm_marquardt_scaling = true;
  double lm_initial_lambda_scale = 1e-8;
  double lm_max_lambda = 1e16;  // LM gives up (reports converged, no progress) past this
  Status validate() const;
};

enum class OptimizerState : std::uint8_t {
  idle,               // not prepared yet
  running,            // more work would lower the cost
  converged,          // relative decrease / step below tolerance
  stalled,            // LM damping exceeded lm_max_lambda without a cost decrease
  invalid_graph,      // prepare() refused the graph (see last_error())
  numerical_failure,  // factorisation failed or the cost became non-finite
  capacity_reached,   // graph or factor beyond the reserved capacity; the poses are unchanged
};
const char* to_string(OptimizerState state);

struct StepReport {
  int factorizations = 0;  // work units spent in this call
  int iterations = 0;      // accepted steps in this call
  double cost = 0.0;  // robust cost (= chi2 without kernel) at the graph's poses after the call
  OptimizerState state = OptimizerState::idle;
};

struct OptimizeSummary {
  double cost_initial = 0.0;
  double cost_final = 0.0;
  int iterations = 0;
  int factorizations = 0;
  OptimizerState state = OptimizerState::idle;
};

// edge_cost.cpp: the edge cost and the robust kernels.
// g2o edge error and its Jacobians w.r.t. additive increments of (xi, yi, thi) and (xj, yj, thj).
void edge_error(const Pose2& xi, const Pose2& xj, const Pose2& z, Eigen::Vector3d* error,
                Eigen::Matrix3d* jacobian_i, Eigen::Matrix3d* jacobian_j);
// Plain chi2 = sum e' Omega e at the graph's poses (no kernel).
double chi2(const PoseGraph& graph);
// rho(s) and rho'(s) of a kernel for a squared Mahalanobis error s.
void robust_rho(RobustKernel kernel, const OptimizerOptions& options, double squared_error,
                double* rho, double* weight);

// initial_guess.cpp and graph_connectivity.cpp: the start-up initial guesses and connectivity.
// Start-up initial guesses (they allocate: call at load/relocalisation time, not per tick).
// Odometry: keeps the anchor pose, chains edges k -> k+1 of kind odometry forward and backward
// from it, then reaches any remaining node by breadth-first search over all edges.
Status initialize_odometry(PoseGraph& graph);
// Rotation first (chordal relaxation, as in LAGO / SE-Sync's initialiser): linear least squares
// on (cos, sin) of every node over all edges weighted by Omega_thth, normalised to angles, then
// linear least squares on the translations with those rotations fixed (weights Omega_tt). The
// anchor keeps its pose. Refuses a disconnected graph.
Status initialize_rotation_first(PoseGraph& graph);
// Number of connected components (ignoring edge direction) and, if not null, one node index not
// connected to the anchor (or -1).
std::size_t connected_components(const PoseGraph& graph, std::int32_t* unreached_node);

// Default factor capacity per node when OptimizerOptions::max_factor_blocks is 0.
constexpr std::size_t kFactorBlocksPerNode = 16;
// The factor-block capacity the options resolve to.
std::size_t factor_block_capacity_of(const OptimizerOptions& options);

// optimizer.cpp: the Levenberg-Marquardt / Gauss-Newton loop.
class Optimizer {
 public:
  // Every buffer reserve() makes, including the block solver's factor storage (and the Eigen
  // matrix when reserve() is called with linear_solver = eigen_ldlt).
  static std::size_t bytes_required(const OptimizerOptions& options);
  Status reserve(const OptimizerOptions& options);
  const OptimizerOptions& options() const { return options_; }
  // Kernel and algorithm may change between calls (same capacities); resets the LM state.
  Status set_options(const OptimizerOptions& options);

  // (Re)builds the problem structure for the graph: checks it (capacities, connectivity: a graph
  // with more than one component is refused with a message naming an unreachable node), builds
  // the block pattern and, if it changed, runs the symbolic analysis. Called by step() whenever
  // the graph's node or edge count changed. Capacities exceeded: state() == capacity_reached.
  Status prepare(const PoseGraph& graph);
  // Performs at most max_factorizations factorisations, writes the improved poses into the graph.
  StepReport step(PoseGraph& graph, int max_factorizations);
  // Runs step() until converged/stalled/failed or max_iterations accepted steps.
  OptimizeSummary optimize(PoseGraph& graph, int max_iterations);
  // Rotation-first (chordal) initialisation in the optimiser's own reserved storage: the systems
  // of initialize_rotation_first, solved with the optimiser's block pattern and factorisation, so
  // it never allocates and costs one factorisation (one work unit) per phase. Phase 0 solves the
  // rotations and keeps their angles; phase 1 solves the translations with them and writes every
  // pose into the graph (the anchor keeps its pose). Phase 1 refuses a graph whose node or edge
  // count changed since phase 0. Resets the LM state. False on an error (last_error() says
  // which), the graph then unchanged; no outcome allocates.
  bool rotation_first_phase(PoseGraph& graph, int phase);
  // Forces a relinearisation and resets LM (e.g. after set_options). Poses changed in the graph
  // are detected by step() itself (it compares them with its own copy, O(n)).
  void invalidate() {
    linearized_ = false;
    converged_ = false;
    lambda_ = -1.0;
  }

  OptimizerState state() const { return state_; }
  const std::string& last_error() const { return last_error_; }
  // Robust cost at the poses of the last step()/prepare().
  double cost() const { return cost_; }
  bool pattern_reanalyzed_last_prepare() const { return reanalyzed_; }
  int analyze_count() const { return analyze_count_; }
  // Non-zeros of the factor L (fill-in measure; 0 before the first factorisation).
  std::size_t factor_nonzeros() const {
    if (options_.linear_solver == LinearSolver::block_ldlt) return 9 * block_.factor_blocks();
    return static_cast<std::size_t>(ldlt_.matrixL().nestedExpression().nonZeros());
  }
  // Block solver: off-diagonal blocks of L of the last analysis (or the number a refused pattern
  // needed), and the reserved capacity.
  std::size_t factor_blocks() const { return block_.factor_blocks(); }
  std::size_t factor_block_capacity() const { return block_.factor_block_capacity(); }

  // For marginals: linearises at the graph's poses and factorises the undamped information matrix
  // (with the current kernel's weights). Then solve_information() solves H x = rhs.
  Status factorize_information(const PoseGraph& graph);
  bool solve_information(const Eigen::VectorXd& rhs, Eigen::VectorXd* solution);
  // Variable block of a node (3 * block is its first row in H), -1 for the anchor.
  std::int32_t variable_block(std::int32_t node) const;
  std::size_t variable_count() const { return static_cast<std::size_t>(3 * variable_blocks_); }

 private:
  bool prepare_structure(const PoseGraph& graph);
  bool fail(OptimizerState state);
  double evaluate_cost(const PoseGraph& graph, const std::vector<Pose2>& poses) const;
  void linearize(const PoseGraph& graph);
  void load_matrix(double lambda);
  double damping_scale(double diagonal) const;
  bool factorize();
  void solve_linear();

  OptimizerOptions options_;
  bool reserved_ = false;
  std::string last_error_;
  OptimizerState state_ = OptimizerState::idle;

  // Structure of the current problem.
  std::size_t prepared_nodes_ = 0, prepared_edges_ = 0;
  std::int32_t anchor_ = 0;
  std::int32_t variable_blocks_ = 0;
  std::vector<std::uint64_t> pairs_;           // (hi << 32 | lo) block pairs, sorted, unique
  std::vector<std::uint64_t> previous_pairs_;  // pattern of the last symbolic analysis
  std::int32_t previous_blocks_ = -1;
  std::vector<std::int32_t> first_pair_;  // per block: index of its first pair in pairs_
  std::vector<std::int32_t> degree_;      // per block: number of lower neighbours
  std::vector<std::int32_t> edge_pair_;   // per edge: its pair index or -1
  std::vector<std::int32_t> outer_;       // CSC column starts (upper triangle)
  std::vector<std::int32_t> inner_;       // CSC row indices
  std::vector<std::int32_t> union_parent_;
  std::vector<double> h_values_;       // undamped H values in CSC order
  std::vector<double> damped_values_;  // what the block solver factorises
  Eigen::VectorXd b_, dx_;             // 3 * max_nodes; the first variable_count() are in use
  Eigen::SparseMatrix<double> h_;      // eigen_ldlt only
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Upper, BlockAmdOrdering> ldlt_;
  BlockLdlt block_;
  LinearSolver analyzed_solver_ = LinearSolver::block_ldlt;
  bool reanalyzed_ = false;
  int analyze_count_ = 0;

  // Iteration state.
  std::vector<Pose2> estimate_, candidate_;
  bool rotations_solved_ = false;  // rotation_first_phase(0) done, angles in candidate_[i].yaw
  bool linearized_ = false;
  bool converged_ = false;
  double cost_ = 0.0;
  double lambda_ = -1.0;
  double nu_ = 2.0;
};

}  // namespace sae::algos::slam
