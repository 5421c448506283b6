#include "algos/slam/restarting_optimizer.hpp"

#include <algorithm>

namespace sae::algos::slam {

Status RestartOptions::validate() const {
  ValidationReport report("slam.restart");
  report.require_range("slam.restart_cost_ratio", cost_ratio, 0.0, 1e9, "");
  report.require_range("slam.restart_cost_margin", cost_margin, 0.0, 1e12, "chi2");
  return report.status();
}

std::size_t RestartingOptimizer::bytes_required(const OptimizerOptions& options) {
  return Optimizer::bytes_required(options) + options.max_nodes * sizeof(Pose2);
}

Status RestartingOptimizer::reserve(const OptimizerOptions& options,
                                    const RestartOptions& restart) {
  Status s = restart.validate();
  if (!s) return s;
  s = optimizer_.reserve(options);
  if (!s) return s;
  restart_ = restart;
  saved_.assign(options.max_nodes, Pose2{});
  phase_ = Phase::warm;
  futile_cost_ = 0.0;
  return Status::ok();
}

bool RestartingOptimizer::suspicious(const PoseGraph& graph, double cost) const {
  if (!restart_.enabled || graph.node_count() < 3) return false;
  const double redundancy = std::max(
      1.0, static_cast<double>(graph.edge_count()) - static_cast<double>(graph.node_count()) + 1.0);
  const double bound = restart_.cost_ratio * 3.0 * redundancy + restart_.cost_margin;
  return cost > bound && (futile_cost_ <= 0.0 || cost > 2.0 * futile_cost_);
}

void RestartingOptimizer::restore(PoseGraph& graph) const {
  const std::size_t n = graph.node_count();
  for (std::size_t i = 0; i < saved_nodes_ && i < n; ++i) graph.set_pose(i, saved_[i]);
  for (std::size_t i = std::max<std::size_t>(saved_nodes_, 1); i < n; ++i) {
    // The odometry edge into node i (added with it, so searched from the newest edge back).
    for (std::size_t k = graph.edge_count(); k-- > 0;) {
      const PoseEdge& e = graph.edge(k);
      if (e.kind == EdgeKind::odometry && e.to == static_cast<std::int32_t>(i) &&
          e.from == static_cast<std::int32_t>(i) - 1) {
        graph.set_pose(i, graph.pose(i - 1).compose(e.measurement));
        break;
      }
    }
  }
}

StepReport RestartingOptimizer::step(PoseGraph& graph, int max_factorizations) {
  StepReport report;
  switch (phase_) {
    case Phase::warm: {
      report = optimizer_.step(graph, max_factorizations);
      if (report.state != OptimizerState::converged || !suspicious(graph, report.cost))
        return report;
      saved_nodes_ = graph.node_count();
      for (std::size_t i = 0; i < saved_nodes_; ++i) saved_[i] = graph.pose(i);
      saved_cost_ = report.cost;
      ++restarts_tried_;
      phase_ = Phase::rotations;
      report.state = OptimizerState::running;
      return report;
    }
    case Phase::rotations:
    case Phase::translations: {
      const int phase = phase_ == Phase::rotations ? 0 : 1;
      report.factorizations = 1;
      if (!optimizer_.rotation_first_phase(graph, phase)) {
        // A singular system, or the graph grew between the two phases: keep the warm optimum.
        restore(graph);
        futile_cost_ = saved_cost_;
        phase_ = Phase::warm;
        report.cost = saved_cost_;
        report.state = OptimizerState::converged;
        return report;
      }
      phase_ = phase == 0 ? Phase::translations : Phase::restarted;
      report.state = OptimizerState::running;
      return report;
    }
    case Phase::restarted: {
      report = optimizer_.step(graph, max_factorizations);
      if (report.state == OptimizerState::running) return report;
      phase_ = Phase::warm;
      // Robust costs are sums of non-negative terms, so a lower cost on a graph that has grown
      // meanwhile is lower on the warm start's graph as well.
      if ((report.state == OptimizerState::converged || report.state == OptimizerState::stalled) &&
          report.cost < saved_cost_) {
        ++restarts_kept_;
        futile_cost_ = 0.0;
        return report;
      }
      restore(graph);
      futile_cost_ = saved_cost_;
      report.cost = saved_cost_;
      report.state = OptimizerState::converged;
      return report;
    }
  }
  return report;
}

}  // namespace sae::algos::slam
