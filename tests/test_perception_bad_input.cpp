// Bad frames have a defined outcome: no features, no points, and the reason.
#include <catch2/catch.hpp>
#include <cmath>

#include "algos/perception/keyframe_perception.hpp"
#include "algos/perception/loop_closure.hpp"
#include "platform/sim/sim_backend.hpp"
#include "platform/sim/stereo_renderer.hpp"
#include "tests/test_stereo_support.hpp"

using namespace sae;

namespace {

struct Fixture {
  hal::StereoCameraInfo camera = test::default_camera();
  algos::KeyframePerception perception;
  algos::KeyframeFeatures features;
  hal::StereoFrame good;
  Fixture() {
    REQUIRE(perception.configure({}, camera));
    features.reserve(500);
    sim::StereoRendererOptions options;
    options.texture_assignment = sim::TextureAssignment::all_rich;
    sim::StereoRenderer renderer;
    REQUIRE(renderer.init(sim::make_rectangle_room(6.0, 6.0, 0.05, 0.1), camera, options, 1));
    good.allocate(camera.intrinsics);
    REQUIRE(renderer.render({3.0, 3.0, 0.0}, 1.0, good) == sim::RenderResult::rendered);
  }
  std::size_t run(const hal::StereoFrame& frame) {
    const std::size_t score = perception.process(frame, features);
    CHECK(score == features.size());
    return score;
  }
};

}  // namespace

TEST_CASE("a good frame is the control: many features and points") {
  Fixture f;
  CHECK(f.run(f.good) >= 300);
  CHECK(f.features.check == algos::FrameCheck::ok);
  CHECK(f.features.valid_points() >= 200);
}

TEST_CASE("black, saturated and flat images give score 0 and no points") {
  Fixture f;
  hal::StereoFrame frame = f.good;
  std::fill(frame.left.begin(), frame.left.end(), 0);
  std::fill(frame.right.begin(), frame.right.end(), 0);
  CHECK(f.run(frame) == 0);
  CHECK(f.features.check == algos::FrameCheck::no_contrast);
  CHECK(f.features.valid_points() == 0);
  std::fill(frame.left.begin(), frame.left.end(), 255);
  std::fill(frame.right.begin(), frame.right.end(), 255);
  CHECK(f.run(frame) == 0);
  CHECK(f.features.check == algos::FrameCheck::no_contrast);
  std::fill(frame.left.begin(), frame.left.end(), 128);
  frame.left[1000] = 130;  // a speck of 2 grey levels is still flat
  CHECK(f.run(frame) == 0);
  CHECK(f.features.check == algos::FrameCheck::no_contrast);
  // Over-exposure: a good frame clipped to 255 everywhere but one pixel.
  frame = f.good;
  for (auto& p : frame.left) p = 255;
  frame.left[0] = 0;
  CHECK(f.run(frame) == 0);  // contrast passes, but there is nothing FAST can fire on
  CHECK(f.features.check == algos::FrameCheck::ok);
}

TEST_CASE("empty frames and unequal or unexpected sizes give score 0") {
  Fixture f;
  hal::StereoFrame empty;
  CHECK(f.run(empty) == 0);
  CHECK(f.features.check == algos::FrameCheck::empty_image);

  hal::StereoFrame unequal = f.good;
  unequal.right.resize(160 * 120);
  CHECK(f.run(unequal) == 0);
  CHECK(f.features.check == algos::FrameCheck::size_mismatch);

  hal::StereoFrame missing_right = f.good;
  missing_right.right.clear();
  CHECK(f.run(missing_right) == 0);
  CHECK(f.features.check == algos::FrameCheck::empty_image);

  hal::StereoFrame smaller;  // consistent, but not the configured camera
  hal::CameraIntrinsics half = f.camera.intrinsics;
  half.width_px = 160;
  half.height_px = 120;
  smaller.allocate(half);
  CHECK(f.run(smaller) == 0);
  CHECK(f.features.check == algos::FrameCheck::size_mismatch);

  hal::StereoFrame lying = f.good;  // header says 320 x 240, buffers are shorter
  lying.left.resize(100);
  lying.right.resize(100);
  CHECK(f.run(lying) == 0);
  CHECK(f.features.check == algos::FrameCheck::size_mismatch);

  algos::KeyframePerception unconfigured;
  CHECK(unconfigured.process(f.good, f.features) == 0);
  CHECK(f.features.check == algos::FrameCheck::not_configured);

  // The extractor alone: null and mis-sized images.
  algos::FeatureExtractor extractor;
  CHECK(extractor.extract(f.good.left.data(), 320, 240, f.features) == 0);
  CHECK(f.features.check == algos::FrameCheck::not_configured);
  REQUIRE(extractor.configure({}, 320, 240));
  CHECK(extractor.extract(nullptr, 320, 240, f.features) == 0);
  CHECK(f.features.check == algos::FrameCheck::empty_image);
  CHECK(extractor.extract(f.good.left.data(), 160, 240, f.features) == 0);
  CHECK(f.features.check == algos::FrameCheck::size_mismatch);
  CHECK_FALSE(extractor.configure({}, 0, 240));
}

TEST_CASE("a right image unrelated to the left gives features but (almost) no points") {
  Fixture f;
  hal::StereoFrame frame = f.good;
  std::fill(frame.right.begin(), frame.right.end(), 90);  // lens cap on the right camera
  const std::size_t score = f.run(frame);
  CHECK(score >= 300);
  CHECK(f.features.valid_points() == 0);
  // Loop closure against such a keyframe has nothing to work with.
  algos::LoopClosureVerifier verifier;
  REQUIRE(verifier.configure({}, 500));
  algos::KeyframeFeatures good;
  good.reserve(500);
  f.perception.process(f.good, good);
  CHECK(verifier.verify(good, f.features).outcome == algos::LoopClosureOutcome::too_few_points);
}
