#include "algos/perception/stereo_matcher.hpp"

#include <cmath>
#include <cstdlib>
#include <limits>

namespace sae::algos {

Status StereoMatcherOptions::validate() const {
  ValidationReport report("StereoMatcher");
  constexpr auto whole = ValidationReport::Numbers::whole;  // counts
  report.require_range("min_disparity_px", min_disparity_px, 1, 1024, "px", whole);
  report.require(max_disparity_px > min_disparity_px + 2 && max_disparity_px <= 1024,
                 "max_disparity_px must be in (min_disparity_px + 2, 1024] px");
  report.require_range("block_radius_px", block_radius_px, 1, 15, "px", whole);
  report.require_range("uniqueness_ratio", uniqueness_ratio, 0.1, 1.0, "");
  report.require_range("max_rms_difference_dn", max_rms_difference_dn, 0.0, 255.0, "grey levels");
  report.require_range("min_block_stddev_dn", min_block_stddev_dn, 0.0, 255.0, "grey levels");
  report.require_positive("max_depth_m", max_depth_m, "m");
  return report.status();
}

Status StereoMatcher::configure(const StereoMatcherOptions& options,
                                const hal::StereoCameraInfo& camera) {
  configured_ = false;
  if (Status s = options.validate(); !s) return s;
  const hal::CameraIntrinsics& k = camera.intrinsics;
  if (k.width_px < 1 || k.height_px < 1 || !(k.fx_px > 0.0) || !(k.fy_px > 0.0) ||
      !(camera.baseline_m > 0.0) || !std::isfinite(k.fx_px) || !std::isfinite(camera.baseline_m))
    return Status::error(
        "StereoMatcher: camera needs a size >= 1 px, fx, fy > 0 and baseline_m > 0");
  options_ = options;
  camera_ = camera;
  configured_ = true;
  return Status::ok();
}

void StereoMatcher::clear_points(KeyframeFeatures& features) {
  for (std::size_t i = 0; i < features.size(); ++i) features.point(i) = CameraPoint{};
}

std::uint64_t StereoMatcher::work_units_per_feature() const {
  const int block = (2 * options_.block_radius_px + 1) * (2 * options_.block_radius_px + 1);
  return static_cast<std::uint64_t>(options_.max_disparity_px - options_.min_disparity_px + 3) *
         static_cast<std::uint64_t>(block);
}

std::size_t StereoMatcher::triangulate(const hal::StereoFrame& frame,
                                       KeyframeFeatures& features) const {
  clear_points(features);
  return triangulate(frame, features, 0, features.size());
}

std::size_t StereoMatcher::triangulate(const hal::StereoFrame& frame, KeyframeFeatures& features,
                                       std::size_t first, std::size_t last) const {
  if (!configured_) return 0;
  const hal::CameraIntrinsics& k = camera_.intrinsics;
  const int w = k.width_px, h = k.height_px;
  const std::size_t pixels = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  if (frame.left.empty() || frame.right.empty()) {
    features.check = FrameCheck::empty_image;
    return 0;
  }
  if (frame.width_px != w || frame.height_px != h || frame.left.size() != pixels ||
      frame.right.size() != pixels) {
    features.check = FrameCheck::size_mismatch;
    return 0;
  }
  const int r = options_.block_radius_px;
  const int block = (2 * r + 1) * (2 * r + 1);
  const double fb = k.fx_px * camera_.baseline_m;
  const std::uint8_t* left = frame.left.data();
  const std::uint8_t* right = frame.right.data();
  constexpr int kMaxDisparities = 1024 + 3;  // [min - 1, max + 1]
  int costs[kMaxDisparities];
  std::size_t valid = 0;
  last = std::min(last, features.size());
  for (std::size_t i = first; i < last; ++i) {
    const Keypoint& key = features.keypoint(i);
    const int u = static_cast<int>(std::lround(key.u_px));
    const int v = static_cast<int>(std::lround(key.v_px));
    if (v < r || v >= h - r || u < r || u >= w - r) continue;
    // Texture of the left block.
    double sum = 0.0, sum2 = 0.0;
    for (int dy = -r; dy <= r; ++dy)
      for (int dx = -r; dx <= r; ++dx) {
        const double p = left[static_cast<std::size_t>(v + dy) * w + (u + dx)];
        sum += p;
        sum2 += p * p;
      }
    const double mean = sum / block;
    const double variance = sum2 / block - mean * mean;
    if (variance < options_.min_block_stddev_dn * options_.min_block_stddev_dn) continue;
    const int d_lo = options_.min_disparity_px - 1;  // one beyond each end for the parabola
    const int d_hi = std::min(options_.max_disparity_px + 1, u - r);
    if (d_hi < d_lo + 2) continue;
    int best_d = -1, best_cost = std::numeric_limits<int>::max();
    for (int d = d_lo; d <= d_hi; ++d) {
      int cost = 0;
      for (int dy = -r; dy <= r; ++dy) {
        const std::uint8_t* lrow = left + static_cast<std::size_t>(v + dy) * w + u;
        const std::uint8_t* rrow = right + static_cast<std::size_t>(v + dy) * w + (u - d);
        for (int dx = -r; dx <= r; ++dx) {
          const int e = int(lrow[dx]) - int(rrow[dx]);
          cost += e * e;
        }
      }
      costs[d - d_lo] = cost;
      if (d >= options_.min_disparity_px && d <= options_.max_disparity_px && cost < best_cost) {
        best_cost = cost;
        best_d = d;
      }
    }
    if (best_d < 0 || best_d + 1 > d_hi) continue;
    if (best_cost > options_.max_rms_difference_dn * options_.max_rms_difference_dn * block)
      continue;
    int second = std::numeric_limits<int>::max();
    for (int d = d_lo; d <= d_hi; ++d)
      if (std::abs(d - best_d) > 1) second = std::min(second, costs[d - d_lo]);
    if (second != std::numeric_limits<int>::max() &&
        best_cost >= options_.uniqueness_ratio * second)
      continue;
    const double c_minus = costs[best_d - 1 - d_lo], c0 = costs[best_d - d_lo],
                 c_plus = costs[best_d + 1 - d_lo];
    const double curvature = c_minus - 2.0 * c0 + c_plus;
    double offset = curvature > 0.0 ? 0.5 * (c_minus - c_plus) / curvature : 0.0;
    offset = std::max(-0.5, std::min(0.5, offset));
    const double disparity = best_d + offset;
    if (disparity <= 0.0) continue;
    const double z = fb / disparity;
    if (z > options_.max_depth_m) continue;
    CameraPoint& p = features.point(i);
    p.x_m = static_cast<float>(z);
    p.y_m = static_cast<float>(-(u - k.cx_px) * z / k.fx_px);
    p.z_m = static_cast<float>(-(v - k.cy_px) * z / k.fy_px);
    p.disparity_px = static_cast<float>(disparity);
    p.valid = true;
    ++valid;
  }
  return valid;
}

}  // namespace sae::algos
