#pragma once
// Uncertainty of one keyframe relative to another.
// Exact: from the factorised information matrix H of the optimiser (linearised at the graph's
// current poses): solves H x = e_k only for the (up to 6) columns of the two nodes, never forming
// the inverse, takes the joint 6x6 marginal and maps it through the Jacobian of between(Xi, Xj).
// Cheap: compounds the odometry edge covariances Omega^-1 along the chain i -> j (first-order,
// ignores every loop closure, so it over-estimates once loops have been closed).
// Covariances are in the additive coordinates (dx, dy, dtheta) of Xi^-1 Xj (m^2, m rad, rad^2).
#include <Eigen/Core>
#include <cstdint>

#include "algos/slam/optimizer.hpp"
#include "algos/slam/pose_graph.hpp"
#include "hal/support/status.hpp"

namespace sae::algos::slam {

class Marginals {
 public:
  // Factorises the information matrix at the graph's poses (one factorisation, reusing the
  // optimiser's symbolic analysis; allocates when the problem size changes).
  Status factorize(const PoseGraph& graph, Optimizer& optimizer);
  // Covariance of node `target` in the frame of node `reference`. The anchor has zero covariance,
  // so relative to the anchor this is the absolute marginal.
  Status relative_covariance(std::int32_t reference, std::int32_t target,
                             Eigen::Matrix3d* covariance);
  // Joint 6x6 marginal of (reference, target) in map-frame additive coordinates.
  Status joint_covariance(std::int32_t reference, std::int32_t target,
                          Eigen::Matrix<double, 6, 6>* covariance);
  int solves() const { return solves_; }

 private:
  const PoseGraph* graph_ = nullptr;
  Optimizer* optimizer_ = nullptr;
  Eigen::VectorXd rhs_, column_;
  int solves_ = 0;
};

// Covariance of `target` in the frame of `reference` (reference < target) by compounding the
// odometry edges k -> k+1 between them (the first such edge for each k). Error when the chain
// has a gap. Allocation free.
Status chain_covariance(const PoseGraph& graph, std::int32_t reference, std::int32_t target,
                        Eigen::Matrix3d* covariance);
// The latest node <= target touched by a loop closure (the anchor when none), and the chain
// covariance of target relative to it: a cheap "drift since the last loop closure".
Status covariance_since_last_loop_closure(const PoseGraph& graph, std::int32_t target,
                                          std::int32_t* reference, Eigen::Matrix3d* covariance);

}  // namespace sae::algos::slam
