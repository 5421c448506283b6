#pragma once
// ORB-style features of a keyframe's left image, bounded in number: FAST-9 corners on an image
// pyramid ranked by the Harris measure, orientation by intensity centroid, steered BRIEF
// descriptors. The view score of the paper is the number of features detected
// (KeyframeFeatures::view_score()).
//
// Our own implementation rather than cv::ORB because cv::ORB allocates its pyramid and keypoint
// lists inside every call; here every buffer is sized in configure() from the options and the
// image size (bytes_required()), and extract() never touches the heap
// (tests/alloc/alloc_perception.cpp counts it). No OpenCV is used.
//
// Determinism: integer arithmetic for the pyramid, FAST, smoothing and the tests; selection by a
// total order (score, then row, then column), so the output is a function of the pixels only.
// The BRIEF sampling pattern is drawn at configure() from sae::Random with a fixed seed.
//
// Bad input has a defined outcome: an empty image, a size other than the configured one, or an
// image without contrast (black, saturated, flat) yields no features and the reason in
// KeyframeFeatures::check; extract() never throws.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "algos/perception/keyframe_features.hpp"
#include "hal/support/fixed_vector.hpp"
#include "hal/support/settings_registry.hpp"
#include "hal/support/status.hpp"

namespace sae::algos {

struct FeatureExtractorOptions {
  int max_features = 500;      // best features kept per image (over all levels)
  double scale_factor = 1.2;   // pyramid decimation ratio between levels
  int pyramid_levels = 4;      // 320 x 240 leaves little room for more levels
  int edge_threshold_px = 19;  // border without features at each level (>= patch_size_px)
  int patch_size_px = 19;      // diameter of the orientation / BRIEF patch
  int fast_threshold_dn = 12;  // FAST intensity threshold, grey levels
  int min_contrast_dn = 16;    // images with max - min below this are rejected as flat

  Status validate() const;
  // Its keys, under the scope its owner gives (hal/support/settings_registry.hpp).
  void declare_settings(SettingsScope scope);
};

class FeatureExtractor {
 public:
  static constexpr int kMaxLevels = 16;
  static constexpr int kDescriptorTests = 256;
  static constexpr std::uint64_t kPatternSeed = 0x5AE0B21EFull;  // fixed: descriptors are stored

  // Reserves the buffers for images of width x height px and draws the sampling pattern.
  Status configure(const FeatureExtractorOptions& options, int width_px, int height_px);
  static std::size_t bytes_required(const FeatureExtractorOptions& options, int width_px,
                                    int height_px);

  // Detects and describes features of `image` (row-major, width*height bytes) into `out`. Level 0
  // first, each level's features strongest Harris response first; stops when `out` is full.
  // Returns the number of features (the view score). Never allocates.
  std::size_t extract(const std::uint8_t* image, int width_px, int height_px,
                      KeyframeFeatures& out);
  // The same extraction spread over calls, one pyramid level each, so that a tick does a bounded
  // slice: begin() checks the image and builds the pyramid (false: rejected, reason in
  // out.check, nothing more to do); then extract_level() until it returns true. The output is
  // the one extract() gives. `out` must stay untouched in between.
  bool begin(const std::uint8_t* image, int width_px, int height_px, KeyframeFeatures& out);
  bool extract_level(KeyframeFeatures& out);
  // The level extract_level() does next, and its pixels (for work estimates).
  int next_level() const { return next_level_; }
  std::size_t level_pixels(int level) const;
  int levels() const { return levels_; }

  const FeatureExtractorOptions& options() const { return options_; }

 private:
  // A FAST corner that survived non-maximum suppression, in level pixels.
  struct Candidate {
    float score = 0.0f;  // FAST score, then the Harris response
    std::int16_t u = 0;
    std::int16_t v = 0;
  };
  struct Level {
    int width_px = 0;
    int height_px = 0;
    std::size_t offset = 0;  // into pyramid_
    int quota = 0;           // features wanted from this level (ORB's geometric split)
    // Level pixel centre (u + 0.5) * ratio - 0.5 is the level-0 coordinate.
    double ratio_u = 1.0;
    double ratio_v = 1.0;
  };
  // Bilinear source of one destination column (or row): first index and weight of the second of
  // the two neighbours in 1/256.
  struct Tap {
    std::int32_t index = 0;
    std::int32_t weight = 0;
  };

  static void level_sizes(const FeatureExtractorOptions& options, int width_px, int height_px,
                          int sizes[][2], int& levels);
  void build_pyramid(const std::uint8_t* image);
  void detect(const Level& level, int border_px);
  void smooth(const Level& level);
  float harris_response(const std::uint8_t* image, int stride, int u, int v) const;
  float orientation_deg(const std::uint8_t* image, int stride, int u, int v) const;
  void describe(int stride, int u, int v, float angle_deg, Descriptor& out) const;

  FeatureExtractorOptions options_;
  int width_px_ = 0;
  int height_px_ = 0;
  int levels_ = 0;
  bool configured_ = false;
  Level level_[kMaxLevels];
  int next_level_ = 0;  // of a staged extraction; levels_: done
  int carried_ = 0;     // quota a level could not fill passes to the next (coarser) one
  std::vector<std::uint8_t> pyramid_;      // all levels, row-major, back to back
  std::vector<std::uint16_t> fast_score_;  // per pixel of the current level, 0 = no corner
  std::vector<std::uint16_t> box_rows_;    // horizontal 5-tap sums of the current level
  std::vector<std::uint16_t> smoothed_;    // 5 x 5 box sums of the current level
  std::vector<Tap> taps_;                // per level: width_px column taps then height_px row taps
  std::vector<std::size_t> tap_offset_;  // first tap of each level
  FixedVector<Candidate> candidates_;    // one level's corners
  std::vector<std::int16_t> circle_max_u_;  // half-width of the circular patch per row offset
  std::int8_t pattern_[kDescriptorTests][4] = {};  // (u1, v1, u2, v2) around the keypoint
  std::uint8_t fast_class_[511] = {};  // FAST class of a difference + 255: 1 dark, 2 bright
};

// Checks that an image has at least `min_contrast_dn` between its darkest and brightest pixel.
bool has_contrast(const std::uint8_t* image, std::size_t pixels, int min_contrast_dn);

}  // namespace sae::algos
