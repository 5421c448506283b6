#pragma once
// The visual front-end as the engine runs it, once per keyframe: read the stereo pair, extract
// ORB features (the keyframe's view score) and their stereo points, look for a loop closure among
// older keyframes, and keep the keyframe's best features for later closures and relocalisation.
//
// A loop closure needs three things to agree: the pose estimate (the candidate lies inside a
// Mahalanobis gate grown with the odometry uncertainty since the last closure), appearance (enough
// descriptor matches) and geometry (a RANSAC-verified rigid transform whose prediction error is
// consistent with both covariances). Keyframes close along the path are never candidates: they
// match trivially and add nothing odometry does not already know.
//
// Work per keyframe is bounded: one ORB extraction and stereo match, up to
// candidates.max_appearance_checks descriptor matchings and max_verifications RANSAC runs.
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>

#include "algos/mapping/keyframe_store.hpp"
#include "algos/perception/feature_store.hpp"
#include "algos/perception/keyframe_perception.hpp"
#include "algos/perception/loop_closure.hpp"
#include "algos/slam/pose_graph.hpp"
#include "hal/core/fixed_vector.hpp"
#include "hal/core/status.hpp"
#include "hal/stereo_camera.hpp"

namespace sae::engine {

struct VisualOptions {
  bool enabled = true;               // read the camera on keyframes (view scores)
  bool loop_closure_enabled = true;  // look for and add visual loop closures
  // Stereo visual odometry between consecutive keyframes, fused with the wheel odometry. Off by
  // default: on the default world at drift 1 (3000 s) it verified on a third of the keyframes and
  // made the final ATE worse (1.05 -> 1.35 m without loop closure, 0.22 -> 0.44 m with it) than
  // gyro + encoders with zero-velocity bias updates; its small yaw bias accumulates.
  bool visual_odometry_enabled = false;
  double odometry_consistency_chi2 = 16.27;  // visual vs wheel delta, 3 dof, 99.9 %
  // The verifier's covariance assumes independent point errors; correlated stereo errors make it
  // optimistic, so it is inflated by this factor before fusion.
  double odometry_covariance_scale = 4.0;
  algos::KeyframePerceptionOptions perception;
  // Features kept per stored keyframe: only those with a stereo point (the only ones loop closure
  // and relocalisation use), best ORB response first. 160 keeps a verifiable set (min_inliers 25)
  // at a fifth of the memory of all 500.
  std::size_t stored_features = 160;
  std::size_t store_capacity_keyframes = 2048;
  std::size_t min_points_to_store = 25;  // keyframes with fewer stereo points cannot be verified
  // Candidates must lie this far back along the travelled path (odometry distance).
  double min_path_separation_m = 4.0;
  std::size_t max_verifications = 2;  // RANSAC runs per keyframe, best appearance first
  // The verified transform must agree with the pose-graph prediction within this chi2 (3 dof)
  // under the odometry chain covariance plus the measurement covariance.
  double consistency_chi2 = 16.27;  // 99.9 %
  // Added to that spread (1 sigma): the odometry model is an approximation of the real drift.
  double consistency_floor_m = 0.25;
  double consistency_floor_rad = 0.08;
  // A verified transform this uncertain (1 sigma, from the inlier residuals) is not used: it rests
  // on few or distant points, and such transforms were the ones off by 0.3-0.4 m.
  double max_closure_sigma_m = 0.06;
  double max_closure_sigma_rad = 0.03;
  // The closure's covariance goes into the pose graph scaled by this: as for visual odometry
  // (odometry_covariance_scale), the verifier's covariance assumes independent point errors and is
  // optimistic. With perfect odometry (drift 0, FE, default world) closures were the only error
  // left: final ATE 0.089 m and map accuracy 0.944 at scale 1; 0.036 m and 0.999 at 4; 0.013 m
  // and 1.000 at 16. At drift 1 (SAE, generated homes 1, 14, 16) scales 1, 4 and 16 differed by
  // less than one run's spread; 4 matches the visual odometry's.
  double closure_covariance_scale = 4.0;
  // A keyframe after an accepted closure waits this many keyframes before the next attempt, so a
  // revisit adds a few strong edges instead of one per keyframe.
  std::size_t keyframes_between_closures = 3;
  algos::LoopCandidateOptions candidates;
  algos::LoopClosureOptions closure;
  std::size_t closure_log_capacity = 4096;  // accepted closures kept for reports

  Status validate() const;
};

// One accepted visual loop closure (keyframe indices; measurement = pose of `to` in `from`).
struct VisualLoopClosure {
  std::uint32_t from = 0;
  std::uint32_t to = 0;
  Pose2 measurement;
  std::uint32_t matches = 0;
  std::uint32_t inliers = 0;
  bool added = false;  // the back-end took it (not full, not rejected)
};

enum class VisualOdometryOutcome : std::uint8_t {
  fused = 0,
  no_previous,   // the previous keyframe has no stored features (no image, too few points)
  not_verified,  // RANSAC found no transform with enough inliers
  inconsistent,  // verified, but too far from the wheel odometry
  disabled,
};

struct VisualOdometry {
  VisualOdometryOutcome outcome = VisualOdometryOutcome::disabled;
  Pose2 delta;                 // fused: pose of this keyframe in the previous one
  Eigen::Matrix3d covariance;  // of (x, y, yaw) of delta
  double chi2 = 0.0;           // of the visual-wheel disagreement
  bool fused() const { return outcome == VisualOdometryOutcome::fused; }
};

// Covariance of (x, y, yaw) after the frame change z' = m * z * m^-1 (z a relative pose of the
// camera, m the camera mount in the base frame): z' is linear in the error of z through the
// adjoint of m.
Eigen::Matrix3d mount_adjoint(const Pose2& mount);

struct VisualCounters {
  std::uint64_t frames = 0;                // keyframes with a stereo pair
  std::uint64_t missing_frames = 0;        // keyframes without one (no new frame or a fault)
  std::uint64_t bad_frames = 0;            // black, saturated, flat or wrongly sized
  std::uint64_t stored = 0;                // keyframes kept in the feature store
  std::uint64_t store_full = 0;            // keyframes not kept: store at capacity
  std::uint64_t attempts = 0;              // keyframes searched for a closure
  std::uint64_t candidates_found = 0;      // of those, with an appearance candidate
  std::uint64_t verifications = 0;         // RANSAC runs
  std::uint64_t rejected_geometry = 0;     // too few inliers
  std::uint64_t rejected_consistency = 0;  // verified, but disagrees with the pose estimate
  std::uint64_t rejected_uncertain = 0;    // verified, but too uncertain to use
  std::uint64_t accepted = 0;
  std::uint64_t log_full = 0;  // accepted closures not kept in the log
  std::uint64_t odometry_fused = 0;
  std::uint64_t odometry_not_verified = 0;
  std::uint64_t odometry_inconsistent = 0;
};

// What the front-end asks of the back-end (the engine implements it).
class LoopClosureSink {
 public:
  virtual ~LoopClosureSink() = default;
  // True when the back-end added the edge.
  virtual bool add_visual_loop_closure(std::size_t from, std::size_t to, const Pose2& measurement,
                                       const Eigen::Matrix3d& information) = 0;
};

class VisualFrontEnd {
 public:
  static std::size_t bytes_required(const VisualOptions& options,
                                    const hal::StereoCameraInfo& camera,
                                    std::size_t keyframe_capacity);
  Status reserve(const VisualOptions& options, const hal::StereoCameraInfo& camera,
                 std::size_t keyframe_capacity);

  // Three steps per keyframe, in this order.
  // 1. Keyframe `index` was just taken: features of `frame` (the stereo pair read on this tick, or
  //    nullptr). path_distance_m: odometry distance travelled so far. Returns work units.
  std::uint64_t perceive(std::size_t index, const hal::StereoFrame* frame, double path_distance_m);
  // 2. Visual odometry against the previous keyframe, fused with the wheel delta (pose of this
  //    keyframe in the previous one, with its covariance).
  VisualOdometry odometry(std::size_t index, const Pose2& wheel_delta,
                          const Eigen::Matrix3d& wheel_covariance);
  // 3. Once the keyframe is in `keyframes` and `graph` with its final pose: search a loop closure
  //    among older keyframes, then keep this one's best features. Returns work units.
  std::uint64_t close_and_store(std::size_t index, const algos::KeyframeStore& keyframes,
                                const algos::slam::PoseGraph& graph, LoopClosureSink& sink);

  // The paper's view score of keyframe `index`: features detected, or -1 without an image.
  int view_score(std::size_t index) const {
    return index < view_scores_.size() ? view_scores_[index] : -1;
  }
  const algos::FeatureStore& store() const { return store_; }
  // Keyframe index of a store slot.
  std::uint32_t slot_keyframe(std::size_t slot) const { return slot_keyframe_[slot]; }
  const FixedVector<VisualLoopClosure>& closures() const { return closures_; }
  const VisualCounters& counters() const { return counters_; }
  const VisualOptions& options() const { return options_; }
  const algos::KeyframeFeatures& latest_features() const { return current_; }
  // The latest keyframe has enough stereo points for closures and relocalisation.
  bool has_features() const { return have_features_; }

 private:
  void keep_best_points(const algos::KeyframeFeatures& in, algos::KeyframeFeatures& out);
  std::uint64_t search_closure(std::size_t index, const algos::KeyframeStore& keyframes,
                               const algos::slam::PoseGraph& graph, LoopClosureSink& sink);

  VisualOptions options_;
  hal::StereoCameraInfo camera_;
  bool configured_ = false;
  algos::KeyframePerception perception_;
  algos::KeyframeFeatures current_;   // all features of the latest keyframe
  algos::KeyframeFeatures compact_;   // its best points, as stored
  algos::KeyframeFeatures previous_;  // the previous keyframe's best points (visual odometry)
  std::size_t previous_index_ = 0;
  bool have_previous_ = false;
  algos::FeatureStore store_;
  algos::LoopCandidateSelector selector_;
  algos::LoopClosureVerifier verifier_;
  FixedVector<algos::LoopCandidate> candidates_;
  FixedVector<std::uint32_t> slot_keyframe_;
  FixedVector<Pose2> slot_poses_;
  FixedVector<std::int32_t> view_scores_;  // per keyframe index
  FixedVector<double> path_distance_m_;    // per keyframe index
  FixedVector<std::uint16_t> order_;       // scratch for keep_best_points
  FixedVector<VisualLoopClosure> closures_;
  std::size_t keyframes_since_closure_ = 0;
  bool have_features_ = false;  // the latest keyframe has enough stereo points to be used
  VisualCounters counters_;
};

}  // namespace sae::engine
