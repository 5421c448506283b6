// ORB view score, stereo 3D points against the renderer's ground truth, the feature store.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "algos/perception/feature_store.hpp"
#include "algos/perception/keyframe_perception.hpp"
#include "platform/sim/sim_backend.hpp"
#include "platform/sim/stereo_renderer.hpp"
#include "tests/test_stereo_support.hpp"

using namespace sae;

TEST_CASE("stereo points of a frontal rich wall lie on the wall") {
  const hal::StereoCameraInfo camera = test::default_camera();
  sim::StereoRenderer renderer;
  REQUIRE(test::init_rich_room(renderer, camera, 8));
  algos::KeyframePerception perception;
  REQUIRE(perception.configure({}, camera));
  algos::KeyframeFeatures features;
  features.reserve(500);
  hal::StereoFrame frame;
  frame.allocate(camera.intrinsics);
  for (const double z : {1.0, 2.0, 3.0}) {
    REQUIRE(renderer.render({10.0 - z, 5.0, 0.0}, 1.0, frame) == sim::RenderResult::rendered);
    const std::size_t score = perception.process(frame, features);
    CHECK(features.check == algos::FrameCheck::ok);
    CHECK(score == features.size());
    CHECK(score <= 500);
    CHECK(score >= 400);
    std::vector<double> depth_errors, lateral_errors, height_errors;
    for (std::size_t i = 0; i < features.size(); ++i) {
      const algos::CameraPoint& p = features.point(i);
      if (!p.valid) continue;
      const double u = std::lround(features.keypoint(i).u_px);
      const double v = std::lround(features.keypoint(i).v_px);
      // Truth: the pixel's ray meets the plane x = z (camera frame).
      depth_errors.push_back(std::abs(p.x_m - z));
      lateral_errors.push_back(std::abs(p.y_m - (-(u - 159.5) * z / camera.intrinsics.fx_px)));
      height_errors.push_back(std::abs(p.z_m - (-(v - 119.5) * z / camera.intrinsics.fy_px)));
    }
    INFO("z = " << z << " m: " << depth_errors.size() << " points of " << score);
    CHECK(depth_errors.size() >= 0.8 * score);
    std::sort(depth_errors.begin(), depth_errors.end());
    std::sort(lateral_errors.begin(), lateral_errors.end());
    std::sort(height_errors.begin(), height_errors.end());
    const std::size_t half = depth_errors.size() / 2, p90 = depth_errors.size() * 9 / 10;
    // Disparity error of ~0.1 px: depth error ~ z^2 / (fx B) * 0.1.
    const double expected = z * z / (camera.intrinsics.fx_px * camera.baseline_m) * 0.1;
    INFO("median depth error " << depth_errors[half] << " m, p90 " << depth_errors[p90]);
    CHECK(depth_errors[half] < std::max(0.01, 1.5 * expected));
    CHECK(depth_errors[p90] < std::max(0.03, 5.0 * expected));
    CHECK(lateral_errors[half] < 0.01 * z);
    CHECK(height_errors[half] < 0.01 * z);
  }
}

TEST_CASE("the number of features is bounded and extraction is deterministic") {
  const hal::StereoCameraInfo camera = test::default_camera();
  const sim::World home = test::generated_home(3);
  sim::StereoRenderer renderer;
  REQUIRE(renderer.init(home, camera, {}, 9));
  hal::StereoFrame frame;
  frame.allocate(camera.intrinsics);
  REQUIRE(renderer.render(home.start, 1.0, frame) == sim::RenderResult::rendered);
  algos::KeyframePerceptionOptions options;
  options.features.max_features = 100;
  algos::KeyframePerception perception;
  REQUIRE(perception.configure(options, camera));
  algos::KeyframeFeatures a, b, small;
  a.reserve(100);
  b.reserve(100);
  small.reserve(40);  // smaller than max_features: the store capacity wins
  CHECK(perception.process(frame, a) <= 100);
  perception.process(frame, b);
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    CHECK(a.keypoint(i).u_px == b.keypoint(i).u_px);
    CHECK(algos::hamming_distance(a.descriptor(i), b.descriptor(i)) == 0);
    CHECK(a.point(i).x_m == b.point(i).x_m);
  }
  CHECK(perception.process(frame, small) == 40);
  CHECK(algos::KeyframeFeatures::bytes_required(500) >= 500 * 32);
}

TEST_CASE("hamming distance counts differing bits") {
  algos::Descriptor a, b;
  CHECK(algos::hamming_distance(a, b) == 0);
  b.bytes[0] = 0xFF;
  b.bytes[31] = 0x01;
  CHECK(algos::hamming_distance(a, b) == 9);
  for (auto& byte : a.bytes) byte = 0xFF;
  CHECK(algos::hamming_distance(a, b) == 256 - 9);
}

TEST_CASE("feature store: fixed capacity, full and oversized are defined outcomes") {
  algos::FeatureStore store;
  CHECK_FALSE(store.reserve({0, 500}));
  REQUIRE(store.reserve({2, 10}));
  // A stored feature is its descriptor and point (32 + 20 bytes); the keypoint (20 bytes) is not
  // stored.
  CHECK(algos::KeyframeFeatures::bytes_required(10) == 10 * (20 + 32 + 20));
  CHECK(algos::KeyframeFeatures::bytes_required(10, algos::Keypoints::dropped) == 10 * (32 + 20));
  CHECK(algos::FeatureStore::bytes_required({2, 10}) >=
        2 * algos::KeyframeFeatures::bytes_required(10, algos::Keypoints::dropped));
  CHECK(algos::FeatureStore::bytes_required({2, 10}) <
        2 * algos::KeyframeFeatures::bytes_required(10));
  algos::KeyframeFeatures f;
  f.reserve(20);
  algos::Keypoint k;
  algos::Descriptor d;
  for (int i = 0; i < 5; ++i) {
    k.u_px = static_cast<float>(i);
    d.bytes[0] = static_cast<std::uint8_t>(i);
    REQUIRE(f.add(k, d));
  }
  f.point(3).valid = true;
  f.point(3).x_m = 2.5f;
  CHECK(store.add(7, f) == algos::StoreResult::stored);
  CHECK(store.features(0).size() == 5);
  CHECK(store.features(0).point(3).x_m == 2.5f);
  CHECK(store.features(0).valid_points() == 1);
  CHECK(algos::hamming_distance(store.features(0).descriptor(4), d) == 0);
  CHECK_FALSE(store.features(0).has_keypoints());
  CHECK(store.keyframe_id(0) == 7);
  // Storage that keeps keypoints cannot be filled from a stored keyframe (it has none to give).
  algos::KeyframeFeatures with_keypoints;
  with_keypoints.reserve(10);
  CHECK_FALSE(with_keypoints.copy_from(store.features(0)));
  CHECK(with_keypoints.size() == 0);
  for (int i = 5; i < 15; ++i) REQUIRE(f.add(k, d));
  CHECK(store.add(8, f) == algos::StoreResult::too_many_features);  // 15 > 10 per slot
  f.clear();
  CHECK(store.add(8, f) == algos::StoreResult::stored);
  CHECK(store.full());
  CHECK(store.add(9, f) == algos::StoreResult::full);
  CHECK(store.size() == 2);
  CHECK(store.find(8) == 1);
  // A full KeyframeFeatures refuses more.
  algos::KeyframeFeatures tiny;
  tiny.reserve(1);
  CHECK(tiny.add(k, d));
  CHECK_FALSE(tiny.add(k, d));
}

TEST_CASE("perception options are validated with the field named") {
  algos::FeatureExtractorOptions features;
  CHECK(features.validate());
  features.max_features = 0;
  CHECK(features.validate().message().find("max_features") != std::string::npos);
  features = {};
  features.edge_threshold_px = 5;  // below patch_size_px
  CHECK_FALSE(features.validate());
  algos::StereoMatcherOptions stereo;
  CHECK(stereo.validate());
  stereo.max_disparity_px = stereo.min_disparity_px;
  CHECK(stereo.validate().message().find("max_disparity_px") != std::string::npos);
  stereo = {};
  stereo.max_depth_m = std::nan("");
  CHECK_FALSE(stereo.validate());
  algos::KeyframePerception perception;
  hal::StereoCameraInfo camera = test::default_camera();
  camera.baseline_m = 0.0;
  CHECK_FALSE(perception.configure({}, camera));
}
