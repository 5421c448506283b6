#include "algos/perception/feature_extractor.hpp"

#include <algorithm>
#include <cstring>

namespace sae::algos {

Status FeatureExtractorOptions::validate() const {
  ValidationReport report("FeatureExtractor");
  report.require(max_features >= 1 && max_features <= 10000, "max_features must be in [1, 10000]");
  report.require_range("scale_factor", scale_factor, 1.01, 4.0, "");
  report.require(pyramid_levels >= 1 && pyramid_levels <= 16, "pyramid_levels must be in [1, 16]");
  report.require(patch_size_px >= 3 && patch_size_px <= 63, "patch_size_px must be in [3, 63] px");
  report.require(edge_threshold_px >= patch_size_px && edge_threshold_px <= 100,
                 "edge_threshold_px must be in [patch_size_px, 100] px");
  report.require(fast_threshold_dn >= 1 && fast_threshold_dn <= 255,
                 "fast_threshold_dn must be in [1, 255] grey levels");
  report.require(min_contrast_dn >= 0 && min_contrast_dn <= 255,
                 "min_contrast_dn must be in [0, 255] grey levels");
  return report.status();
}

bool has_contrast(const std::uint8_t* image, std::size_t pixels, int min_contrast_dn) {
  if (pixels == 0) return false;
  std::uint8_t lo = 255, hi = 0;
  for (std::size_t i = 0; i < pixels; ++i) {
    lo = std::min(lo, image[i]);
    hi = std::max(hi, image[i]);
  }
  return static_cast<int>(hi) - static_cast<int>(lo) >= min_contrast_dn;
}

std::size_t FeatureExtractor::bytes_required(const FeatureExtractorOptions& options, int, int) {
  const std::size_t n = static_cast<std::size_t>(std::max(1, options.max_features));
  // Keypoint list (ORB may return a few more than asked before trimming) and descriptor matrix.
  return 2 * n * sizeof(cv::KeyPoint) + n * kDescriptorBytes;
}

Status FeatureExtractor::configure(const FeatureExtractorOptions& options, int width_px,
                                   int height_px) {
  if (Status s = options.validate(); !s) return s;
  if (width_px < 1 || height_px < 1 || width_px > 8192 || height_px > 8192)
    return Status::error("FeatureExtractor: image size must be in [1, 8192] px");
  options_ = options;
  width_px_ = width_px;
  height_px_ = height_px;
  // OpenCV's parallel loops could reorder work; one thread keeps the output a function of the
  // input only. (Process-wide setting; perception is the only OpenCV user.)
  cv::setNumThreads(0);
  orb_ = cv::ORB::create(options.max_features, static_cast<float>(options.scale_factor),
                         options.pyramid_levels, options.edge_threshold_px, 0, 2,
                         cv::ORB::HARRIS_SCORE, options.patch_size_px, options.fast_threshold_dn);
  keypoints_.clear();
  keypoints_.reserve(2 * static_cast<std::size_t>(options.max_features));
  descriptors_.create(options.max_features, static_cast<int>(kDescriptorBytes), CV_8U);
  return Status::ok();
}

std::size_t FeatureExtractor::extract(const std::uint8_t* image, int width_px, int height_px,
                                      KeyframeFeatures& out) {
  out.clear();
  if (!orb_) {
    out.check = FrameCheck::not_configured;
    return 0;
  }
  if (image == nullptr || width_px < 1 || height_px < 1) {
    out.check = FrameCheck::empty_image;
    return 0;
  }
  if (width_px != width_px_ || height_px != height_px_) {
    out.check = FrameCheck::size_mismatch;
    return 0;
  }
  const std::size_t pixels =
      static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px);
  if (!has_contrast(image, pixels, options_.min_contrast_dn)) {
    out.check = FrameCheck::no_contrast;
    return 0;
  }
  // A header over the caller's pixels; cv::ORB only reads them.
  const cv::Mat view(height_px, width_px, CV_8U, const_cast<std::uint8_t*>(image));
  keypoints_.clear();
  try {
    orb_->detectAndCompute(view, cv::noArray(), keypoints_, descriptors_);
  } catch (const cv::Exception&) {
    out.check = FrameCheck::empty_image;
    return 0;
  }
  const std::size_t n = std::min(keypoints_.size(), static_cast<std::size_t>(descriptors_.rows));
  for (std::size_t i = 0; i < n; ++i) {
    const cv::KeyPoint& k = keypoints_[i];
    Keypoint keypoint;
    keypoint.u_px = k.pt.x;
    keypoint.v_px = k.pt.y;
    keypoint.response = k.response;
    keypoint.octave = static_cast<std::int16_t>(k.octave);
    keypoint.angle_deg = k.angle;
    Descriptor descriptor;
    std::memcpy(descriptor.bytes, descriptors_.ptr<std::uint8_t>(static_cast<int>(i)),
                kDescriptorBytes);
    if (!out.add(keypoint, descriptor)) break;
  }
  out.check = FrameCheck::ok;
  return out.size();
}

}  // namespace sae::algos
