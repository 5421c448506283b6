// The keyframe path of perception stays off the heap: after configure() and one warm-up call,
// FeatureExtractor::extract() and KeyframePerception::process() allocate nothing, on rendered
// home views, on rich walls that fill every level's quota, on bad frames and into a store too
// small for the features. Counts global operator new through sae_counting_new.
#include <catch2/catch.hpp>
#include <cmath>
#include <memory>
#include <vector>

#include "algos/perception/keyframe_perception.hpp"
#include "engine/allocation_counter.hpp"
#include "platform/sim/sim_backend.hpp"
#include "platform/sim/stereo_renderer.hpp"
#include "tests/alloc/counter_check.hpp"
#include "tests/test_stereo_support.hpp"

using namespace sae;

namespace {

// Rendered before counting starts: views of a generated home and of a rich-walled room.
std::vector<hal::StereoFrame> rendered_frames(const hal::StereoCameraInfo& camera) {
  std::vector<hal::StereoFrame> frames;
  const sim::World home = test::generated_home(2);
  sim::StereoRenderer renderer;
  REQUIRE(renderer.init(home, camera, {}, 3));
  const double yaws[] = {0.0, 1.6, 3.1, -1.6};
  for (const double yaw : yaws) {
    frames.emplace_back();
    frames.back().allocate(camera.intrinsics);
    REQUIRE(renderer.render({home.start.x, home.start.y, yaw}, 1.0, frames.back()) ==
            sim::RenderResult::rendered);
  }
  sim::StereoRenderer room;
  REQUIRE(test::init_rich_room(room, camera, 4));
  for (const double distance : {1.0, 2.5}) {
    frames.emplace_back();
    frames.back().allocate(camera.intrinsics);
    REQUIRE(room.render({10.0 - distance, 5.0, 0.1}, 1.0, frames.back()) ==
            sim::RenderResult::rendered);
  }
  return frames;
}

}  // namespace

TEST_CASE("feature extraction and keyframe perception allocate nothing after the warm-up") {
  const hal::StereoCameraInfo camera = test::default_camera();
  const std::vector<hal::StereoFrame> frames = rendered_frames(camera);
  hal::StereoFrame flat = frames[0];
  std::fill(flat.left.begin(), flat.left.end(), 128);
  hal::StereoFrame wrong_size;
  hal::CameraIntrinsics small_intrinsics = camera.intrinsics;
  small_intrinsics.width_px = 160;
  wrong_size.allocate(small_intrinsics);

  // Default options and a deeper pyramid with a larger patch: both must stay off the heap.
  algos::KeyframePerceptionOptions deep;
  deep.features.pyramid_levels = 8;
  deep.features.scale_factor = 1.1;
  deep.features.patch_size_px = 31;
  deep.features.edge_threshold_px = 31;
  for (const algos::KeyframePerceptionOptions& options :
       {algos::KeyframePerceptionOptions{}, deep}) {
    algos::KeyframePerception perception;
    REQUIRE(perception.configure(options, camera));
    algos::FeatureExtractor extractor;
    REQUIRE(extractor.configure(options.features, 320, 240));
    algos::KeyframeFeatures features, tiny;
    features.reserve(500);
    tiny.reserve(7);  // full before the extractor is done: the early stop path
    perception.process(frames[0], features);
    extractor.extract(frames[0].left.data(), 320, 240, features);

    std::size_t total_features = 0, saturated = 0;
    const std::uint64_t before = test::allocations_so_far();
    for (int round = 0; round < 3; ++round) {
      for (const hal::StereoFrame& frame : frames) {
        total_features += extractor.extract(frame.left.data(), 320, 240, features);
        total_features += perception.process(frame, features);
        saturated += features.size() == 500;
        total_features += perception.process(frame, tiny);
      }
      perception.process(flat, features);
      perception.process(wrong_size, features);
      extractor.extract(frames[1].left.data(), 160, 240, features);
      extractor.extract(nullptr, 320, 240, features);
    }
    const std::uint64_t allocations = test::allocations_so_far() - before;
    INFO("pyramid_levels " << options.features.pyramid_levels);
    CHECK(allocations == 0u);
    CHECK(saturated >= 3u);  // the rich wall saturates max_features
    CHECK(total_features > 3u * frames.size() * 100u);
  }
}

TEST_CASE("bytes_required is the heap the extractor takes in configure()") {
  algos::FeatureExtractorOptions deep;
  deep.pyramid_levels = 8;
  deep.scale_factor = 1.1;
  for (const algos::FeatureExtractorOptions& options : {algos::FeatureExtractorOptions{}, deep}) {
    const std::size_t budget = algos::FeatureExtractor::bytes_required(options, 320, 240);
    // The option check builds its report strings on the heap (freed again): measured alone and
    // taken off, since configure() runs it first.
    const engine::AllocationCounts start = engine::allocation_counts();
    const bool valid = static_cast<bool>(options.validate());
    const std::uint64_t validation_bytes = engine::allocation_counts().bytes - start.bytes;
    algos::FeatureExtractor extractor;
    const engine::AllocationCounts before = engine::allocation_counts();
    const bool configured = static_cast<bool>(extractor.configure(options, 320, 240));
    const std::uint64_t bytes = engine::allocation_counts().bytes - before.bytes - validation_bytes;
    REQUIRE(valid);
    REQUIRE(configured);
    INFO("levels " << options.pyramid_levels << ": budget " << budget << ", taken " << bytes
                   << " (+ " << validation_bytes << " for the option check)");
    CHECK(bytes <= budget);
    CHECK(bytes >= budget * 95 / 100);
  }
}
