// The paper's lighthouse on a generated home: keyframes of an in-place rotation are stored; coming
// back later near the same spot, every returning view picks its candidate through the Mahalanobis
// gate and appearance and is verified against the renderer's ground truth.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>

#include "algos/perception/feature_store.hpp"
#include "algos/perception/keyframe_perception.hpp"
#include "algos/perception/loop_closure.hpp"
#include "platform/sim/stereo_renderer.hpp"

using namespace sae;

TEST_CASE("a lighthouse rotation is re-acquired from a nearby pose") {
  hal::StereoCameraInfo camera;
  camera.intrinsics.width_px = 320;
  camera.intrinsics.height_px = 240;
  camera.intrinsics.fx_px = 160.0 / std::tan(35.0 * kPi / 180.0);
  camera.intrinsics.fy_px = camera.intrinsics.fx_px;
  camera.intrinsics.cx_px = 159.5;
  camera.intrinsics.cy_px = 119.5;
  camera.baseline_m = 0.06;
  sim::World home;
  REQUIRE(sim::generate_home(1, {}, home));
  sim::StereoRenderer renderer;
  REQUIRE(renderer.init(home, camera, {}, 31));
  algos::KeyframePerception perception;
  REQUIRE(perception.configure({}, camera));
  algos::FeatureStore store;
  REQUIRE(store.reserve({16, 500}));
  algos::LoopCandidateSelector selector;
  REQUIRE(selector.configure({}, {}, 500));
  algos::LoopClosureVerifier verifier;
  REQUIRE(verifier.configure({}, 500));
  hal::StereoFrame frame;
  frame.allocate(camera.intrinsics);
  algos::KeyframeFeatures features;
  features.reserve(500);

  // The lighthouse: 12 keyframes, 30 degrees apart, at the start.
  const int views = 12;
  Pose2 lighthouse[views];
  for (int k = 0; k < views; ++k) {
    lighthouse[k] = {home.start.x, home.start.y, wrap_angle(home.start.yaw + k * kPi / 6)};
    REQUIRE(renderer.render(lighthouse[k], 1.0, frame) == sim::RenderResult::rendered);
    perception.process(frame, features);
    REQUIRE(store.add(static_cast<std::uint32_t>(k), features) == algos::StoreResult::stored);
  }
  // Coming back 0.25 m away, headings 12 degrees off the lighthouse's, with a pose estimate that
  // has drifted by (0.1 m, -0.05 m, 0.03 rad) and a covariance to match.
  const double covariance[3][3] = {{0.04, 0.0, 0.0}, {0.0, 0.04, 0.0}, {0.0, 0.0, 0.01}};
  const Pose2 drift{0.1, -0.05, 0.03};
  FixedVector<algos::LoopCandidate> candidates(4);
  int accepted = 0, right_keyframe = 0, precise = 0, within_3_sigma = 0;
  for (int k = 0; k < views; ++k) {
    const Pose2 truth{home.start.x + 0.2, home.start.y - 0.15,
                      wrap_angle(home.start.yaw + k * kPi / 6 + 0.21)};
    const Pose2 estimate{truth.x + drift.x, truth.y + drift.y, wrap_angle(truth.yaw + drift.yaw)};
    REQUIRE(renderer.render(truth, 1.0, frame) == sim::RenderResult::rendered);
    perception.process(frame, features);
    if (selector.select(estimate, covariance, features, store, lighthouse, views, candidates) !=
        algos::LoopCandidateOutcome::found)
      continue;
    const std::size_t slot = candidates[0].slot;
    const algos::LoopClosureResult result = verifier.verify(store.features(slot), features);
    if (!result.accepted()) continue;
    ++accepted;
    // The stored view of the same direction (k) or a neighbour (k + 1: 0.21 rad is closer to k).
    right_keyframe +=
        slot == static_cast<std::size_t>(k) || slot == static_cast<std::size_t>((k + 1) % views);
    const Pose2 expected = lighthouse[slot].between(truth);
    const double error_m =
        std::hypot(result.relative.x - expected.x, result.relative.y - expected.y);
    const double error_deg = std::abs(wrap_angle(result.relative.yaw - expected.yaw)) * 180.0 / kPi;
    std::printf(
        "lighthouse view %2d: score %3zu, candidate %zu (%zu matches), %zu inliers, error %.3f m "
        "%.2f deg, sigma %.3f m %.2f deg\n",
        k, features.view_score(), slot, candidates[0].matches, result.inliers, error_m, error_deg,
        std::sqrt(result.covariance[0][0] + result.covariance[1][1]),
        std::sqrt(result.covariance[2][2]) * 180.0 / kPi);
    precise += error_m < 0.05 && error_deg < 2.0;
    // The reported covariance covers the error (translation and heading, 3 sigma each).
    within_3_sigma +=
        error_m < 3.0 * std::sqrt(result.covariance[0][0] + result.covariance[1][1]) &&
        error_deg * kPi / 180.0 < 3.0 * std::sqrt(result.covariance[2][2]);
  }
  std::printf("lighthouse: %d of %d returning views closed the loop, %d within 5 cm / 2 deg\n",
              accepted, views, precise);
  CHECK(accepted >= 6);
  CHECK(right_keyframe == accepted);
  CHECK(precise >= accepted - 1);
  CHECK(within_3_sigma == accepted);
}
