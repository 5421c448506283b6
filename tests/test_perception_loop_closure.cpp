// Loop-closure verification and candidate selection on rendered views, against the renderer's
// ground-truth camera poses.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>

#include "algos/perception/feature_store.hpp"
#include "algos/perception/keyframe_perception.hpp"
#include "algos/perception/loop_closure.hpp"
#include "platform/sim/sim_backend.hpp"
#include "platform/sim/stereo_renderer.hpp"
#include "tests/test_stereo_support.hpp"

using namespace sae;

namespace {

// Renders views of one world whose walls all have the texture `textures` (repeating every
// `texture_period_x_m` along x; 0: never), turns them into keyframe features, and has a verifier
// for loop closures between them (500 features a view).
struct Viewer {
  hal::StereoCameraInfo camera = test::default_camera();
  sim::StereoRenderer renderer;
  algos::KeyframePerception perception;
  hal::StereoFrame frame;
  algos::LoopClosureVerifier verifier;

  Viewer(const sim::World& world, sim::TextureAssignment textures, std::uint64_t seed,
         double texture_period_x_m = 0.0) {
    sim::StereoRendererOptions options;
    options.texture_assignment = textures;
    options.texture_period_x_m = texture_period_x_m;
    REQUIRE(renderer.init(world, camera, options, seed));
    REQUIRE(perception.configure({}, camera));
    frame.allocate(camera.intrinsics);
    REQUIRE(verifier.configure({}, 500));
  }
  void view(const Pose2& pose, algos::KeyframeFeatures& out) {
    REQUIRE(renderer.render(pose, 1.0, frame) == sim::RenderResult::rendered);
    perception.process(frame, out);
  }
};

algos::KeyframeFeatures reserved() {
  algos::KeyframeFeatures f;
  f.reserve(500);
  return f;
}

double degrees(double rad) { return rad * 180.0 / kPi; }

}  // namespace

TEST_CASE("two views of a rich wall 0.3 m / 10 degrees apart give the true relative pose") {
  Viewer viewer(sim::make_rectangle_room(10.0, 10.0, 0.05, 0.1), sim::TextureAssignment::all_rich,
                21);
  algos::LoopClosureVerifier& verifier = viewer.verifier;
  algos::KeyframeFeatures a = reserved(), b = reserved();
  const double ten = 10.0 * kPi / 180.0;
  // Pairs: (A, offset of B in A's frame), B about 0.3 m and 10 degrees from A, wall 2-3 m ahead.
  const Pose2 pairs[][2] = {{{7.5, 5.0, 0.0}, {-0.2, 0.22, ten}},
                            {{7.0, 4.0, 0.2}, {0.25, -0.17, -ten}},
                            {{5.0, 7.2, 1.5}, {-0.3, 0.0, ten}},
                            {{3.0, 3.0, -2.4}, {0.1, 0.28, -ten}}};
  for (const auto& pair : pairs) {
    const Pose2 pose_a = pair[0], pose_b = pair[0].compose(pair[1]);
    viewer.view(pose_a, a);
    viewer.view(pose_b, b);
    const algos::LoopClosureResult result = verifier.verify(a, b);
    const Pose2 truth = pose_a.between(pose_b);
    const double error_m = std::hypot(result.relative.x - truth.x, result.relative.y - truth.y);
    const double error_deg = degrees(std::abs(wrap_angle(result.relative.yaw - truth.yaw)));
    INFO("A (" << pose_a.x << ", " << pose_a.y << ", " << pose_a.yaw
               << "): " << algos::to_string(result.outcome) << ", matches " << result.matches
               << ", inliers " << result.inliers << ", rms " << result.rms_m << " m, error "
               << error_m << " m, " << error_deg << " deg");
    REQUIRE(result.accepted());
    CHECK(result.inliers >= 25);
    CHECK(error_m < 0.05);
    CHECK(error_deg < 2.0);
    // The covariance is positive and of the order of the error.
    CHECK(result.covariance[0][0] > 0.0);
    CHECK(result.covariance[2][2] > 0.0);
    CHECK(std::sqrt(result.covariance[0][0]) < 0.05);
    CHECK(std::abs(result.covariance[0][1] - result.covariance[1][0]) < 1e-12);
    // Same pair, same answer (the RANSAC generator is reseeded per call).
    const algos::LoopClosureResult again = verifier.verify(a, b);
    CHECK(again.relative.x == result.relative.x);
    CHECK(again.relative.yaw == result.relative.yaw);
    CHECK(again.inliers == result.inliers);
  }
}

TEST_CASE("views of the same corridor in opposite directions are rejected") {
  // 12 m x 1.2 m corridor, every wall rich (the hardest case for a false match). At the same
  // place facing +x and -x the camera sees disjoint parts of the side walls and the two ends.
  Viewer viewer(sim::make_rectangle_room(12.0, 1.2, 0.05, 0.1), sim::TextureAssignment::all_rich,
                22);
  algos::LoopClosureVerifier& verifier = viewer.verifier;
  algos::KeyframeFeatures forward = reserved(), backward = reserved(), again = reserved();
  for (const double x : {3.0, 6.0, 9.0}) {
    viewer.view({x, 0.6, 0.0}, forward);
    viewer.view({x, 0.6, kPi}, backward);
    viewer.view({x - 0.3, 0.65, 0.1}, again);  // control: the same direction is accepted
    const algos::LoopClosureResult opposite = verifier.verify(forward, backward);
    const algos::LoopClosureResult same = verifier.verify(forward, again);
    INFO("x " << x << ": opposite " << algos::to_string(opposite.outcome) << " ("
              << opposite.matches << " matches, " << opposite.inliers << " inliers); same "
              << algos::to_string(same.outcome) << " (" << same.inliers << " inliers)");
    CHECK(forward.view_score() >= 300);
    CHECK(backward.view_score() >= 300);
    CHECK_FALSE(opposite.accepted());
    CHECK(same.accepted());
  }
}

TEST_CASE("bare walls give no loop closure") {
  Viewer viewer(sim::make_rectangle_room(10.0, 10.0, 0.05, 0.1), sim::TextureAssignment::all_bare,
                23);
  algos::LoopClosureVerifier& verifier = viewer.verifier;
  algos::KeyframeFeatures a = reserved(), b = reserved();
  const Pose2 pose_a{7.5, 5.0, 0.0};
  viewer.view(pose_a, a);
  viewer.view(pose_a.compose({-0.2, 0.22, 10.0 * kPi / 180.0}), b);
  const algos::LoopClosureResult result = verifier.verify(a, b);
  INFO("view scores " << a.view_score() << ", " << b.view_score());
  CHECK(a.view_score() < 10);
  CHECK_FALSE(result.accepted());
  CHECK(result.outcome == algos::LoopClosureOutcome::too_few_points);
}

TEST_CASE("a repeated texture fools appearance; the Mahalanobis gate stops the false match") {
  // A 20 m x 4 m room whose textures repeat every 10 m along x: facing the y = 4 m wall from
  // x = 3 and from x = 13 the camera sees the same picture.
  Viewer viewer(sim::make_rectangle_room(20.0, 4.0, 0.05, 0.1), sim::TextureAssignment::all_rich,
                24, 10.0);
  algos::LoopClosureVerifier& verifier = viewer.verifier;
  const Pose2 here{13.0, 1.5, kPi / 2}, elsewhere{3.0, 1.5, kPi / 2};
  const Pose2 nearby = here.compose({0.2, -0.1, 0.12});
  algos::KeyframeFeatures current = reserved(), twin = reserved(), neighbour = reserved();
  viewer.view(here, current);
  viewer.view(elsewhere, twin);
  viewer.view(nearby, neighbour);

  // Appearance + geometry alone accept the twin 10 m away, with a relative pose near identity.
  const algos::LoopClosureResult fooled = verifier.verify(current, twin);
  INFO("twin: " << algos::to_string(fooled.outcome) << ", " << fooled.inliers << " inliers");
  REQUIRE(fooled.accepted());
  CHECK(std::hypot(fooled.relative.x, fooled.relative.y) < 0.1);
  CHECK(here.between(elsewhere).y > 9.0);  // the truth is 10 m to the side (+y of the camera)

  // Store both; the current pose estimate is near the truth with 0.3 m / 0.1 rad uncertainty.
  algos::FeatureStore store;
  REQUIRE(store.reserve({4, 500}));
  REQUIRE(store.add(10, twin) == algos::StoreResult::stored);
  REQUIRE(store.add(11, neighbour) == algos::StoreResult::stored);
  const Pose2 slot_poses[2] = {elsewhere, nearby};
  const double covariance[3][3] = {{0.09, 0.0, 0.0}, {0.0, 0.09, 0.0}, {0.0, 0.0, 0.01}};
  algos::LoopCandidateSelector selector;
  REQUIRE(selector.configure({}, {}, 500));
  FixedVector<algos::LoopCandidate> candidates(4);
  CHECK(selector.mahalanobis2(here, covariance, elsewhere) > 80.0);  // 10^2 / (0.09 + 1)
  const algos::LoopCandidateOutcome outcome =
      selector.select(here, covariance, current, store, slot_poses, 2, candidates);
  REQUIRE(outcome == algos::LoopCandidateOutcome::found);
  REQUIRE(candidates.size() == 1);
  CHECK(candidates[0].slot == 1);  // the true neighbour, not the twin
  CHECK(candidates[0].matches >= 30);
  const algos::LoopClosureResult closure = verifier.verify(current, store.features(1));
  REQUIRE(closure.accepted());
  const Pose2 truth = here.between(nearby);
  CHECK(std::hypot(closure.relative.x - truth.x, closure.relative.y - truth.y) < 0.05);

  // With only the twin stored nothing passes the gate.
  algos::FeatureStore twin_only;
  REQUIRE(twin_only.reserve({4, 500}));
  REQUIRE(twin_only.add(10, twin) == algos::StoreResult::stored);
  CHECK(selector.select(here, covariance, current, twin_only, slot_poses, 1, candidates) ==
        algos::LoopCandidateOutcome::none_in_gate);
  CHECK(candidates.empty());
  // A huge uncertainty (5 m) would let the twin through: the gate is only as good as the
  // covariance it is given.
  const double lost[3][3] = {{25.0, 0.0, 0.0}, {0.0, 25.0, 0.0}, {0.0, 0.0, 1.0}};
  CHECK(selector.select(here, lost, current, twin_only, slot_poses, 1, candidates) ==
        algos::LoopCandidateOutcome::found);
}

TEST_CASE("candidates inside the gate are ranked by appearance; bad covariances are refused") {
  Viewer viewer(sim::make_rectangle_room(10.0, 10.0, 0.05, 0.1), sim::TextureAssignment::all_rich,
                25);
  const Pose2 here{6.0, 5.0, 0.0};
  // Slot 0: same view 0.4 m back; slot 1: same place facing away; slot 2: same view, 0.1 m off;
  // slot 3: far away (outside the gate).
  const Pose2 slot_poses[4] = {{5.6, 5.0, 0.05}, {6.0, 5.0, kPi}, {6.1, 5.0, 0.0}, {2.0, 2.0, 0.0}};
  algos::FeatureStore store;
  REQUIRE(store.reserve({8, 500}));
  algos::KeyframeFeatures current = reserved(), f = reserved();
  viewer.view(here, current);
  for (std::uint32_t i = 0; i < 4; ++i) {
    viewer.view(slot_poses[i], f);
    REQUIRE(store.add(100 + i, f) == algos::StoreResult::stored);
  }
  CHECK(store.find(102) == 2);
  CHECK(store.find(7) == -1);
  algos::LoopCandidateSelector selector;
  REQUIRE(selector.configure({}, {}, 500));
  const double covariance[3][3] = {{0.04, 0.0, 0.0}, {0.0, 0.04, 0.0}, {0.0, 0.0, 0.01}};
  FixedVector<algos::LoopCandidate> candidates(4);
  REQUIRE(selector.select(here, covariance, current, store, slot_poses, 4, candidates) ==
          algos::LoopCandidateOutcome::found);
  REQUIRE(candidates.size() == 2);
  CHECK(candidates[0].slot == 2);  // the closer view matches more
  CHECK(candidates[1].slot == 0);
  CHECK(candidates[0].matches > candidates[1].matches);

  // The caller's capacity bounds the output too.
  FixedVector<algos::LoopCandidate> single(1);
  REQUIRE(selector.select(here, covariance, current, store, slot_poses, 4, single) ==
          algos::LoopCandidateOutcome::found);
  REQUIRE(single.size() == 1);
  CHECK(single[0].slot == 2);
  FixedVector<algos::LoopCandidate> none;
  CHECK(selector.select(here, covariance, current, store, slot_poses, 4, none) ==
        algos::LoopCandidateOutcome::none_by_appearance);

  const double nan = std::nan("");
  const double bad[3][3] = {{nan, 0.0, 0.0}, {0.0, 0.04, 0.0}, {0.0, 0.0, 0.01}};
  CHECK(selector.select(here, bad, current, store, slot_poses, 4, candidates) ==
        algos::LoopCandidateOutcome::bad_covariance);
  const double indefinite[3][3] = {{-5.0, 0.0, 0.0}, {0.0, 0.04, 0.0}, {0.0, 0.0, 0.01}};
  CHECK(selector.select(here, indefinite, current, store, slot_poses, 4, candidates) ==
        algos::LoopCandidateOutcome::bad_covariance);
  algos::LoopCandidateSelector unconfigured;
  CHECK(unconfigured.select(here, covariance, current, store, slot_poses, 4, candidates) ==
        algos::LoopCandidateOutcome::not_configured);

  // The appearance work bound: with one check allowed only the nearest gated keyframe is matched.
  algos::LoopCandidateOptions one;
  one.max_appearance_checks = 1;
  one.max_candidates = 1;
  REQUIRE(selector.configure(one, {}, 500));
  REQUIRE(selector.select(here, covariance, current, store, slot_poses, 4, candidates) ==
          algos::LoopCandidateOutcome::found);
  CHECK(candidates.size() == 1);
  CHECK(candidates[0].slot == 2);
}

TEST_CASE("loop-closure options are validated") {
  algos::LoopClosureOptions options;
  CHECK(options.validate());
  options.min_inliers = 2;
  CHECK_FALSE(options.validate());
  options = {};
  options.inlier_threshold_m = -0.1;
  CHECK(options.validate().message().find("inlier_threshold_m") != std::string::npos);
  algos::LoopCandidateOptions candidates;
  CHECK(candidates.validate());
  candidates.max_candidates = 100;  // more than max_appearance_checks
  CHECK_FALSE(candidates.validate());
  algos::LoopClosureVerifier verifier;
  CHECK_FALSE(verifier.configure({}, 0));
  algos::KeyframeFeatures a = reserved();
  CHECK(verifier.verify(a, a).outcome == algos::LoopClosureOutcome::not_configured);
  REQUIRE(verifier.configure({}, 500));
  CHECK(verifier.verify(a, a).outcome == algos::LoopClosureOutcome::too_few_points);
}

TEST_CASE("an exposure change between the two views does not stop the loop closure") {
  Viewer viewer(sim::make_rectangle_room(10.0, 10.0, 0.05, 0.1), sim::TextureAssignment::all_rich,
                26);
  algos::LoopClosureVerifier& verifier = viewer.verifier;
  algos::KeyframeFeatures a = reserved(), b = reserved();
  const Pose2 pose_a{7.5, 5.0, 0.0}, pose_b = pose_a.compose({-0.2, 0.22, 10.0 * kPi / 180.0});
  REQUIRE(viewer.renderer.render(pose_a, 1.0, viewer.frame) == sim::RenderResult::rendered);
  viewer.perception.process(viewer.frame, a);
  REQUIRE(viewer.renderer.render(pose_b, 0.6, viewer.frame) == sim::RenderResult::rendered);
  viewer.perception.process(viewer.frame, b);
  const algos::LoopClosureResult result = verifier.verify(a, b);
  REQUIRE(result.accepted());
  const Pose2 truth = pose_a.between(pose_b);
  CHECK(std::hypot(result.relative.x - truth.x, result.relative.y - truth.y) < 0.05);
  CHECK(degrees(std::abs(wrap_angle(result.relative.yaw - truth.yaw))) < 2.0);
}

TEST_CASE("staged extraction and verification give the same bits whatever the slice size") {
  // The visual pipeline spreads ORB levels, stereo batches and RANSAC over ticks; slicing must
  // not change a single bit of the result. One-shot calls are the reference.
  Viewer viewer(sim::make_rectangle_room(10.0, 10.0, 0.05, 0.1), sim::TextureAssignment::all_rich,
                21);
  algos::KeyframePerceptionOptions fine;
  fine.stereo_features_per_step = 7;  // many small stereo batches
  algos::KeyframePerception staged;
  REQUIRE(staged.configure(fine, viewer.camera));
  const Pose2 pose_a{7.5, 5.0, 0.0};
  const Pose2 pose_b = pose_a.compose({-0.2, 0.22, 10.0 * kPi / 180.0});
  algos::KeyframeFeatures a = reserved(), b = reserved(), staged_b = reserved();
  viewer.view(pose_a, a);
  viewer.view(pose_b, b);  // the frame now holds view b
  REQUIRE(staged.begin(viewer.frame, staged_b));
  int steps = 1;
  while (!staged.step(staged_b)) ++steps;
  CHECK(steps > 4);  // levels, then more than one stereo batch
  REQUIRE(staged_b.size() == b.size());
  REQUIRE(staged_b.view_score() == b.view_score());
  for (std::size_t i = 0; i < b.size(); ++i) {
    CHECK(staged_b.keypoint(i).u_px == b.keypoint(i).u_px);
    CHECK(staged_b.point(i).valid == b.point(i).valid);
    CHECK(staged_b.point(i).x_m == b.point(i).x_m);
    CHECK(staged_b.point(i).y_m == b.point(i).y_m);
  }
  algos::LoopClosureVerifier& verifier = viewer.verifier;
  const algos::LoopClosureResult once = verifier.verify(a, b);
  REQUIRE(once.accepted());
  for (std::size_t slice : {std::size_t{1}, std::size_t{13}, std::size_t{100000}}) {
    REQUIRE(verifier.begin(a, b));
    CHECK(verifier.staged_matches() == once.matches);
    std::size_t calls = 1;
    while (!verifier.ransac(slice)) ++calls;
    CHECK(calls ==
          (static_cast<std::size_t>(verifier.options().ransac_iterations) + slice - 1) / slice);
    const algos::LoopClosureResult result = verifier.finish();
    CHECK(result.outcome == once.outcome);
    CHECK(result.relative.x == once.relative.x);
    CHECK(result.relative.y == once.relative.y);
    CHECK(result.relative.yaw == once.relative.yaw);
    CHECK(result.inliers == once.inliers);
    CHECK(result.covariance[0][0] == once.covariance[0][0]);
  }
}
