#pragma once
// An anytime optimiser that does not stay in a local minimum it can recognise. It warm-starts
// Levenberg-Marquardt from the graph's poses (what an online back-end wants: the previous optimum
// plus the new keyframes), and when that converges at a robust cost far above what a consistent
// graph of this size has (chi2 ~ 3 (m - n + 1) for m edges and n nodes), it also tries the
// rotation-first (chordal) start, optimises from it, and keeps whichever ends lower. The warm
// start ends in such a minimum when loop closures arrive against a drift so large that the robust
// kernel switches them off (sesync/MIT under DCS: robust cost 636.6 warm, 41.16 from the
// rotation-first start, tests/test_slam_datasets.cpp).
//
// Bounded like Optimizer::step: each call spends at most max_factorizations factorisations; the
// rotation-first start is two calls of one factorisation each. Never allocates after reserve().
#include <cstddef>
#include <cstdint>
#include <vector>

#include "algos/slam/optimizer.hpp"
#include "algos/slam/pose_graph.hpp"
#include "hal/support/status.hpp"

namespace sae::algos::slam {

struct RestartOptions {
  bool enabled = true;
  // The rotation-first start is tried when the converged robust cost exceeds
  // cost_ratio * 3 (m - n + 1) + cost_margin (chi2 units). After a try that did not end lower,
  // the next needs a cost above twice the cost of that try's warm optimum, so a graph whose
  // noise model is off does not pay for a futile restart on every loop closure.
  double cost_ratio = 3.0;
  double cost_margin = 30.0;

  Status validate() const;
};

class RestartingOptimizer {
 public:
  static std::size_t bytes_required(const OptimizerOptions& options);
  Status reserve(const OptimizerOptions& options, const RestartOptions& restart);

  // One slice of work, as Optimizer::step. state is running until the warm optimisation and, if
  // tried, the restarted one have converged; the graph then holds the lower of the two.
  StepReport step(PoseGraph& graph, int max_factorizations);

  const Optimizer& optimizer() const { return optimizer_; }
  const std::string& last_error() const { return optimizer_.last_error(); }
  // Rotation-first starts tried, and how many of them ended lower than the warm start.
  std::uint64_t restarts_tried() const { return restarts_tried_; }
  std::uint64_t restarts_kept() const { return restarts_kept_; }
  // A restart is under way: its rotation phase, its translation phase or its optimisation.
  bool restarting() const { return phase_ != Phase::warm; }
  bool rotations_solved() const { return phase_ == Phase::translations; }

 private:
  enum class Phase : std::uint8_t { warm, rotations, translations, restarted };
  bool suspicious(const PoseGraph& graph, double cost) const;
  // Puts the warm optimum back: the saved poses, and nodes added since placed by their odometry
  // edge from the previous node.
  void restore(PoseGraph& graph) const;

  RestartOptions restart_;
  Optimizer optimizer_;
  std::vector<Pose2> saved_;  // the warm optimum while a restart runs (max_nodes reserved)
  std::size_t saved_nodes_ = 0;
  double saved_cost_ = 0.0;
  double futile_cost_ = 0.0;  // warm cost when the last restart did not end lower (0: none)
  Phase phase_ = Phase::warm;
  std::uint64_t restarts_tried_ = 0;
  std::uint64_t restarts_kept_ = 0;
};

}  // namespace sae::algos::slam
