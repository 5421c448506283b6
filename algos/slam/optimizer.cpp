// The Levenberg-Marquardt (and Gauss-Newton) loop of the optimiser: its reserved workspace, the
// problem structure, linearisation, damping, factorisation and the anytime step. The edge cost
// and kernels are in edge_cost.cpp, the start-up initial guesses in initial_guess.cpp.
// Over 600 lines on purpose: every part is a member of the one Optimizer and works on its
// reserved workspace and LM state; splitting it further would spread one class over files.
#include "algos/slam/optimizer.hpp"

#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>

#include "algos/slam/graph_connectivity.hpp"
#include "hal/support/deterministic_math.hpp"
#include "hal/support/enum_name.hpp"

namespace sae::algos::slam {

const char* to_string(OptimizerState state) {
  return enum_name(state,
                   {"idle", "running", "converged", "stalled", "invalid_graph", "numerical_failure",
                    "capacity_reached"},
                   "unknown");
}

Status OptimizerOptions::validate() const {
  ValidationReport report("Optimizer");
  require_graph_capacity(report, max_nodes, max_edges, 28);
  report.require(max_factor_blocks <= (std::size_t{1} << 31) - 1,
                 "max_factor_blocks=" + std::to_string(max_factor_blocks) +
                     " must be in [0, 2^31 - 1] (0: 16 x max_nodes)");
  report.require_positive("huber_delta", huber_delta, "sqrt(chi2)");
  report.require_positive("cauchy_scale", cauchy_scale, "sqrt(chi2)");
  report.require_positive("dcs_phi", dcs_phi, "chi2");
  report.require_range("relative_decrease_tolerance", relative_decrease_tolerance, 0.0, 1.0, "1");
  report.require_range("step_tolerance", step_tolerance, 0.0, 1.0, "m or rad");
  report.require_positive("lm_initial_lambda_scale", lm_initial_lambda_scale, "1");
  report.require_positive("lm_max_lambda", lm_max_lambda, "1");
  return report.status();
}

using detail::components_with;
using detail::disconnected_error;

namespace {
// last_error_ is reserved for this many characters, so tick-path messages do not allocate.
constexpr std::size_t kErrorCapacity = 512;
}  // namespace

std::size_t factor_block_capacity_of(const OptimizerOptions& options) {
  if (options.max_factor_blocks > 0) return options.max_factor_blocks;
  // Every linked pair of blocks is a block of L, hence at least max_edges.
  return std::min<std::size_t>(
      std::max(kFactorBlocksPerNode * options.max_nodes, options.max_edges),
      (std::size_t{1} << 31) - 1);
}

std::size_t Optimizer::bytes_required(const OptimizerOptions& o) {
  const std::size_t values = 9 * o.max_edges + 6 * o.max_nodes;
  std::size_t bytes =
      2 * o.max_edges * sizeof(std::uint64_t) +               // pairs, previous
      3 * o.max_nodes * sizeof(std::int32_t) +                // first, degree, union
      o.max_edges * sizeof(std::int32_t) +                    // edge -> pair
      (3 * o.max_nodes + 1) * sizeof(std::int32_t) +          // outer
      values * (sizeof(std::int32_t) + 2 * sizeof(double)) +  // inner, H, damped
      2 * o.max_nodes * sizeof(Pose2) +                       // estimate, candidate
      2 * 3 * o.max_nodes * sizeof(double) +                  // b, dx
      kErrorCapacity +
      BlockLdlt::bytes_required(o.max_nodes, o.max_edges, factor_block_capacity_of(o));
  if (o.linear_solver == LinearSolver::eigen_ldlt) {
    bytes += values * (sizeof(std::int32_t) + sizeof(double)) +  // Eigen's copy of H
             (3 * o.max_nodes + 1) * sizeof(std::int32_t);
  }
  return bytes;
}

Status Optimizer::reserve(const OptimizerOptions& options) {
  const Status valid = options.validate();
  if (!valid) return valid;
  options_ = options;
  const std::size_t values = 9 * options.max_edges + 6 * options.max_nodes;
  pairs_.clear();
  pairs_.reserve(options.max_edges);
  previous_pairs_.clear();
  previous_pairs_.reserve(options.max_edges);
  first_pair_.reserve(options.max_nodes);
  degree_.reserve(options.max_nodes);
  edge_pair_.reserve(options.max_edges);
  outer_.reserve(3 * options.max_nodes + 1);
  inner_.reserve(values);
  h_values_.reserve(values);
  damped_values_.assign(values, 0.0);
  union_parent_.reserve(options.max_nodes);
  estimate_.reserve(options.max_nodes);
  candidate_.reserve(options.max_nodes);
  const auto max_variables = static_cast<Eigen::Index>(3 * options.max_nodes);
  b_ = Eigen::VectorXd::Zero(max_variables);
  dx_ = Eigen::VectorXd::Zero(max_variables);
  last_error_.reserve(kErrorCapacity);
  block_.reserve(options.max_nodes, options.max_edges, factor_block_capacity_of(options));
  h_.resize(0, 0);
  h_.data().squeeze();
  if (options.linear_solver == LinearSolver::eigen_ldlt) {
    h_.reserve(static_cast<Eigen::Index>(values));
  }
  previous_blocks_ = -1;
  prepared_nodes_ = prepared_edges_ = 0;
  state_ = OptimizerState::idle;
  reserved_ = true;
  invalidate();
  return Status::ok();
}

Status Optimizer::set_options(const OptimizerOptions& options) {
  if (options.max_nodes != options_.max_nodes || options.max_edges != options_.max_edges ||
      factor_block_capacity_of(options) != factor_block_capacity_of(options_)) {
    return Status::error(
        "Optimizer::set_options: capacities differ from reserve(); call reserve()");
  }
  const Status valid = options.validate();
  if (!valid) return valid;
  if (options.linear_solver != options_.linear_solver) {
    prepared_nodes_ = 0;  // the next step() prepares and analyses again
    previous_blocks_ = -1;
  }
  options_ = options;
  invalidate();
  if (state_ != OptimizerState::idle && state_ != OptimizerState::invalid_graph &&
      state_ != OptimizerState::capacity_reached) {
    state_ = OptimizerState::running;
  }
  return Status::ok();
}

std::int32_t Optimizer::variable_block(std::int32_t node) const {
  if (node == anchor_) return -1;
  return node < anchor_ ? node : node - 1;
}

Status Optimizer::prepare(const PoseGraph& graph) {
  if (prepare_structure(graph)) return Status::ok();
  return Status::error(last_error_);
}

bool Optimizer::fail(OptimizerState state) {
  state_ = state;
  prepared_nodes_ = prepared_edges_ = 0;
  return false;
}

bool Optimizer::prepare_structure(const PoseGraph& graph) {
  if (!reserved_) {
    last_error_ = "Optimizer::prepare: reserve() was not called";
    return fail(OptimizerState::invalid_graph);
  }
  const std::size_t n = graph.node_count(), m = graph.edge_count();
  if (n == 0) {
    last_error_ = "Optimizer::prepare: the pose graph has no nodes";
    return fail(OptimizerState::invalid_graph);
  }
  // Messages on this path are formatted into the reserved last_error_ (no allocation).
  char message[kErrorCapacity];
  if (n > options_.max_nodes || m > options_.max_edges) {
    std::snprintf(message, sizeof message,
                  "Optimizer::prepare: graph has %zu nodes and %zu edges; optimizer capacity is "
                  "%zu nodes and %zu edges",
                  n, m, options_.max_nodes, options_.max_edges);
    last_error_ = message;
    return fail(OptimizerState::capacity_reached);
  }
  std::int32_t unreached = -1;
  const std::size_t components = components_with(graph, union_parent_, &unreached);
  if (components > 1) {
    last_error_ = disconnected_error(graph, components, unreached).message();
    return fail(OptimizerState::invalid_graph);
  }

  anchor_ = graph.anchor();
  variable_blocks_ = static_cast<std::int32_t>(n) - 1;
  pairs_.clear();
  for (std::size_t k = 0; k < m; ++k) {
    const std::int32_t a = variable_block(graph.edge(k).from);
    const std::int32_t b = variable_block(graph.edge(k).to);
    if (a < 0 || b < 0) continue;
    const auto lo = static_cast<std::uint64_t>(std::min(a, b));
    const auto hi = static_cast<std::uint64_t>(std::max(a, b));
    pairs_.push_back((hi << 32) | lo);
  }
  std::sort(pairs_.begin(), pairs_.end());
  pairs_.erase(std::unique(pairs_.begin(), pairs_.end()), pairs_.end());

  const auto blocks = static_cast<std::size_t>(variable_blocks_);
  first_pair_.assign(blocks, 0);
  degree_.assign(blocks, 0);
  for (std::size_t p = pairs_.size(); p-- > 0;) {
    const auto hi = static_cast<std::size_t>(pairs_[p] >> 32);
    first_pair_[hi] = static_cast<std::int32_t>(p);
    ++degree_[hi];
  }
  outer_.resize(3 * blocks + 1);
  outer_[0] = 0;
  for (std::size_t b = 0; b < blocks; ++b) {
    for (std::size_t c = 0; c < 3; ++c) {
      outer_[3 * b + c + 1] = outer_[3 * b + c] + 3 * degree_[b] + static_cast<std::int32_t>(c) + 1;
    }
  }
  const auto nnz = static_cast<std::size_t>(outer_[3 * blocks]);
  inner_.resize(nnz);
  for (std::size_t b = 0; b < blocks; ++b) {
    for (std::size_t c = 0; c < 3; ++c) {
      auto pos = static_cast<std::size_t>(outer_[3 * b + c]);
      for (std::int32_t q = 0; q < degree_[b]; ++q) {
        const auto lo = static_cast<std::int32_t>(
            pairs_[static_cast<std::size_t>(first_pair_[b] + q)] & 0xffffffffu);
        for (std::int32_t r = 0; r < 3; ++r) inner_[pos++] = 3 * lo + r;
      }
      for (std::size_t r = 0; r <= c; ++r) inner_[pos++] = static_cast<std::int32_t>(3 * b + r);
    }
  }
  edge_pair_.resize(m);
  for (std::size_t k = 0; k < m; ++k) {
    const std::int32_t a = variable_block(graph.edge(k).from);
    const std::int32_t b = variable_block(graph.edge(k).to);
    if (a < 0 || b < 0) {
      edge_pair_[k] = -1;
      continue;
    }
    const std::uint64_t key = (static_cast<std::uint64_t>(std::max(a, b)) << 32) |
                              static_cast<std::uint64_t>(std::min(a, b));
    edge_pair_[k] = static_cast<std::int32_t>(std::lower_bound(pairs_.begin(), pairs_.end(), key) -
                                              pairs_.begin());
  }
  h_values_.assign(nnz, 0.0);

  if (options_.linear_solver == LinearSolver::eigen_ldlt) {
    const auto size = static_cast<Eigen::Index>(3 * blocks);
    if (h_.rows() != size) h_.resize(size, size);
    h_.resizeNonZeros(static_cast<Eigen::Index>(nnz));
    std::memcpy(h_.outerIndexPtr(), outer_.data(), outer_.size() * sizeof(std::int32_t));
    std::memcpy(h_.innerIndexPtr(), inner_.data(), nnz * sizeof(std::int32_t));
    std::fill(h_.valuePtr(), h_.valuePtr() + nnz, 0.0);
  }
  reanalyzed_ = false;
  if (variable_blocks_ != previous_blocks_ || pairs_ != previous_pairs_ ||
      analyzed_solver_ != options_.linear_solver) {
    if (options_.linear_solver == LinearSolver::block_ldlt) {
      if (block_.analyze(variable_blocks_, pairs_) != AnalyzeResult::ok) {
        std::snprintf(message, sizeof message,
                      "Optimizer::prepare: the factor of this graph (%zu nodes, %zu edges) needs "
                      "%zu off-diagonal 3x3 blocks; max_factor_blocks is %zu",
                      n, m, block_.factor_blocks(), block_.factor_block_capacity());
        last_error_ = message;
        previous_blocks_ = -1;  // the analysis is gone: redo it next time
        return fail(OptimizerState::capacity_reached);
      }
    } else {
      ldlt_.analyzePattern(h_);
    }
    analyzed_solver_ = options_.linear_solver;
    previous_pairs_ = pairs_;
    previous_blocks_ = variable_blocks_;
    reanalyzed_ = true;
    ++analyze_count_;
  }
  estimate_.resize(n);
  candidate_.resize(n);
  for (std::size_t i = 0; i < n; ++i) estimate_[i] = graph.pose(i);
  prepared_nodes_ = n;
  prepared_edges_ = m;
  linearized_ = false;
  converged_ = false;
  lambda_ = -1.0;
  nu_ = 2.0;
  state_ = OptimizerState::running;
  last_error_.clear();
  cost_ = evaluate_cost(graph, estimate_);
  return true;
}

namespace {

// The kernel's rho and weight for an edge of squared error s; they stay s and 1 on an edge the
// options leave quadratic (no kernel, or an odometry edge with robust_loop_closures_only).
void edge_kernel(const OptimizerOptions& options, const PoseEdge& edge, double s, double* rho,
                 double* weight) {
  const bool robust = options.robust_kernel != RobustKernel::none &&
                      (!options.robust_loop_closures_only || edge.kind != EdgeKind::odometry);
  if (robust) robust_rho(options.robust_kernel, options, s, rho, weight);
}

}  // namespace

double Optimizer::evaluate_cost(const PoseGraph& graph, const std::vector<Pose2>& poses) const {
  double total = 0.0;
  Eigen::Vector3d e;
  for (std::size_t k = 0; k < graph.edge_count(); ++k) {
    const PoseEdge& edge = graph.edge(k);
    edge_error(poses[static_cast<std::size_t>(edge.from)], poses[static_cast<std::size_t>(edge.to)],
               edge.measurement, &e, nullptr, nullptr);
    const double s = e.dot(edge.information * e);
    double rho = s, weight = 1.0;
    edge_kernel(options_, edge, s, &rho, &weight);
    total += rho;
  }
  return total;
}

void Optimizer::linearize(const PoseGraph& graph) {
  std::fill(h_values_.begin(), h_values_.end(), 0.0);
  b_.head(3 * variable_blocks_).setZero();
  double total = 0.0;
  Eigen::Vector3d e;
  Eigen::Matrix3d ji, jj;
  auto add_diagonal = [this](std::int32_t blk, const Eigen::Matrix3d& h) {
    const auto b = static_cast<std::size_t>(blk);
    for (std::size_t c = 0; c < 3; ++c) {
      const auto base = static_cast<std::size_t>(outer_[3 * b + c] + 3 * degree_[b]);
      for (std::size_t r = 0; r <= c; ++r) {
        h_values_[base + r] += h(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c));
      }
    }
  };
  for (std::size_t k = 0; k < graph.edge_count(); ++k) {
    const PoseEdge& edge = graph.edge(k);
    edge_error(estimate_[static_cast<std::size_t>(edge.from)],
               estimate_[static_cast<std::size_t>(edge.to)], edge.measurement, &e, &ji, &jj);
    const Eigen::Vector3d omega_e = edge.information * e;
    const double s = e.dot(omega_e);
    double rho = s, weight = 1.0;
    edge_kernel(options_, edge, s, &rho, &weight);
    total += rho;
    const Eigen::Matrix3d omega = weight * edge.information;
    const std::int32_t bi = variable_block(edge.from), bj = variable_block(edge.to);
    const Eigen::Matrix3d a = ji.transpose() * omega;
    const Eigen::Matrix3d c = jj.transpose() * omega;
    if (bi >= 0) {
      add_diagonal(bi, a * ji);
      b_.segment<3>(3 * bi) += weight * (ji.transpose() * omega_e);
    }
    if (bj >= 0) {
      add_diagonal(bj, c * jj);
      b_.segment<3>(3 * bj) += weight * (jj.transpose() * omega_e);
    }
    if (bi >= 0 && bj >= 0) {
      // Block (lo, hi) stored in the columns of hi: H_lo,hi = J_lo' W J_hi.
      const Eigen::Matrix3d off = bi < bj ? Eigen::Matrix3d(a * jj) : Eigen::Matrix3d(c * ji);
      const auto p = static_cast<std::size_t>(edge_pair_[k]);
      const auto hi = static_cast<std::size_t>(std::max(bi, bj));
      const auto rank = static_cast<std::int32_t>(p) - first_pair_[hi];
      for (std::size_t col = 0; col < 3; ++col) {
        const auto base = static_cast<std::size_t>(outer_[3 * hi + col] + 3 * rank);
        for (std::size_t r = 0; r < 3; ++r) {
          h_values_[base + r] += off(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(col));
        }
      }
    }
  }
  cost_ = total;
  linearized_ = true;
}

double Optimizer::damping_scale(double diagonal) const {
  // Marquardt: damp each variable in proportion to its own curvature (scale invariant across
  // metres and radians and across very different information magnitudes); else identity.
  return options_.lm_marquardt_scaling ? std::max(diagonal, 1e-12) : 1.0;
}

void Optimizer::load_matrix(double lambda) {
  double* values =
      options_.linear_solver == LinearSolver::block_ldlt ? damped_values_.data() : h_.valuePtr();
  std::copy(h_values_.begin(), h_values_.end(), values);
  if (lambda > 0.0) {
    for (std::size_t col = 0; col + 1 < outer_.size(); ++col) {
      const auto diagonal = static_cast<std::size_t>(outer_[col + 1] - 1);
      values[diagonal] += lambda * damping_scale(h_values_[diagonal]);
    }
  }
}

void Optimizer::solve_linear() {
  if (options_.linear_solver == LinearSolver::block_ldlt) {
    block_.solve(b_.data(), dx_.data());
  } else {
    const Eigen::Index size = 3 * variable_blocks_;
    dx_.head(size) = ldlt_.solve(b_.head(size));
  }
}

bool Optimizer::factorize() {
  if (options_.linear_solver == LinearSolver::block_ldlt) {
    const double* values = damped_values_.data();
    const auto off_diagonal = [this, values](std::int32_t pair, int r, int c) {
      const auto p = static_cast<std::size_t>(pair);
      const auto hi = static_cast<std::size_t>(pairs_[p] >> 32);
      const std::int32_t rank = pair - first_pair_[hi];
      return values[outer_[3 * hi + static_cast<std::size_t>(c)] + 3 * rank + r];
    };
    const auto diagonal = [this, values](std::int32_t blk, int r, int c) {
      const auto b = static_cast<std::size_t>(blk);
      return values[outer_[3 * b + static_cast<std::size_t>(c)] + 3 * degree_[b] + r];
    };
    return block_.factorize(off_diagonal, diagonal);
  }
  ldlt_.factorize(h_);
  if (ldlt_.info() != Eigen::Success) return false;
  // A semi-definite H factorises with zero or negative pivots; reject it like a failure.
  const auto& d = ldlt_.vectorD();
  for (Eigen::Index i = 0; i < d.size(); ++i) {
    if (!(d(i) > 0.0) || !std::isfinite(d(i))) return false;
  }
  return true;
}

StepReport Optimizer::step(PoseGraph& graph, int max_factorizations) {
  StepReport report;
  if (!reserved_) {
    state_ = OptimizerState::invalid_graph;
    last_error_ = "Optimizer::step: reserve() was not called";
    report.state = state_;
    return report;
  }
  if (state_ == OptimizerState::idle || state_ == OptimizerState::invalid_graph ||
      graph.node_count() != prepared_nodes_ || graph.edge_count() != prepared_edges_ ||
      graph.anchor() != anchor_) {
    if (!prepare_structure(graph)) {
      report.state = state_;
      report.cost = cost_;
      return report;
    }
  }
  // A failed factorisation is retried on the next call (the caller may have fixed the graph).
  if (state_ == OptimizerState::numerical_failure) state_ = OptimizerState::running;
  // The graph is the single source of truth: poses changed by the caller since the last call
  // (a re-initialisation, a relocalisation) restart the iteration from them.
  for (std::size_t i = 0; i < estimate_.size(); ++i) {
    const Pose2& p = graph.pose(i);
    const Pose2& q = estimate_[i];
    if (p.x != q.x || p.y != q.y || p.yaw != q.yaw) {
      estimate_[i] = p;
      linearized_ = false;
      converged_ = false;
      lambda_ = -1.0;
    }
  }
  if (!converged_ && (state_ == OptimizerState::converged || state_ == OptimizerState::stalled)) {
    state_ = OptimizerState::running;
  }
  bool changed = false;
  while (!converged_ && report.factorizations < max_factorizations) {
    if (!linearized_) linearize(graph);
    if (!std::isfinite(cost_)) {
      state_ = OptimizerState::numerical_failure;
      last_error_ = "Optimizer::step: the cost is not finite";
      break;
    }
    if (variable_blocks_ == 0) {
      converged_ = true;
      break;
    }
    if (lambda_ < 0.0) {
      double max_diagonal = 0.0;
      for (std::size_t col = 0; col + 1 < outer_.size(); ++col) {
        max_diagonal =
            std::max(max_diagonal, h_values_[static_cast<std::size_t>(outer_[col + 1] - 1)]);
      }
      lambda_ = options_.lm_initial_lambda_scale *
                (options_.lm_marquardt_scaling ? 1.0 : std::max(max_diagonal, 1e-12));
      nu_ = 2.0;
    }
    const bool lm = options_.algorithm == Algorithm::levenberg_marquardt;
    load_matrix(lm ? lambda_ : 0.0);
    ++report.factorizations;
    if (!factorize()) {
      if (!lm) {
        state_ = OptimizerState::numerical_failure;
        last_error_ = "Optimizer::step: the information matrix is singular (Gauss-Newton)";
        break;
      }
      lambda_ *= nu_;
      nu_ *= 2.0;
      if (lambda_ > options_.lm_max_lambda) {
        state_ = OptimizerState::numerical_failure;
        last_error_ = "Optimizer::step: factorisation failed at every damping";
        break;
      }
      continue;
    }
    solve_linear();
    double max_step = 0.0;
    for (std::size_t i = 0; i < estimate_.size(); ++i) {
      const std::int32_t blk = variable_block(static_cast<std::int32_t>(i));
      if (blk < 0) {
        candidate_[i] = estimate_[i];
        continue;
      }
      const Eigen::Index r = 3 * blk;
      const Pose2& x = estimate_[i];
      candidate_[i] = {x.x - dx_(r), x.y - dx_(r + 1), wrap_angle(x.yaw - dx_(r + 2))};
      max_step = std::max({max_step, std::abs(dx_(r)), std::abs(dx_(r + 1)), std::abs(dx_(r + 2))});
    }
    const double new_cost = evaluate_cost(graph, candidate_);
    const double old_cost = cost_;
    if (!lm) {
      estimate_.swap(candidate_);
      changed = true;
      ++report.iterations;
      linearized_ = false;
      cost_ = new_cost;
      if (!std::isfinite(new_cost)) {
        state_ = OptimizerState::numerical_failure;
        last_error_ = "Optimizer::step: the cost became non-finite (Gauss-Newton diverged)";
        break;
      }
      if (std::abs(old_cost - new_cost) <= options_.relative_decrease_tolerance * old_cost ||
          max_step < options_.step_tolerance) {
        converged_ = true;
      }
      continue;
    }
    double damping_norm = 0.0;  // dx' D dx
    for (std::size_t col = 0; col + 1 < outer_.size(); ++col) {
      const auto diagonal = static_cast<std::size_t>(outer_[col + 1] - 1);
      const double d = dx_(static_cast<Eigen::Index>(col));
      damping_norm += damping_scale(h_values_[diagonal]) * d * d;
    }
    const Eigen::Index size = 3 * variable_blocks_;
    const double predicted = dx_.head(size).dot(b_.head(size)) + lambda_ * damping_norm;
    if (std::isfinite(new_cost) && new_cost < old_cost) {
      const double rho = predicted > 0.0 ? (old_cost - new_cost) / predicted : 1.0;
      estimate_.swap(candidate_);
      changed = true;
      ++report.iterations;
      linearized_ = false;
      cost_ = new_cost;
      const double t = 2.0 * rho - 1.0;
      lambda_ *= std::max(1.0 / 3.0, 1.0 - t * t * t);
      nu_ = 2.0;
      if (old_cost - new_cost <= options_.relative_decrease_tolerance * old_cost ||
          max_step < options_.step_tolerance) {
        converged_ = true;
      }
    } else {
      if (max_step < options_.step_tolerance) {
        converged_ = true;
        break;
      }
      lambda_ *= nu_;
      nu_ *= 2.0;
      if (lambda_ > options_.lm_max_lambda) {
        converged_ = true;
        state_ = OptimizerState::stalled;
      }
    }
  }
  if (changed) {
    for (std::size_t i = 0; i < estimate_.size(); ++i) graph.set_pose(i, estimate_[i]);
  }
  if (state_ == OptimizerState::running && converged_) state_ = OptimizerState::converged;
  if (state_ == OptimizerState::converged && !converged_) state_ = OptimizerState::running;
  report.cost = cost_;
  report.state = state_;
  return report;
}

OptimizeSummary Optimizer::optimize(PoseGraph& graph, int max_iterations) {
  OptimizeSummary summary;
  // prepare() resets the iteration state, so a full optimisation always starts fresh.
  if (!prepare_structure(graph)) {
    summary.state = state_;
    return summary;
  }
  summary.cost_initial = cost_;
  summary.cost_final = cost_;
  summary.state = state_;
  while (summary.iterations < max_iterations) {
    const StepReport r = step(graph, 1);
    summary.iterations += r.iterations;
    summary.factorizations += r.factorizations;
    summary.cost_final = r.cost;
    summary.state = r.state;
    if (r.state != OptimizerState::running) break;
    // Guard: LM retries count as factorisations; stop if far beyond the iteration budget.
    if (summary.factorizations > 20 * (max_iterations + 1)) break;
  }
  return summary;
}

bool Optimizer::rotation_first_phase(PoseGraph& graph, int phase) {
  // Errors go to last_error_ (reserved storage) so that no outcome allocates.
  auto refuse = [this](const char* message) {
    rotations_solved_ = false;
    last_error_ = message;
    return false;
  };
  if (!reserved_) return refuse("Optimizer::rotation_first_phase: reserve() was not called");
  const bool same_graph = state_ != OptimizerState::idle &&
                          state_ != OptimizerState::invalid_graph &&
                          graph.node_count() == prepared_nodes_ &&
                          graph.edge_count() == prepared_edges_ && graph.anchor() == anchor_;
  if (phase == 0) {
    rotations_solved_ = false;
    if (!same_graph && !prepare_structure(graph)) return false;
  } else if (phase != 1 || !same_graph || !rotations_solved_) {
    return refuse(
        "Optimizer::rotation_first_phase: phase 1 needs phase 0 on the same graph (nodes and "
        "edges unchanged)");
  }
  const Eigen::Index size = 3 * variable_blocks_;
  if (variable_blocks_ == 0) {
    rotations_solved_ = phase == 0;
    return true;
  }
  std::fill(h_values_.begin(), h_values_.end(), 0.0);
  b_.head(size).setZero();
  auto add_diagonal = [this](std::int32_t blk, const Eigen::Matrix2d& h) {
    const auto b = static_cast<std::size_t>(blk);
    for (std::size_t c = 0; c < 2; ++c) {
      const auto base = static_cast<std::size_t>(outer_[3 * b + c] + 3 * degree_[b]);
      for (std::size_t r = 0; r <= c; ++r)
        h_values_[base + r] += h(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c));
    }
  };
  // h_ij: the (from, to) block; stored as (lo, hi) in the columns of hi like linearize() does.
  auto add_off_diagonal = [this](std::size_t edge, std::int32_t bi, std::int32_t bj,
                                 const Eigen::Matrix2d& h_ij) {
    const Eigen::Matrix2d off = bi < bj ? h_ij : Eigen::Matrix2d(h_ij.transpose());
    const auto p = static_cast<std::size_t>(edge_pair_[edge]);
    const auto hi = static_cast<std::size_t>(std::max(bi, bj));
    const auto rank = static_cast<std::int32_t>(p) - first_pair_[hi];
    for (std::size_t col = 0; col < 2; ++col) {
      const auto base = static_cast<std::size_t>(outer_[3 * hi + col] + 3 * rank);
      for (std::size_t r = 0; r < 2; ++r)
        h_values_[base + r] += off(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(col));
    }
  };
  const Pose2 anchor_pose = graph.pose(static_cast<std::size_t>(anchor_));
  const Eigen::Vector2d r_anchor(sae::cos(anchor_pose.yaw), sae::sin(anchor_pose.yaw));
  const Eigen::Vector2d t_anchor(anchor_pose.x, anchor_pose.y);
  for (std::size_t k = 0; k < graph.edge_count(); ++k) {
    const PoseEdge& e = graph.edge(k);
    const std::int32_t bi = variable_block(e.from), bj = variable_block(e.to);
    if (phase == 0) {
      // Residual r_j - Rz r_i on r = (cos, sin), weight Omega_thth.
      const double kappa = e.information(2, 2);
      const auto [cz, sz] = sae::cos_sin(e.measurement.yaw);
      Eigen::Matrix2d rz;
      rz << cz, -sz, sz, cz;
      const Eigen::Matrix2d identity = kappa * Eigen::Matrix2d::Identity();
      if (bi >= 0) add_diagonal(bi, identity);
      if (bj >= 0) add_diagonal(bj, identity);
      if (bi >= 0 && bj >= 0) {
        add_off_diagonal(k, bi, bj, -kappa * rz.transpose());
      } else if (bi < 0 && bj >= 0) {
        b_.segment<2>(3 * bj) += kappa * rz * r_anchor;
      } else if (bi >= 0) {
        b_.segment<2>(3 * bi) += kappa * rz.transpose() * r_anchor;
      }
      continue;
    }
    // Translations with the angles fixed: e_t = M (tj - ti) - Rz' tz, M = (Ri Rz)'.
    const double a_yaw = candidate_[static_cast<std::size_t>(e.from)].yaw + e.measurement.yaw;
    const auto [ca, sa] = sae::cos_sin(a_yaw);
    Eigen::Matrix2d m;
    m << ca, sa, -sa, ca;
    const auto [cz, sz] = sae::cos_sin(e.measurement.yaw);
    const Eigen::Vector2d c0(-(cz * e.measurement.x + sz * e.measurement.y),
                             -(-sz * e.measurement.x + cz * e.measurement.y));
    const Eigen::Matrix2d mtw = m.transpose() * e.information.topLeftCorner<2, 2>();
    const Eigen::Matrix2d h = mtw * m;
    if (bi >= 0) add_diagonal(bi, h);
    if (bj >= 0) add_diagonal(bj, h);
    if (bi >= 0 && bj >= 0) {
      add_off_diagonal(k, bi, bj, -h);
      b_.segment<2>(3 * bi) += mtw * c0;
      b_.segment<2>(3 * bj) -= mtw * c0;
    } else if (bi < 0 && bj >= 0) {
      b_.segment<2>(3 * bj) -= mtw * (c0 - m * t_anchor);
    } else if (bi >= 0) {
      b_.segment<2>(3 * bi) += mtw * (c0 + m * t_anchor);
    }
  }
  // The third unknown of every block is not part of these systems: 1 on its diagonal, 0 on the
  // right, so it solves to 0 and the 3x3 block pattern serves unchanged.
  for (std::int32_t blk = 0; blk < variable_blocks_; ++blk) {
    const auto b = static_cast<std::size_t>(blk);
    h_values_[static_cast<std::size_t>(outer_[3 * b + 2] + 3 * degree_[b] + 2)] = 1.0;
  }
  load_matrix(0.0);
  if (!factorize()) {
    return refuse(phase == 0 ? "rotation initialisation: the rotation system is singular"
                             : "rotation initialisation: the translation system is singular");
  }
  solve_linear();
  const std::size_t n = graph.node_count();
  if (phase == 0) {
    for (std::size_t i = 0; i < n; ++i) {
      const std::int32_t b = variable_block(static_cast<std::int32_t>(i));
      double yaw = anchor_pose.yaw;
      if (b >= 0) {
        const double c = dx_(3 * b), s = dx_(3 * b + 1);
        yaw = (c == 0.0 && s == 0.0) ? 0.0 : sae::atan2(s, c);
      }
      if (!std::isfinite(yaw)) return refuse("rotation initialisation: a rotation is not finite");
      candidate_[i].yaw = yaw;
    }
    rotations_solved_ = true;
    return true;
  }
  rotations_solved_ = false;
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t b = variable_block(static_cast<std::int32_t>(i));
    if (b < 0) continue;
    if (!std::isfinite(dx_(3 * b)) || !std::isfinite(dx_(3 * b + 1)))
      return refuse("rotation initialisation: a translation is not finite");
  }
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t b = variable_block(static_cast<std::int32_t>(i));
    if (b < 0) continue;
    graph.set_pose(i, {dx_(3 * b), dx_(3 * b + 1), wrap_angle(candidate_[i].yaw)});
  }
  // step() sees the new poses, copies them and restarts LM from them.
  invalidate();
  if (state_ == OptimizerState::converged || state_ == OptimizerState::stalled)
    state_ = OptimizerState::running;
  return true;
}

Status Optimizer::factorize_information(const PoseGraph& graph) {
  if (!prepare(graph)) return Status::error(last_error_);
  if (variable_blocks_ == 0) return Status::ok();
  linearize(graph);
  load_matrix(0.0);
  if (!factorize()) {
    return Status::error(
        "Optimizer::factorize_information: the information matrix is not positive "
        "definite at the current estimate");
  }
  return Status::ok();
}

bool Optimizer::solve_information(const Eigen::VectorXd& rhs, Eigen::VectorXd* solution) {
  const Eigen::Index size = 3 * variable_blocks_;
  if (rhs.size() != size || prepared_nodes_ == 0) return false;
  if (solution->size() != size) solution->resize(size);  // the caller's vector, once per size
  if (options_.linear_solver == LinearSolver::block_ldlt) {
    block_.solve(rhs.data(), solution->data());
  } else {
    *solution = ldlt_.solve(rhs);
  }
  return solution->allFinite();
}

}  // namespace sae::algos::slam
