#pragma once
// The visual front-end as the engine runs it: on each keyframe the stereo pair is captured; then,
// as a pipeline of bounded slices spread over the following ticks, ORB features (the keyframe's
// view score) are extracted a pyramid level at a time, their stereo points are block-matched a
// batch of features at a time, a loop closure is looked for among older keyframes (gating, one
// appearance check per slice, each verification's RANSAC in batches) and the keyframe's best
// features are stored for later closures and relocalisation. A tick does slices until the next
// would pass visual.work_units_per_tick; the largest slice is checked against that budget at
// start-up, so no tick's visual work exceeds it. Results arrive a few ticks after the keyframe:
// its view score reads kViewScorePending until then, and nothing waits for it.
//
// A loop closure needs three things to agree: the pose estimate (the candidate lies inside a
// Mahalanobis gate grown with the odometry uncertainty since the last closure), appearance (enough
// descriptor matches) and geometry (a RANSAC-verified rigid transform whose prediction error is
// consistent with both covariances). Keyframes close along the path are never candidates: they
// match trivially and add nothing odometry does not already know.
//
// Stereo visual odometry between consecutive keyframes (fused into the odometry edges) was
// removed with the pipeline: an edge is added on the keyframe's own tick, before its features
// exist, and when it was on (default world, drift 1) it made the final ATE worse (0.22 -> 0.44 m)
// than gyro + encoders with zero-velocity bias updates.
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "algos/mapping/keyframe_store.hpp"
#include "algos/perception/feature_store.hpp"
#include "algos/perception/keyframe_perception.hpp"
#include "algos/perception/loop_closure.hpp"
#include "algos/perception/view_score.hpp"
#include "algos/slam/pose_graph.hpp"
#include "hal/stereo_camera.hpp"
#include "hal/support/fixed_vector.hpp"
#include "hal/support/random.hpp"
#include "hal/support/settings_registry.hpp"
#include "hal/support/status.hpp"

namespace sae::algos {

struct VisualOptions {
  bool enabled = true;               // read the camera on keyframes (view scores)
  bool loop_closure_enabled = true;  // look for and add visual loop closures
  algos::KeyframePerceptionOptions perception;
  // Features kept per stored keyframe: only those with a stereo point (the only ones loop closure
  // and relocalisation use), best ORB response first. 160 keeps a verifiable set (min_inliers 25)
  // at a fifth of the memory of all 500.
  std::size_t stored_features = 160;
  // Keyframe culling (after ORB-SLAM's): a keyframe adds no view when an already stored keyframe
  // lies within cull_distance_m and cull_angle_rad of it (pose estimates) and shares at least
  // cull_shared_fraction of its stored features (shared_features below: a descriptor within
  // cull_max_hamming bits); such a keyframe is not stored (culled). Its own closure search
  // still runs. Only the nearest stored keyframe within the distance and angle is compared (one
  // matching per keyframe). cull_distance_m = 0 stores every keyframe.
  // Culling starts once cull_from_fraction of the store's slots hold keyframes: until then
  // every keyframe is stored, as it would be without culling, because culled views cost loop
  // closures. Replayed on unculled runs, culling from the start at 1.0 m, 0.6 rad and 0.3 (first
  // tried; FE's success on the 20-episode set fell from 0.6 to 0.2) would have dropped the stored
  // keyframe of 12 of FE's 15 loop closures on generated-2 seed 1, 15 of 23 on generated-1
  // seed 2 and 15 of 27 on generated-4 seed 2, and the neighbour it was culled against verified
  // in its place for only 2, 0 and 3 of them: a closure's old keyframe is usually one that shares
  // under 60 % with its nearest stored neighbour, so a 30 % threshold culls exactly the views
  // revisits close against. At 0.5 m, 0.3 rad and 0.7 the replay keeps 15 of 15, 18 of 23 and 26
  // of 27, yet culling from the start even at those values lost the default world's SAE run
  // (map accuracy 0.838 against 0.902) and half of FE's closures on generated-1 seed 2. From two
  // thirds of 3072 slots on, every run of the 20-episode set that stored at most 2048 keyframes
  // (all but SAE's two on generated home 1) is as it was, and those two store the views that a
  // full store of 2048 used to refuse, less the redundant ones.
  std::size_t store_capacity_keyframes = 3072;
  // With a saved map loaded the engine gives the live store only the slots the memory budget
  // leaves after the map (Engine::configure), never fewer than this.
  std::size_t min_store_capacity_keyframes = 64;
  double cull_distance_m = 0.5;
  double cull_angle_rad = 0.3;            // 17 degrees
  double cull_shared_fraction = 0.7;      // of the keyframe's stored features
  double cull_from_fraction = 2.0 / 3.0;  // of the store's slots filled before culling starts
  std::size_t cull_max_hamming = 40;      // bits of 256
  std::size_t min_points_to_store = 25;   // keyframes with fewer stereo points cannot be verified
  // Candidates must lie this far back along the travelled path (odometry distance).
  double min_path_separation_m = 4.0;
  // While no candidate is that far back (the turn at home that starts a mission), those this
  // much turning back instead (odometry rotation, either direction): the end of the turn sees its
  // start again from the same place, and that closure measures the gyro's error over the turn,
  // which otherwise stays in the whole map. 0 = distance only. On the QCS605 backend the home
  // turn once closed 7.5 degrees wrong: the stereo nodes, read only on keyframes, had filled
  // their buffers with frames from just after the last read, so every pair was 0.3-4.7 s older
  // than its keyframe's pose (in a turn at 0.5 rad/s, 0.15 rad). The backend now drains its
  // cameras between ticks and the engine refuses a stale pair (max_pair_age_frames).
  double min_turn_separation_rad = 5.5;
  // A keyframe's stereo pair older (or newer) than this many of the camera's frame periods
  // against the keyframe's time is not used (EngineCounters::camera_pairs_stale): the keyframe's
  // pose is the tick's, and the pair is placed there. A camera that delivers its newest frame is
  // always within one period; the margin covers jitter in its stamps.
  double max_pair_age_frames = 1.5;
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
  // The closure's covariance goes into the pose graph scaled by this: the verifier's covariance
  // assumes independent point errors and is optimistic. With perfect odometry (drift 0, FE,
  // default world) closures were the only error left: final ATE 0.089 m and map accuracy 0.944 at
  // scale 1; 0.036 m and 0.999 at 4; 0.013 m and 1.000 at 16. At drift 1 (SAE, generated homes 1,
  // 14, 16) scales 1, 4 and 16 differed by less than one run's spread.
  double closure_covariance_scale = 4.0;
  // A keyframe after an accepted closure waits this many keyframes before the next attempt, so a
  // revisit adds a few strong edges instead of one per keyframe.
  std::size_t keyframes_between_closures = 3;
  algos::LoopCandidateOptions candidates;
  algos::LoopClosureOptions closure;
  std::size_t closure_log_capacity = 4096;  // accepted closures kept for reports
  // The pipeline. Work units approximate nanoseconds of this stage on the reference machine (a
  // desktop x86 core; an A75 takes about twice as long): 2 M keeps a tick's visual work near 2 ms
  // there. A keyframe costs about 4.5 M for its features and up to 3 M more for its closure
  // search, so 2-4 ticks; lighthouse spins make one every 5 ticks (15 degrees at 0.5 rad/s),
  // faster turns every 3. The capture slots absorb the bursts; when all are taken the keyframe
  // in progress skips its closure search (searches_skipped_behind), and a keyframe taken while
  // every slot waits gets no image (skipped_busy).
  std::size_t work_units_per_tick = 2000000;
  std::size_t capture_slots = 6;
  std::size_t ransac_iterations_per_slice = 128;
  // Test seam for the fault sweep, 0 in every real run: this fraction of the candidates handed to
  // verification is swapped for another stored keyframe (half the eligible ones away along the
  // path: another place), as a wrong appearance match would be. The swap is drawn from a fixed
  // seed, so runs stay deterministic; nothing else reads it. The simulator cannot inject this
  // honestly (a camera view that truly resembles another place is a property of the world), and
  // ground truth never reaches the engine: the verifier has to reject these on geometry and
  // consistency alone. Counted in VisualCounters::test_wrong_candidates and _accepted.
  double test_wrong_candidate_fraction = 0.0;

  Status validate() const;
  // Its keys, under the scope its owner gives (hal/support/settings_registry.hpp).
  void declare_settings(SettingsScope scope);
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

// Covariance of (x, y, yaw) after the frame change z' = m * z * m^-1 (z a relative pose of the
// camera, m the camera mount in the base frame): z' is linear in the error of z through the
// adjoint of m.
Eigen::Matrix3d mount_adjoint(const Pose2& mount);

struct VisualCounters {
  std::uint64_t frames = 0;                   // keyframes with a stereo pair
  std::uint64_t missing_frames = 0;           // keyframes without one (no new frame or a fault)
  std::uint64_t skipped_busy = 0;             // keyframes not captured: every capture slot waited
  std::uint64_t searches_skipped_behind = 0;  // stored without a closure search: slots full
  std::uint64_t bad_frames = 0;               // black, saturated, flat or wrongly sized
  std::uint64_t stored = 0;                   // keyframes kept in the feature store
  std::uint64_t store_full = 0;               // keyframes not kept: store at capacity
  std::uint64_t culled = 0;                   // keyframes not kept: a stored one has the view
  std::uint64_t attempts = 0;                 // keyframes searched for a closure
  std::uint64_t candidates_found = 0;         // of those, with an appearance candidate
  std::uint64_t verifications = 0;            // RANSAC runs
  std::uint64_t rejected_geometry = 0;        // too few inliers
  std::uint64_t rejected_consistency = 0;     // verified, but disagrees with the pose estimate
  std::uint64_t rejected_uncertain = 0;       // verified, but too uncertain to use
  std::uint64_t accepted = 0;
  std::uint64_t log_full = 0;               // accepted closures not kept in the log
  std::uint64_t slices = 0;                 // pipeline slices run
  std::uint64_t max_latency_ticks = 0;      // keyframe taken -> its pipeline done, worst case
  std::uint64_t test_wrong_candidates = 0;  // swapped by the test seam
  std::uint64_t test_wrong_candidates_accepted = 0;  // of those, accepted as closures
};

// What the front-end asks of the back-end (the engine implements it).
// Features of `a` whose descriptor lies within max_hamming bits of some descriptor of `b` (no
// ratio test: the question is whether b sees the same points, not which match is unambiguous).
// Work: |a| x |b| descriptor comparisons at most.
std::size_t shared_features(const algos::KeyframeFeatures& a, const algos::KeyframeFeatures& b,
                            int max_hamming);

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
  // What one slot of the feature store adds to bytes_required().
  static std::size_t bytes_per_store_slot(const VisualOptions& options);
  Status reserve(const VisualOptions& options, const hal::StereoCameraInfo& camera,
                 std::size_t keyframe_capacity);

  // The keyframe tick. capture_slot(): where to read the keyframe's stereo pair (nullptr: the
  // camera is off or every slot still waits). Then keyframe_taken() with whether the slot now
  // holds the pair; path_distance_m and path_rotation_rad are the odometry distance travelled and
  // rotation turned (either direction) so far.
  hal::StereoFrame* capture_slot();
  void keyframe_taken(std::size_t index, bool captured, double path_distance_m,
                      double path_rotation_rad);
  // One tick of pipeline work, at most options().work_units_per_tick. Returns the work units.
  std::uint64_t step(const algos::KeyframeStore& keyframes, const algos::slam::PoseGraph& graph,
                     LoopClosureSink& sink);
  // Keyframes waiting or in progress.
  bool busy() const { return queued_ > 0; }
  // The keyframe whose features became ready during the last step() (for relocalisation
  // queries; its features are latest_features() until the next step()).
  bool features_ready(std::size_t* index) const {
    if (ready_index_ < 0) return false;
    *index = static_cast<std::size_t>(ready_index_);
    return true;
  }

  // The paper's view score of keyframe `index`: features detected, -1 without an image,
  // kViewScorePending while it is being extracted.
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

 private:
  enum class Stage : std::uint8_t {
    begin,          // check the frame, build the pyramid
    extract,        // one pyramid level, then stereo batches
    gate,           // plausible stored keyframes by the pose estimate
    appearance,     // one gated keyframe's descriptor matching
    verify_begin,   // matches and geometry of one candidate
    verify_ransac,  // a batch of hypotheses
    verify_finish,  // refinement, checks, the closure
    store,          // keep the best points
  };
  struct Capture {
    hal::StereoFrame frame;
    std::uint32_t keyframe = 0;
    std::uint64_t taken_tick = 0;
  };
  std::uint64_t next_slice_work_units() const;
  // Runs the next slice of the head capture; true when its keyframe is done.
  bool run_slice(const algos::KeyframeStore& keyframes, const algos::slam::PoseGraph& graph,
                 LoopClosureSink& sink);
  bool begin_search(std::size_t index, const algos::KeyframeStore& keyframes,
                    const algos::slam::PoseGraph& graph);
  void finish_verification(std::size_t index, const algos::LoopClosureResult& result,
                           const algos::KeyframeStore& keyframes, LoopClosureSink& sink);
  void keep_best_points(const algos::KeyframeFeatures& in, algos::KeyframeFeatures& out);
  void store_current(std::size_t index, const algos::KeyframeStore& keyframes);
  // True when a stored keyframe already has this keyframe's view (see VisualOptions culling).
  bool redundant(std::size_t index, const algos::KeyframeStore& keyframes);
  // Whether a keyframe is tested for culling with stored_slots of capacity filled.
  static bool culling(const VisualOptions& options, std::size_t stored_slots, std::size_t capacity);
  static std::uint64_t store_work_units(const VisualOptions& options, std::size_t features,
                                        std::size_t stored_slots, std::size_t capacity);

  VisualOptions options_;
  hal::StereoCameraInfo camera_;
  bool configured_ = false;
  algos::KeyframePerception perception_;
  algos::KeyframeFeatures current_;  // all features of the keyframe in progress
  algos::KeyframeFeatures compact_;  // its best points, as stored
  algos::FeatureStore store_;
  algos::LoopCandidateSelector selector_;
  algos::LoopClosureVerifier verifier_;
  FixedVector<algos::LoopCandidate> candidates_;
  FixedVector<std::uint32_t> slot_keyframe_;
  FixedVector<Pose2> slot_poses_;
  FixedVector<std::int32_t> view_scores_;  // per keyframe index
  FixedVector<double> path_distance_m_;    // per keyframe index
  FixedVector<double> path_rotation_rad_;  // per keyframe index
  FixedVector<std::uint16_t> order_;       // scratch for keep_best_points
  FixedVector<VisualLoopClosure> closures_;
  // Capture ring: queued_ keyframes from head_ on.
  std::vector<Capture> captures_;  // sized once in reserve()
  std::size_t head_ = 0;
  std::size_t queued_ = 0;
  std::uint64_t tick_ = 0;
  // The head keyframe's progress.
  Stage stage_ = Stage::begin;
  std::size_t appearance_next_ = 0;
  std::size_t verification_ = 0;       // candidate being verified
  bool verification_swapped_ = false;  // by the wrong-candidate test seam
  Random wrong_candidate_random_{0x5AE0F417u};
  double covariance_[3][3] = {};          // map-frame covariance of the head keyframe (search)
  std::int64_t last_closure_index_ = -1;  // keyframe of the last accepted closure
  std::int64_t ready_index_ = -1;
  VisualCounters counters_;
};

}  // namespace sae::algos
