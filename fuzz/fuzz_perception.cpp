// Fuzzes the visual front-end on arbitrary images and point sets: ORB extraction, stereo
// matching and loop-closure verification. Byte layout: options (levels, FAST threshold, feature
// count), the stereo disparity and right-image noise, a flag to overwrite 3D points with
// arbitrary values, then a 20 x 15 tile of grey levels upsampled 4x to the 80 x 60 left image
// (the right image is it shifted by the disparity, plus noise; the second keyframe the same
// tile shifted and mutated by further bytes). abort() on any violated invariant:
//  - ORB: at most max_features features, keypoints inside the image at a pyramid level, finite
//    response and angle; a flat image gives none; the staged extraction (one level per call)
//    equals the one in one go;
//  - stereo: every triangulated point is finite, in front of the camera, no farther than
//    max_depth_m, with a disparity inside the searched range;
//  - loop closure: RANSAC ends within ransac_iterations hypotheses (one per call), the staged
//    verification equals verify(), and an accepted closure has a finite pose, a finite
//    symmetric covariance with a non-negative diagonal, and at least min_inliers inliers, even
//    when the 3D points are NaN, infinite or absurd.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "algos/perception/feature_extractor.hpp"
#include "algos/perception/keyframe_features.hpp"
#include "algos/perception/loop_closure.hpp"
#include "algos/perception/stereo_matcher.hpp"
#include "fuzz/fuzz_input.hpp"

using namespace sae;
using namespace sae::algos;
using sae::fuzz::require;

namespace {

constexpr int kWidth = 80, kHeight = 60, kTileW = 20, kTileH = 15;

void make_image(const std::uint8_t* tile, int shift_px, std::vector<std::uint8_t>& out) {
  out.assign(static_cast<std::size_t>(kWidth * kHeight), 0);
  for (int v = 0; v < kHeight; ++v)
    for (int u = 0; u < kWidth; ++u) {
      const int su = std::min(kWidth - 1, std::max(0, u + shift_px));
      out[static_cast<std::size_t>(v * kWidth + u)] = tile[(v / 4) * kTileW + su / 4];
    }
}

bool same_features(const KeyframeFeatures& a, const KeyframeFeatures& b) {
  if (a.size() != b.size() || a.check != b.check) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::memcmp(a.descriptor(i).bytes, b.descriptor(i).bytes, kDescriptorBytes) != 0)
      return false;
    if (a.keypoint(i).u_px != b.keypoint(i).u_px || a.keypoint(i).v_px != b.keypoint(i).v_px)
      return false;
  }
  return true;
}

void check_features(const KeyframeFeatures& f, const FeatureExtractorOptions& o, int levels) {
  require(f.size() <= static_cast<std::size_t>(o.max_features));
  if (f.size() > 0) require(f.check == FrameCheck::ok);
  for (std::size_t i = 0; i < f.size(); ++i) {
    const Keypoint& k = f.keypoint(i);
    require(std::isfinite(k.u_px) && std::isfinite(k.v_px) && std::isfinite(k.response) &&
            std::isfinite(k.angle_deg));
    require(k.u_px >= 0.0f && k.v_px >= 0.0f && k.u_px < kWidth && k.v_px < kHeight);
    require(k.octave >= 0 && k.octave < levels);
  }
}

void check_points(const KeyframeFeatures& f, const StereoMatcherOptions& o) {
  for (std::size_t i = 0; i < f.size(); ++i) {
    const CameraPoint& p = f.point(i);
    if (!p.valid) continue;
    require(std::isfinite(p.x_m) && std::isfinite(p.y_m) && std::isfinite(p.z_m) &&
            std::isfinite(p.disparity_px));
    require(p.x_m > 0.0f && p.x_m <= o.max_depth_m * (1.0 + 1e-6));
    require(p.disparity_px >= o.min_disparity_px - 1.0f &&
            p.disparity_px <= o.max_disparity_px + 1.0f);
  }
}

void check_closure(const LoopClosureResult& r, const LoopClosureOptions& o) {
  if (!r.accepted()) return;
  require(std::isfinite(r.relative.x) && std::isfinite(r.relative.y) &&
          std::isfinite(r.relative.yaw) && std::isfinite(r.rms_m));
  require(r.inliers >= static_cast<std::size_t>(o.min_inliers) && r.inliers <= r.matches);
  for (int i = 0; i < 3; ++i) {
    require(r.covariance[i][i] >= 0.0);
    for (int j = 0; j < 3; ++j) {
      require(std::isfinite(r.covariance[i][j]));
      require(r.covariance[i][j] == r.covariance[j][i]);
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 8 + kTileW * kTileH) return 0;
  fuzz::FuzzInput in(data, size);
  FeatureExtractorOptions fo;
  fo.pyramid_levels = 1 + in.u8() % 4;
  fo.fast_threshold_dn = 1 + in.u8() % 40;
  fo.max_features = 8 + in.u8() % 120;
  fo.edge_threshold_px = 8;
  fo.patch_size_px = 8;
  const int disparity = in.u8() % 24;
  const std::uint8_t noise = in.u8();
  const std::uint8_t point_mode = in.u8();
  const int shift = static_cast<int>(in.u8() % 9) - 4;
  in.u8();
  std::vector<std::uint8_t> tile(in.rest(), in.rest() + kTileW * kTileH);
  in.skip(tile.size());

  static FeatureExtractor extractor, staged_extractor;
  if (!extractor.configure(fo, kWidth, kHeight)) return 0;  // options refused: nothing to run
  require(static_cast<bool>(staged_extractor.configure(fo, kWidth, kHeight)));
  static KeyframeFeatures a, a_staged, b;
  a.reserve(128);
  a_staged.reserve(128);
  b.reserve(128);
  std::vector<std::uint8_t> left, right, second;
  make_image(tile.data(), 0, left);
  make_image(tile.data(), disparity, right);
  for (std::size_t i = 0; i < right.size() && noise != 0; i += 1 + noise)
    right[i] = static_cast<std::uint8_t>(right[i] ^ in.u8());
  std::vector<std::uint8_t> tile2 = tile;
  while (in.remaining() >= 2) {
    const std::uint8_t at = in.u8();
    tile2[at % tile2.size()] = in.u8();
  }
  make_image(tile2.data(), shift, second);

  const std::size_t count = extractor.extract(left.data(), kWidth, kHeight, a);
  require(count == a.size());
  check_features(a, fo, extractor.levels());
  if (!has_contrast(left.data(), left.size(), fo.min_contrast_dn)) require(a.size() == 0);
  if (staged_extractor.begin(left.data(), kWidth, kHeight, a_staged)) {
    for (int level = 0; staged_extractor.next_level() < staged_extractor.levels(); ++level) {
      require(level < FeatureExtractor::kMaxLevels);
      staged_extractor.extract_level(a_staged);
    }
  }
  require(same_features(a, a_staged));
  extractor.extract(second.data(), kWidth, kHeight, b);
  check_features(b, fo, extractor.levels());

  hal::StereoCameraInfo camera;
  camera.intrinsics = {kWidth, kHeight, 60.0, 60.0, kWidth / 2.0, kHeight / 2.0};
  camera.baseline_m = 0.06;
  camera.frame_rate_hz = 10.0;
  StereoMatcherOptions so;
  so.max_disparity_px = 32;
  so.block_radius_px = 1 + (point_mode >> 4) % 4;
  StereoMatcher matcher;
  require(static_cast<bool>(matcher.configure(so, camera)));
  hal::StereoFrame frame;
  frame.allocate(camera.intrinsics);
  frame.left = left;
  frame.right = right;
  matcher.triangulate(frame, a);
  check_points(a, so);
  frame.left = second;
  make_image(tile2.data(), shift + disparity, frame.right);
  matcher.triangulate(frame, b);
  check_points(b, so);

  // Arbitrary point sets: some 3D points replaced by any doubles (NaN, infinities, huge).
  if ((point_mode & 1u) != 0) {
    fuzz::FuzzInput points(data, size);
    for (std::size_t i = 0; i < b.size(); ++i) {
      if (points.remaining() < 16) break;
      CameraPoint& p = b.point(i);
      p.valid = points.flag();
      p.x_m = static_cast<float>(points.raw_double());
      p.y_m = static_cast<float>(points.real_or_raw(-3.0, 3.0));
      p.z_m = static_cast<float>(points.real_or_raw(-1.0, 1.0));
      p.disparity_px = static_cast<float>(points.real_or_raw(0.0, 40.0));
    }
  }

  LoopClosureOptions lo;
  lo.min_inliers = 3 + (point_mode >> 1) % 8;
  lo.ransac_iterations = 1 + (point_mode >> 3) % 64;
  LoopClosureVerifier whole, sliced;
  require(static_cast<bool>(whole.configure(lo, 128)));
  require(static_cast<bool>(sliced.configure(lo, 128)));
  const LoopClosureResult r = whole.verify(a, b);
  check_closure(r, lo);
  LoopClosureResult rs;
  if (sliced.begin(a, b)) {
    int calls = 0;
    while (!sliced.ransac(1)) require(++calls <= lo.ransac_iterations);
    rs = sliced.finish();
  } else {
    rs = sliced.staged_result();
  }
  require(rs.outcome == r.outcome && rs.matches == r.matches && rs.inliers == r.inliers);
  if (r.accepted())
    require(rs.relative.x == r.relative.x && rs.relative.y == r.relative.y &&
            rs.relative.yaw == r.relative.yaw);
  return 0;
}
