// The ORB-style extractor on images whose answer is known by construction: the corners of a
// bright square (where they are and which way they point), the per-level quota (worked out by
// hand from ORB's geometric split), invariance under an exact 90 degree image rotation, and
// bit-identical output of two independent extractors.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <vector>

#include "algos/perception/feature_extractor.hpp"
#include "platform/sim/sim_backend.hpp"
#include "platform/sim/stereo_renderer.hpp"
#include "tests/test_stereo_support.hpp"

using namespace sae;

namespace {

constexpr int kWidth = 320, kHeight = 240;  // the default camera's size (test::default_camera)

std::vector<std::uint8_t> rich_wall(double distance_m, double yaw_rad) {
  const hal::StereoCameraInfo camera = test::default_camera();
  sim::StereoRenderer renderer;
  REQUIRE(test::init_rich_room(renderer, camera, 31));
  hal::StereoFrame frame;
  frame.allocate(camera.intrinsics);
  REQUIRE(renderer.render({10.0 - distance_m, 5.0, yaw_rad}, 1.0, frame) ==
          sim::RenderResult::rendered);
  return frame.left;
}

double angle_difference_deg(double a, double b) {
  double d = std::fmod(a - b, 360.0);
  if (d > 180.0) d -= 360.0;
  if (d < -180.0) d += 360.0;
  return std::abs(d);
}

}  // namespace

TEST_CASE("the corners of a bright square are found at the corners, pointing inwards") {
  // Background 40, square 200 over columns 100..159 and rows 80..139. FAST-9 fires only where
  // 9 contiguous circle pixels differ: at the corners, never along the straight edges (at most 7
  // of 16 circle pixels cross an edge).
  std::vector<std::uint8_t> image(kWidth * kHeight, 40);
  for (int v = 80; v < 140; ++v)
    for (int u = 100; u < 160; ++u) image[v * kWidth + u] = 200;
  algos::FeatureExtractor extractor;
  REQUIRE(extractor.configure({}, kWidth, kHeight));
  algos::KeyframeFeatures features;
  features.reserve(500);
  REQUIRE(extractor.extract(image.data(), kWidth, kHeight, features) > 0);
  REQUIRE(features.check == algos::FrameCheck::ok);
  // Corner positions (pixel-edge coordinates) and the direction of the bright quarter there:
  // the intensity centroid of the patch lies along the diagonal into the square (image y down).
  const double corner_u[4] = {99.5, 159.5, 99.5, 159.5};
  const double corner_v[4] = {79.5, 79.5, 139.5, 139.5};
  const double inward_deg[4] = {45.0, 135.0, 315.0, 225.0};
  int found_at_level0[4] = {};
  for (std::size_t i = 0; i < features.size(); ++i) {
    const algos::Keypoint& k = features.keypoint(i);
    int nearest = 0;
    double best = 1e9;
    for (int c = 0; c < 4; ++c) {
      const double d = std::hypot(k.u_px - corner_u[c], k.v_px - corner_v[c]);
      if (d < best) best = d, nearest = c;
    }
    INFO("feature " << i << " at (" << k.u_px << ", " << k.v_px << ") octave " << k.octave
                    << " angle " << k.angle_deg);
    // FAST fires within its 3 px radius of the corner, 3 px x 1.2^octave at coarser levels.
    CHECK(best < 3.0 * std::pow(1.2, k.octave) + 1.5);
    CHECK(angle_difference_deg(k.angle_deg, inward_deg[nearest]) < 20.0);
    CHECK(k.response > 0.0f);  // Harris: a corner, not an edge
    if (k.octave == 0) ++found_at_level0[nearest];
  }
  for (int c = 0; c < 4; ++c) CHECK(found_at_level0[c] >= 1);
  CHECK(features.size() <= 4u * 4u * 3u);  // a few per corner and level, nothing elsewhere
}

TEST_CASE("a rich wall fills ORB's per-level quota: 161, 134, 112 and 93 of 500") {
  // factor = 1 / 1.2; level 0 gets 500 (1 - factor) / (1 - factor^4) = 160.95 -> 161, then x
  // factor: 134.1 -> 134, 111.8 -> 112, and the coarsest the remainder 500 - 407 = 93.
  const std::vector<std::uint8_t> image = rich_wall(1.5, 0.0);
  algos::FeatureExtractor extractor;
  REQUIRE(extractor.configure({}, kWidth, kHeight));
  algos::KeyframeFeatures features;
  features.reserve(500);
  REQUIRE(extractor.extract(image.data(), kWidth, kHeight, features) == 500);
  int per_level[4] = {};
  for (std::size_t i = 0; i < features.size(); ++i) {
    const algos::Keypoint& k = features.keypoint(i);
    REQUIRE(k.octave >= 0);
    REQUIRE(k.octave < 4);
    ++per_level[k.octave];
    // Inside the border (19 px at every level, in level-0 pixels 19 x 1.2^octave).
    const double border = 19.0 * std::pow(1.2, k.octave) - 1.0;
    CHECK(k.u_px >= border);
    CHECK(k.u_px <= kWidth - 1 - border);
    CHECK(k.v_px >= border);
    CHECK(k.v_px <= kHeight - 1 - border);
    CHECK(k.angle_deg >= 0.0f);
    CHECK(k.angle_deg < 360.0f);
    if (i > 0 && features.keypoint(i - 1).octave == k.octave)
      CHECK(features.keypoint(i - 1).response >= k.response);  // best first within a level
  }
  CHECK(per_level[0] == 161);
  CHECK(per_level[1] == 134);
  CHECK(per_level[2] == 112);
  CHECK(per_level[3] == 93);

  // A smaller store takes the first (level 0, strongest) features of the same extraction.
  algos::KeyframeFeatures few;
  few.reserve(7);
  CHECK(extractor.extract(image.data(), kWidth, kHeight, few) == 7);
  for (std::size_t i = 0; i < few.size(); ++i) {
    CHECK(few.keypoint(i).u_px == features.keypoint(i).u_px);
    CHECK(algos::hamming_distance(few.descriptor(i), features.descriptor(i)) == 0);
  }
}

TEST_CASE("an exact 90 degree rotation of the image rotates the features, not the descriptors") {
  // Rotating clockwise maps pixel (u, v) to (H - 1 - v, u) and a direction at angle a to a + 90
  // degrees. FAST's circle, the Sobel/Harris window, the circular moment patch and the box
  // filter are all symmetric under it, so the same corners must come back with the same
  // steered descriptors.
  const std::vector<std::uint8_t> image = rich_wall(2.0, 0.2);
  std::vector<std::uint8_t> rotated(image.size());
  for (int v = 0; v < kHeight; ++v)
    for (int u = 0; u < kWidth; ++u)
      rotated[static_cast<std::size_t>(u) * kHeight + (kHeight - 1 - v)] = image[v * kWidth + u];
  algos::FeatureExtractorOptions options;
  options.pyramid_levels = 1;  // level sizes of the two shapes round differently
  // More than there are corners: no cut-off by score, whose ties are broken in raster order
  // (which the rotation changes).
  options.max_features = 5000;
  algos::FeatureExtractor upright, turned;
  REQUIRE(upright.configure(options, kWidth, kHeight));
  REQUIRE(turned.configure(options, kHeight, kWidth));
  algos::KeyframeFeatures a, b;
  a.reserve(5000);
  b.reserve(5000);
  REQUIRE(upright.extract(image.data(), kWidth, kHeight, a) >= 500);
  REQUIRE(turned.extract(rotated.data(), kHeight, kWidth, b) < 5000);
  std::size_t paired = 0, close_descriptors = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const float u = static_cast<float>(kHeight - 1) - a.keypoint(i).v_px;
    const float v = a.keypoint(i).u_px;
    for (std::size_t j = 0; j < b.size(); ++j) {
      if (b.keypoint(j).u_px != u || b.keypoint(j).v_px != v) continue;
      ++paired;
      CHECK(b.keypoint(j).response == Approx(a.keypoint(i).response).epsilon(1e-5));
      CHECK(angle_difference_deg(b.keypoint(j).angle_deg, a.keypoint(i).angle_deg + 90.0) < 0.01);
      close_descriptors += algos::hamming_distance(a.descriptor(i), b.descriptor(j)) <= 8;
    }
  }
  INFO(paired << " of " << a.size() << " / " << b.size() << " paired, " << close_descriptors
              << " with <= 8 differing bits");
  // Only equal neighbours in the non-maximum suppression (the first in raster order wins) and
  // rotated samples exactly half-way between pixels may differ.
  CHECK(paired >= 0.97 * a.size());
  CHECK(paired >= 0.97 * b.size());
  CHECK(close_descriptors >= 0.95 * paired);
}

TEST_CASE("two extractors give bit-identical features for the same image") {
  const std::vector<std::uint8_t> image = rich_wall(2.5, -0.3);
  algos::FeatureExtractor first, second;
  REQUIRE(first.configure({}, kWidth, kHeight));
  REQUIRE(second.configure({}, kWidth, kHeight));
  algos::KeyframeFeatures a, b, c;
  a.reserve(500);
  b.reserve(500);
  c.reserve(500);
  first.extract(image.data(), kWidth, kHeight, a);
  second.extract(image.data(), kWidth, kHeight, b);
  first.extract(image.data(), kWidth, kHeight, c);  // again, after other work on the buffers
  REQUIRE(a.size() >= 400u);
  REQUIRE(a.size() == b.size());
  REQUIRE(a.size() == c.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (const algos::KeyframeFeatures* other : {&b, &c}) {
      CHECK(other->keypoint(i).u_px == a.keypoint(i).u_px);
      CHECK(other->keypoint(i).v_px == a.keypoint(i).v_px);
      CHECK(other->keypoint(i).response == a.keypoint(i).response);
      CHECK(other->keypoint(i).angle_deg == a.keypoint(i).angle_deg);
      CHECK(other->keypoint(i).octave == a.keypoint(i).octave);
      CHECK(algos::hamming_distance(other->descriptor(i), a.descriptor(i)) == 0);
    }
  }
  // Descriptors carry information: distinct features differ in about half their bits.
  double mean_distance = 0.0;
  for (std::size_t i = 1; i < a.size(); ++i)
    mean_distance += algos::hamming_distance(a.descriptor(i - 1), a.descriptor(i));
  mean_distance /= static_cast<double>(a.size() - 1);
  CHECK(mean_distance > 80.0);
  CHECK(mean_distance < 176.0);
}

TEST_CASE("extractor sizes: unconfigured, wrong size, tiny images and memory budget") {
  algos::FeatureExtractor extractor;
  algos::KeyframeFeatures features;
  features.reserve(10);
  std::vector<std::uint8_t> image(kWidth * kHeight, 0);
  for (std::size_t i = 0; i < image.size(); ++i) image[i] = static_cast<std::uint8_t>(i * 37 % 251);
  CHECK(extractor.extract(image.data(), kWidth, kHeight, features) == 0);
  CHECK(features.check == algos::FrameCheck::not_configured);
  CHECK_FALSE(extractor.configure({}, 0, 240));
  REQUIRE(extractor.configure({}, kWidth, kHeight));
  CHECK(extractor.extract(image.data(), kWidth - 1, kHeight, features) == 0);
  CHECK(features.check == algos::FrameCheck::size_mismatch);
  // Smaller than the border: a defined empty outcome, no out-of-bounds reads.
  REQUIRE(extractor.configure({}, 30, 20));
  CHECK(extractor.extract(image.data(), 30, 20, features) == 0);
  CHECK(features.check == algos::FrameCheck::ok);
  // The budget covers at least the pyramid (1 + 1/1.44 + 1/2.07 + 1/2.99 of the pixels), the
  // per-level work images and one candidate slot per 2 x 2 pixels.
  const std::size_t pixels = kWidth * kHeight;
  const std::size_t budget = algos::FeatureExtractor::bytes_required({}, kWidth, kHeight);
  CHECK(budget >= pixels * 2 + pixels * 4 + pixels / 4 * 8);
  CHECK(budget < pixels * 12);
}

TEST_CASE("extreme options stay inside the image and the quota") {
  // The smallest and largest patch, border and scale the options allow, on a rich view (the
  // sanitizer build checks every read stays in the buffers).
  const std::vector<std::uint8_t> image = rich_wall(1.2, 0.1);
  algos::FeatureExtractorOptions small_patch, large_patch, many_levels, coarse;
  small_patch.patch_size_px = 3;
  small_patch.edge_threshold_px = 3;
  large_patch.patch_size_px = 63;
  large_patch.edge_threshold_px = 63;
  many_levels.pyramid_levels = 16;
  many_levels.scale_factor = 1.01;
  coarse.pyramid_levels = 16;
  coarse.scale_factor = 4.0;  // levels below 1 px are clamped to 1 px and yield nothing
  for (const algos::FeatureExtractorOptions& options :
       {small_patch, large_patch, many_levels, coarse}) {
    algos::FeatureExtractor extractor;
    REQUIRE(extractor.configure(options, kWidth, kHeight));
    algos::KeyframeFeatures features;
    features.reserve(500);
    const std::size_t n = extractor.extract(image.data(), kWidth, kHeight, features);
    INFO("patch " << options.patch_size_px << ", levels " << options.pyramid_levels << " x "
                  << options.scale_factor << ": " << n << " features");
    CHECK(n <= 500u);
    CHECK(n >= 50u);
    for (std::size_t i = 0; i < features.size(); ++i) {
      CHECK(features.keypoint(i).u_px >= 0.0f);
      CHECK(features.keypoint(i).u_px <= kWidth - 1.0f);
      CHECK(features.keypoint(i).v_px >= 0.0f);
      CHECK(features.keypoint(i).v_px <= kHeight - 1.0f);
      CHECK(features.keypoint(i).octave < options.pyramid_levels);
    }
  }
}
