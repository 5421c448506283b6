#include "algos/slam/slam_backend.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "algos/slam/marginals.hpp"
#include "hal/support/declared_ranges.hpp"

namespace sae::algos::slam {

Status SlamOptions::validate() const {
  ValidationReport report("slam");
  constexpr auto whole = ValidationReport::Numbers::whole;  // counts
  check_declared_ranges(*this, report, "slam");
  report.require_range("slam.translation_sigma_floor_m", translation_sigma_floor_m, 1e-6, 1.0, "m");
  report.require_range("slam.heading_sigma_floor_rad", heading_sigma_floor_rad, 1e-6, 1.0, "rad");
  report.require_range("slam.factorizations_per_tick", factorizations_per_tick, 1, 100, "", whole);
  report.require_range("slam.dcs_phi", dcs_phi, 1e-3, 1e9, "chi2");
  report.require(max_factor_blocks >= max_edges && max_factor_blocks <= 2147483647u,
                 "slam.max_factor_blocks = " + std::to_string(max_factor_blocks) +
                     " must be within [slam.max_edges, 2^31 - 1] blocks (every edge is a block "
                     "of the factor)");
  const Status own = report.status();
  if (!own) return own;
  return restart.validate();
}

std::size_t SlamBackend::bytes_required(const SlamOptions& options, std::size_t keyframe_capacity,
                                        std::size_t grid_cells) {
  algos::slam::PoseGraphOptions graph;
  graph.max_nodes = keyframe_capacity;
  graph.max_edges = options.max_edges;
  algos::slam::OptimizerOptions optimizer;
  optimizer.max_nodes = keyframe_capacity;
  optimizer.max_edges = options.max_edges;
  optimizer.max_factor_blocks = options.max_factor_blocks;
  return algos::slam::PoseGraph::bytes_required(graph) +
         algos::slam::RestartingOptimizer::bytes_required(optimizer) + grid_cells * sizeof(float);
}

Status SlamBackend::reserve(const SlamOptions& options, std::size_t keyframe_capacity,
                            const algos::OccupancyOptions& map) {
  Status s = options.validate();
  if (!s) return s;
  options_ = options;
  algos::slam::PoseGraphOptions graph;
  graph.max_nodes = keyframe_capacity;
  graph.max_edges = options.max_edges;
  s = graph_.reserve(graph);
  if (!s) return s;
  algos::slam::OptimizerOptions optimizer;
  optimizer.max_nodes = keyframe_capacity;
  optimizer.max_edges = options.max_edges;
  optimizer.max_factor_blocks = options.max_factor_blocks;
  optimizer.robust_kernel = options.loop_closure_kernel;
  optimizer.dcs_phi = options.dcs_phi;
  optimizer.robust_loop_closures_only = true;
  optimizer.relative_decrease_tolerance = 1e-9;
  s = optimizer_.reserve(optimizer, options.restart);
  if (!s) return s;
  return rebuild_.reserve(map);
}

Eigen::Matrix3d SlamBackend::odometry_information(const Pose2& delta) const {
  const double d = sae::length(delta.x, delta.y);
  const double turn = std::fabs(delta.yaw);
  const double sigma_t = options_.translation_sigma_floor_m + options_.translation_sigma_per_m * d;
  const double sigma_r = options_.heading_sigma_floor_rad + options_.heading_sigma_per_rad * turn +
                         options_.heading_sigma_per_m * d;
  Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
  information(0, 0) = information(1, 1) = 1.0 / (sigma_t * sigma_t);
  information(2, 2) = 1.0 / (sigma_r * sigma_r);
  return information;
}

Eigen::Matrix3d SlamBackend::odometry_covariance(const Pose2& delta) const {
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  const Eigen::Matrix3d information = odometry_information(delta);
  for (int i = 0; i < 3; ++i) covariance(i, i) = 1.0 / information(i, i);
  return covariance;
}

void SlamBackend::add_keyframe(const algos::KeyframeStore& keyframes, std::size_t keyframe) {
  if (keyframe == 0) {
    add_keyframe(keyframes, keyframe, Pose2{}, Eigen::Matrix3d::Identity());
    return;
  }
  const Pose2 delta =
      keyframes[keyframe - 1].odometry_pose.between(keyframes[keyframe].odometry_pose);
  add_keyframe(keyframes, keyframe, delta, odometry_information(delta));
}

void SlamBackend::add_keyframe(const algos::KeyframeStore& keyframes, std::size_t keyframe,
                               const Pose2& delta, const Eigen::Matrix3d& information) {
  const algos::Keyframe& k = keyframes[keyframe];
  std::int32_t index = -1;
  if (graph_.add_node(k.pose, k.stamp_ns, k.phase, &index, k.id) != algos::slam::GraphStatus::ok) {
    ++refused_edges_;
    return;
  }
  if (index > 0) {
    if (graph_.add_edge(index - 1, index, delta, information, algos::slam::EdgeKind::odometry) !=
        algos::slam::GraphStatus::ok)
      ++refused_edges_;
  }
}

LoopClosureResult SlamBackend::add_edge_between(std::size_t from, std::size_t to,
                                                const Pose2& measurement,
                                                const Eigen::Matrix3d& information,
                                                algos::slam::EdgeKind kind) {
  if (from >= graph_.node_count() || to >= graph_.node_count() || from == to)
    return LoopClosureResult::unknown_keyframe;
  const algos::slam::GraphStatus s =
      graph_.add_edge(static_cast<std::int32_t>(from), static_cast<std::int32_t>(to), measurement,
                      information, kind);
  if (s == algos::slam::GraphStatus::edges_full) {
    ++refused_edges_;
    return LoopClosureResult::graph_full;
  }
  return s == algos::slam::GraphStatus::ok ? LoopClosureResult::added : LoopClosureResult::rejected;
}

LoopClosureResult SlamBackend::add_loop_closure(std::size_t from, std::size_t to,
                                                const Pose2& measurement,
                                                const Eigen::Matrix3d& information) {
  if (!options_.enabled) return LoopClosureResult::disabled;
  const LoopClosureResult added =
      add_edge_between(from, to, measurement, information, algos::slam::EdgeKind::loop_closure);
  if (added != LoopClosureResult::added) return added;
  ++loop_closures_;
  if (optimising_ || rebuilding_)
    pending_ = true;
  else
    optimising_ = true;
  return LoopClosureResult::added;
}

LoopClosureResult SlamBackend::add_scan_constraint(std::size_t from, std::size_t to,
                                                   const Pose2& measurement,
                                                   const Eigen::Matrix3d& information) {
  if (!options_.enabled || !options_.scan_match_edges) return LoopClosureResult::disabled;
  const LoopClosureResult added =
      add_edge_between(from, to, measurement, information, algos::slam::EdgeKind::scan_match);
  if (added == LoopClosureResult::added) ++scan_constraints_;
  return added;
}

std::uint64_t SlamBackend::max_work_units_per_step(const SlamOptions& options,
                                                   std::size_t keyframe_capacity,
                                                   std::size_t scan_cells_bound) {
  const std::uint64_t optimise =
      static_cast<std::uint64_t>(std::max(options.factorizations_per_tick, 0)) * keyframe_capacity;
  const std::uint64_t rebuild =
      static_cast<std::uint64_t>(options.rebuild_keyframes_per_tick) * scan_cells_bound;
  return std::max(optimise, rebuild);
}

bool SlamBackend::step(algos::KeyframeStore& keyframes, const algos::ScanGeometry& geometry,
                       algos::OccupancyGrid& live, std::uint64_t& work_units) {
  if (optimising_) {
    const algos::slam::StepReport report =
        optimizer_.step(graph_, options_.factorizations_per_tick);
    work_units += static_cast<std::uint64_t>(report.factorizations) * graph_.node_count();
    if (report.state == algos::slam::OptimizerState::running) return false;
    optimising_ = false;
    ++optimisations_;
    if (report.state != algos::slam::OptimizerState::converged &&
        report.state != algos::slam::OptimizerState::stalled) {
      // A failed optimisation (numerical failure, factor capacity reached) leaves the keyframes
      // and the map as they were; it is counted and the next loop closure tries again.
      ++failed_optimisations_;
      return false;
    }
    // Correct the keyframes (the graph may trail the store by keyframes added meanwhile: those are
    // carried along with the correction of the last optimised one).
    // The tail moves rigidly with the last optimised keyframe (its poses may carry visual
    // odometry corrections that the odometry frame does not know, so they are not recomputed
    // from it), and so does the live pose.
    const std::size_t optimised = std::min(graph_.node_count(), keyframes.size());
    if (optimised > 0) {
      const Pose2 old_last = keyframes[optimised - 1].pose;
      for (std::size_t i = 0; i < optimised; ++i) keyframes[i].pose = graph_.pose(i);
      const Pose2 correction = keyframes[optimised - 1].pose.compose(old_last.inverse());
      for (std::size_t i = optimised; i < keyframes.size(); ++i)
        keyframes[i].pose = correction.compose(keyframes[i].pose);
      map_from_odometry_ = correction.compose(map_from_odometry_);
    }
    rebuilder_.begin(rebuild_);
    rebuilding_ = true;
    return false;
  }
  if (rebuilding_) {
    std::size_t cells = 0;
    const bool done =
        rebuilder_.step(rebuild_, keyframes, geometry, options_.rebuild_keyframes_per_tick, cells);
    work_units += cells;
    if (!done) return false;
    live.copy_cells_from(rebuild_);
    live.mark_all_dirty();
    rebuilding_ = false;
    ++rebuilds_;
    if (pending_) {
      pending_ = false;
      optimising_ = true;
    }
    return true;
  }
  return false;
}

void SlamBackend::integrate_scan_into_rebuild(const algos::ScanGeometry& geometry,
                                              const Pose2& pose, const float* ranges) {
  if (rebuilding_) algos::integrate_scan(rebuild_, geometry, pose, ranges);
}

double SlamBackend::relative_position_variance_m2(std::size_t reference, std::size_t target) const {
  if (reference >= graph_.node_count() || target >= graph_.node_count() || reference > target)
    return std::numeric_limits<double>::quiet_NaN();
  if (reference == target) return 0.0;
  std::int32_t since = 0;
  Eigen::Matrix3d covariance;
  if (!algos::slam::covariance_since_last_loop_closure(graph_, static_cast<std::int32_t>(target),
                                                       &since, &covariance))
    return std::numeric_limits<double>::quiet_NaN();
  if (since < static_cast<std::int32_t>(reference)) {
    if (!algos::slam::chain_covariance(graph_, static_cast<std::int32_t>(reference),
                                       static_cast<std::int32_t>(target), &covariance))
      return std::numeric_limits<double>::quiet_NaN();
  }
  return covariance(0, 0) + covariance(1, 1);
}

void SlamOptions::declare_settings(SettingsScope scope) {
  scope.real("translation_sigma_per_m", translation_sigma_per_m, "m per m", {1e-5, 1.0});
  scope.real("heading_sigma_per_rad", heading_sigma_per_rad, "rad per rad", {1e-5, 1.0});
  scope.real("heading_sigma_per_m", heading_sigma_per_m, "rad per m", {0.0, 1.0});
  scope.count("max_edges", max_edges, "edges", {1, 10000000});
  scope.count("max_factor_blocks", max_factor_blocks, "blocks");  // [max_edges, 2^31 - 1]
  scope.count("rebuild_keyframes_per_tick", rebuild_keyframes_per_tick, "keyframes per tick",
              {1, 100000});
  scope.flag("enabled", enabled);
  scope.flag("scan_match_edges", scan_match_edges);
}

}  // namespace sae::algos::slam
