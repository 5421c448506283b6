#pragma once
// Vision-only loop-closure verification between two keyframes, and loop-candidate selection.
//
// Verification: descriptors of features with a 3D point are matched (Hamming, Lowe ratio test,
// mutual best), then RANSAC over 2-point minimal sets (seeded sae::Random, fresh per call, so a
// pair always gives the same answer) estimates the rigid SE(2) transform between the ground-plane
// projections (x forward, y left) of the matched points; the inliers are refined by closed-form
// least squares. The covariance is sigma^2 (J^T J)^-1 with sigma^2 the residual variance of the
// inliers (floored). Work per call: |a| x |b| descriptor comparisons + ransac_iterations x
// matches residuals.
//
// Candidate selection: keyframes whose pose estimate is within a Mahalanobis gate of the current
// pose estimate (current covariance plus a "shares a view" spread) are ranked by distance; the
// nearest max_appearance_checks are matched by appearance and kept when they have enough matches.
// The gate is what stops perceptual aliasing (the same texture in two places): appearance alone
// cannot tell those apart.
#include <cstddef>
#include <cstdint>

#include "algos/perception/feature_store.hpp"
#include "algos/perception/keyframe_features.hpp"
#include "hal/support/fixed_vector.hpp"
#include "hal/support/pose2.hpp"
#include "hal/support/random.hpp"
#include "hal/support/settings_registry.hpp"
#include "hal/support/status.hpp"

namespace sae::algos {

struct LoopClosureOptions {
  double ratio_test = 0.8;           // best < ratio * second-best Hamming distance
  int max_hamming_distance = 64;     // of 256 bits
  bool mutual_check = true;          // a's best in b must have a as its best in a
  int ransac_iterations = 256;       // minimal sets tried
  double inlier_threshold_m = 0.08;  // ground-plane residual of a 2-point hypothesis
  // Stereo point model (covariance of each ground-plane point, used for the inlier test after
  // RANSAC, the weighted refinement and the output covariance): disparity and bearing noise.
  double sigma_disparity_px = 0.2;
  double sigma_bearing_rad = 0.003;  // about 0.7 px at fx = 228 px
  double min_point_sigma_m = 0.01;   // floor added to every point
  double inlier_chi2 = 9.21;         // 2 degrees of freedom, 99 %
  int refinement_iterations = 5;     // Gauss-Newton steps on the weighted inliers
  int min_inliers = 25;
  double max_point_range_m = 6.0;      // points farther along x are not used (depth noise ~ z^2)
  double min_pair_separation_m = 0.2;  // minimal-set points closer than this are skipped
  double min_sigma_xy_m = 0.01;        // covariance floor
  double min_sigma_yaw_rad = 0.005;
  std::uint64_t seed = 1;

  Status validate() const;
};

enum class LoopClosureOutcome : std::uint8_t {
  accepted = 0,
  too_few_points,   // fewer than min_inliers features with a 3D point in one keyframe
  too_few_matches,  // fewer than min_inliers descriptor matches
  too_few_inliers,  // no transform explains min_inliers matches
  not_configured,
};
const char* to_string(LoopClosureOutcome outcome);

struct LoopClosureResult {
  LoopClosureOutcome outcome = LoopClosureOutcome::not_configured;
  // Pose of keyframe b's camera in keyframe a's camera frame (p_a = relative * p_b), i.e.
  // camera_a.between(camera_b).
  Pose2 relative;
  double covariance[3][3] = {};  // of (x, y, yaw) of `relative`: m^2, m*rad, rad^2
  std::size_t matches = 0;
  std::size_t inliers = 0;
  double rms_m = 0.0;  // inlier residual
  bool accepted() const { return outcome == LoopClosureOutcome::accepted; }
};

struct FeatureMatch {
  std::uint16_t a = 0;
  std::uint16_t b = 0;
  std::uint16_t distance = 0;
};

class LoopClosureVerifier {
 public:
  Status configure(const LoopClosureOptions& options, std::size_t max_features);
  static std::size_t bytes_required(const LoopClosureOptions& options, std::size_t max_features);

  // Descriptor matches between features that have 3D points (stored in matches()).
  std::size_t match(const KeyframeFeatures& a, const KeyframeFeatures& b);
  LoopClosureResult verify(const KeyframeFeatures& a, const KeyframeFeatures& b);
  // verify() in stages, so that a tick does a bounded slice: begin() counts usable points,
  // matches descriptors and prepares the match geometry (false: the outcome is decided, see
  // staged_result()); ransac() tries up to `max_iterations` hypotheses per call and returns true
  // once all ransac_iterations are done; finish() refines and gives what verify() gives.
  bool begin(const KeyframeFeatures& a, const KeyframeFeatures& b);
  bool ransac(std::size_t max_iterations);
  LoopClosureResult finish();
  const LoopClosureResult& staged_result() const { return staged_; }
  // Matches of the staged verification (hypotheses cost one residual per match each).
  std::size_t staged_matches() const { return staged_n_; }

  const FixedVector<FeatureMatch>& matches() const { return matches_; }
  const LoopClosureOptions& options() const { return options_; }

 private:
  struct Rigid2 {
    double c = 1.0, s = 0.0, tx = 0.0, ty = 0.0;
    void apply(double x, double y, double& ox, double& oy) const {
      ox = c * x - s * y + tx;
      oy = s * x + c * y + ty;
    }
  };
  double mahalanobis(const Rigid2& t, std::size_t k, double& rx, double& ry, double& wxx,
                     double& wxy, double& wyy) const;
  std::size_t count_hypothesis(const Rigid2& t) const;
  std::size_t mark_inliers(const Rigid2& t);

  LoopClosureOptions options_;
  bool configured_ = false;
  FixedVector<FeatureMatch> matches_;
  FixedVector<std::int32_t> best_a_of_b_;  // per b feature: best a
  FixedVector<std::int32_t> best_distance_of_b_;
  FixedVector<std::uint8_t> inlier_;
  FixedVector<std::uint8_t> usable_b_;  // match(): per b feature, has a usable point
  struct MatchGeometry {
    double ax, ay, bx, by;    // ground-plane points
    double a_xx, a_xy, a_yy;  // their covariances
    double b_xx, b_xy, b_yy;
  };
  FixedVector<MatchGeometry> geometry_;
  // State of a staged verification.
  LoopClosureResult staged_;
  std::size_t staged_n_ = 0;
  Random random_{1};
  Rigid2 best_;
  std::size_t best_count_ = 0;
  int iteration_ = 0;
};

struct LoopCandidateOptions {
  double gate_chi2 = 11.34;     // 3 degrees of freedom, 99 %
  double view_radius_m = 1.0;   // added as a 1-sigma spread: poses this far apart can share a view
  double view_angle_rad = 0.5;  // same for heading (about 29 degrees)
  std::size_t max_appearance_checks = 16;  // work bound: keyframes matched per call
  std::size_t min_matches = 30;
  std::size_t max_candidates = 4;

  Status validate() const;
  // Its keys, under the scope its owner gives (hal/support/settings_registry.hpp).
  void declare_settings(SettingsScope scope);
};

struct LoopCandidate {
  std::size_t slot = 0;  // FeatureStore slot
  double mahalanobis2 = 0.0;
  std::size_t matches = 0;
};

enum class LoopCandidateOutcome : std::uint8_t {
  found = 0,
  none_in_gate,        // no stored keyframe is plausible given the pose uncertainty
  none_by_appearance,  // some are, but none has enough matches
  bad_covariance,      // not symmetric positive definite or not finite
  not_configured,
};

class LoopCandidateSelector {
 public:
  Status configure(const LoopCandidateOptions& candidates, const LoopClosureOptions& matching,
                   std::size_t max_features);

  // current_pose / covariance (x, y, yaw): the current keyframe's estimate in the map frame;
  // slot_poses[i]: the estimate of store slot i's keyframe (slot_count <= store.size()).
  // Candidates are written to `out` (cleared; best first: most matches, then lowest slot).
  LoopCandidateOutcome select(const Pose2& current_pose, const double covariance[3][3],
                              const KeyframeFeatures& current, const FeatureStore& store,
                              const Pose2* slot_poses, std::size_t slot_count,
                              FixedVector<LoopCandidate>& out);
  // select() in stages for a per-tick budget: gate() keeps the plausible slots (cheap: one
  // Mahalanobis distance per slot), then check_appearance(k, ...) matches gated slot k against
  // the current features (the expensive part: one descriptor matching each) and inserts it into
  // `out` when it has enough matches; outcome() after the last. `out` is cleared by gate().
  LoopCandidateOutcome gate(const Pose2& current_pose, const double covariance[3][3],
                            const FeatureStore& store, const Pose2* slot_poses,
                            std::size_t slot_count, FixedVector<LoopCandidate>& out);
  std::size_t gated_count() const { return gated_.size(); }
  void check_appearance(std::size_t k, const KeyframeFeatures& current, const FeatureStore& store,
                        FixedVector<LoopCandidate>& out);
  static LoopCandidateOutcome outcome(const FixedVector<LoopCandidate>& out) {
    return out.empty() ? LoopCandidateOutcome::none_by_appearance : LoopCandidateOutcome::found;
  }

  // Squared Mahalanobis distance of `other` from `current_pose` under covariance + view spread;
  // negative when the matrix is not positive definite.
  double mahalanobis2(const Pose2& current_pose, const double covariance[3][3],
                      const Pose2& other) const;

 private:
  LoopCandidateOptions options_;
  bool configured_ = false;
  LoopClosureVerifier verifier_;
  FixedVector<LoopCandidate> gated_;
};

// Relocalisation against a saved map (no pose prior): a window of store slots is matched by
// appearance, the best one with enough matches is verified. Work per call: max_appearance_checks
// slots; call again with next_slot to scan a larger map over several calls.
struct RelocalisationResult {
  bool found = false;
  std::size_t slot = 0;
  std::size_t matches = 0;
  LoopClosureResult closure;  // pose of the current camera in the slot keyframe's camera frame
  std::size_t next_slot = 0;  // where the next call continues (0 after the last slot)
};

class Relocaliser {
 public:
  Status configure(const LoopCandidateOptions& candidates, const LoopClosureOptions& matching,
                   std::size_t max_features);
  RelocalisationResult relocalise(const KeyframeFeatures& current, const FeatureStore& store,
                                  std::size_t first_slot);
  // The same over a list of slots (a pose-prior-guided search: the saved keyframes near the
  // predicted pose, nearest first): a window of max_appearance_checks entries of `slots` from
  // `first`; next_slot is then an index into the list (0 after its last entry).
  RelocalisationResult relocalise_listed(const KeyframeFeatures& current, const FeatureStore& store,
                                         const std::uint32_t* slots, std::size_t count,
                                         std::size_t first);

 private:
  LoopCandidateOptions options_;
  LoopClosureVerifier verifier_;
  bool configured_ = false;
};

}  // namespace sae::algos
