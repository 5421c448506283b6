#pragma once
// The SLAM back-end as the engine runs it: every keyframe becomes a pose-graph node joined to the
// previous one by an odometry edge (covariance from the odometry error model); loop closures are
// added as they are verified; the optimiser runs a bounded number of factorisations per tick; once
// it converges the keyframe poses are corrected and the occupancy grid is rebuilt from the
// keyframe scans a slice of keyframes per tick into a second grid, which then replaces the live
// one, so a snapshot always shows one consistent map.
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>

#include "algos/mapping/keyframe_store.hpp"
#include "algos/mapping/occupancy_grid.hpp"
#include "algos/mapping/scan.hpp"
#include "algos/slam/optimizer.hpp"
#include "algos/slam/pose_graph.hpp"
#include "algos/slam/restarting_optimizer.hpp"
#include "hal/support/settings_registry.hpp"
#include "hal/support/status.hpp"

namespace sae::algos::slam {

struct SlamOptions {
  bool enabled = true;
  // Odometry edge standard deviations (1 sigma), grown with the motion between keyframes.
  double translation_sigma_per_m = 0.02;  // m per m travelled
  double heading_sigma_per_rad = 0.02;    // rad per rad turned
  double heading_sigma_per_m = 0.01;      // rad per m travelled
  double translation_sigma_floor_m = 0.005;
  double heading_sigma_floor_rad = 0.002;
  int factorizations_per_tick = 1;              // optimiser work per tick
  std::size_t rebuild_keyframes_per_tick = 40;  // grid rebuild work per tick
  // Edge capacity of the pose graph (odometry + loop closures). A default-world SAE run has
  // about one per keyframe (3 721 for 3 524 keyframes, seed 1; the most on the 20-episode set),
  // so 8 192 (4/3 per keyframe slot of the 6 144) leaves room for a run twice as long with twice
  // the closures. A full graph refuses the edge (refused_edges).
  std::size_t max_edges = 8192;
  // Off-diagonal 3x3 blocks of the factor L the optimiser may hold (76 bytes each). The default
  // world's graph fills 9 743 (2.8 per node after AMD, seed 1; the most on the 20-episode set);
  // 24 576 is 2.5 times that (4 per keyframe slot). A factorisation that needs more is refused,
  // counted in failed_optimisations, and leaves the map as it was.
  std::size_t max_factor_blocks = 24576;
  // Robust kernel on loop closures, so one false closure cannot wreck the map. DCS with a phi
  // large enough that a true closure against accumulated drift (chi2 in the hundreds) keeps its
  // weight; phi = 1 (Agarwal et al.'s default for their information scale) discarded true closures
  // here.
  algos::slam::RobustKernel loop_closure_kernel = algos::slam::RobustKernel::dcs;
  double dcs_phi = 100.0;
  // When a warm-started optimisation converges at a robust cost far above what the graph's size
  // predicts (a local minimum: DCS switching off true closures against a large drift), the
  // rotation-first start is tried too and the lower optimum kept (algos/slam/
  // restarting_optimizer.hpp): two more factorisations, one per tick, and the optimisation from it.
  algos::slam::RestartOptions restart;
  // Edges from the odometry calibrator's scan matches (nearby keyframes' depth scans, ICP) beside
  // the odometry edges: metric where the wheels are not, robust like the loop closures. Off by
  // default until the evaluation says it helps; each edge takes a slot of max_edges (about one
  // per keyframe: raise max_edges and max_factor_blocks by half when turning it on).
  bool scan_match_edges = false;

  Status validate() const;
  // Its keys, under the scope its owner gives (hal/support/settings_registry.hpp).
  void declare_settings(SettingsScope scope);
};

enum class LoopClosureResult : std::uint8_t {
  added,
  unknown_keyframe,
  rejected,
  graph_full,
  disabled
};

class SlamBackend {
 public:
  static std::size_t bytes_required(const SlamOptions& options, std::size_t keyframe_capacity,
                                    std::size_t grid_cells);
  Status reserve(const SlamOptions& options, std::size_t keyframe_capacity,
                 const algos::OccupancyOptions& map);
  // The most work units one step() counts: either factorizations_per_tick factorisations of a
  // graph of at most `keyframe_capacity` nodes, or rebuild_keyframes_per_tick scans integrated
  // into the rebuild grid (`scan_cells_bound` cells each at most).
  static std::uint64_t max_work_units_per_step(const SlamOptions& options,
                                               std::size_t keyframe_capacity,
                                               std::size_t scan_cells_bound);

  // A new keyframe (already in the store at index `keyframe`), joined to the previous one by its
  // wheel odometry.
  void add_keyframe(const algos::KeyframeStore& keyframes, std::size_t keyframe);
  // The same with the odometry edge given (wheel odometry fused with visual odometry): `delta` is
  // the pose of this keyframe in the previous one's frame.
  void add_keyframe(const algos::KeyframeStore& keyframes, std::size_t keyframe, const Pose2& delta,
                    const Eigen::Matrix3d& information);
  // The odometry error model: covariance of a wheel-odometry delta (x, y, yaw).
  Eigen::Matrix3d odometry_covariance(const Pose2& delta) const;
  // The live pose was corrected outside the optimiser (visual odometry): the new correction.
  void set_map_from_odometry(const Pose2& map_from_odometry) {
    map_from_odometry_ = map_from_odometry;
  }
  // A verified loop closure: pose of keyframe `to` in the frame of keyframe `from`.
  LoopClosureResult add_loop_closure(std::size_t from, std::size_t to, const Pose2& measurement,
                                     const Eigen::Matrix3d& information);

  // A scan match between keyframes `from` and `to` (the pose of `to` in `from`'s frame): an edge
  // beside the odometry when scan_match_edges is set. It waits for the next optimisation (a
  // loop closure's); it starts none itself, since it corrects drift of a few centimetres only.
  LoopClosureResult add_scan_constraint(std::size_t from, std::size_t to, const Pose2& measurement,
                                        const Eigen::Matrix3d& information);

  // One tick of work: optimise, then correct keyframes and rebuild the grid. Returns true on the
  // tick the rebuilt grid replaced `live` (the caller marks it changed). Work units added.
  bool step(algos::KeyframeStore& keyframes, const algos::ScanGeometry& geometry,
            algos::OccupancyGrid& live, std::uint64_t& work_units);
  // While a rebuild runs, new scans go into it too (so the swap loses none).
  void integrate_scan_into_rebuild(const algos::ScanGeometry& geometry, const Pose2& pose,
                                   const float* ranges);

  // Map frame <- odometry frame: the correction the latest optimisation implies for the live pose.
  const Pose2& map_from_odometry() const { return map_from_odometry_; }

  // Trace of the position covariance of keyframe `target` relative to `reference` (m^2),
  // propagated along the odometry chain since the later of `reference` and the last loop closure
  // before `target`. NaN when either is unknown.
  double relative_position_variance_m2(std::size_t reference, std::size_t target) const;

  std::uint64_t loop_closures() const { return loop_closures_; }
  std::uint64_t scan_constraints() const { return scan_constraints_; }
  std::uint64_t optimisations() const { return optimisations_; }
  std::uint64_t rebuilds() const { return rebuilds_; }
  std::uint64_t refused_edges() const { return refused_edges_; }
  std::uint64_t failed_optimisations() const { return failed_optimisations_; }
  bool busy() const { return optimising_ || rebuilding_; }
  const algos::slam::PoseGraph& graph() const { return graph_; }
  // The factor of the last factorisation (blocks of L) and its reserved capacity.
  std::size_t factor_blocks() const { return optimizer_.optimizer().factor_blocks(); }
  std::size_t factor_block_capacity() const {
    return optimizer_.optimizer().factor_block_capacity();
  }
  // Rotation-first starts tried after a suspicious optimum, and kept because they ended lower.
  std::uint64_t restarts_tried() const { return optimizer_.restarts_tried(); }
  std::uint64_t restarts_kept() const { return optimizer_.restarts_kept(); }

 private:
  // An edge other than odometry between two keyframes already in the graph; counts a full graph.
  LoopClosureResult add_edge_between(std::size_t from, std::size_t to, const Pose2& measurement,
                                     const Eigen::Matrix3d& information,
                                     algos::slam::EdgeKind kind);
  Eigen::Matrix3d odometry_information(const Pose2& delta) const;

  SlamOptions options_;
  algos::slam::PoseGraph graph_;
  algos::slam::RestartingOptimizer optimizer_;
  algos::OccupancyGrid rebuild_;
  algos::GridRebuilder rebuilder_;
  Pose2 map_from_odometry_;
  bool optimising_ = false;
  bool rebuilding_ = false;
  bool pending_ = false;  // a loop closure arrived during the current optimisation or rebuild
  std::uint64_t loop_closures_ = 0;
  std::uint64_t scan_constraints_ = 0;
  std::uint64_t optimisations_ = 0;
  std::uint64_t rebuilds_ = 0;
  std::uint64_t refused_edges_ = 0;
  std::uint64_t failed_optimisations_ = 0;
};

}  // namespace sae::algos::slam
