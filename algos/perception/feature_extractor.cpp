#include "algos/perception/feature_extractor.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "hal/support/declared_ranges.hpp"
#include "hal/support/deterministic_math.hpp"
#include "hal/support/random.hpp"

namespace sae::algos {

namespace {

constexpr double kPiValue = 3.14159265358979323846;
constexpr int kHarrisBlockPx = 7;  // as ORB
constexpr double kHarrisK = 0.04;
constexpr int kBoxRadiusPx = 2;  // 5 x 5 box before the BRIEF tests

// Bresenham circle of radius 3, clockwise from the top: the 16 FAST-9 test pixels.
constexpr int kCircleU[16] = {0, 1, 2, 3, 3, 3, 2, 1, 0, -1, -2, -3, -3, -3, -2, -1};
constexpr int kCircleV[16] = {-3, -3, -2, -1, 0, 1, 2, 3, 3, 3, 2, 1, 0, -1, -2, -3};

// True when the 16-bit circular mask holds 9 consecutive set bits.
inline bool has_arc_of_nine(std::uint32_t mask) {
  std::uint32_t m = mask | (mask << 16);
  std::uint32_t run = m;
  for (int i = 1; i < 9; ++i) run &= m >> i;
  return run != 0;
}

// Strongest first; equal scores by row then column, so selection is a total order and the result
// never depends on how nth_element / sort permute equal elements.
template <typename C>
bool stronger(const C& a, const C& b) {
  if (a.score != b.score) return a.score > b.score;
  if (a.v != b.v) return a.v < b.v;
  return a.u < b.u;
}

int detection_border(const FeatureExtractorOptions& options) {
  // A BRIEF sample sits up to half the patch from the centre along each axis, so up to
  // sqrt(2) x half once rotated (at most 3/2 x half + 2 after rounding), and the box filter
  // reads kBoxRadiusPx beyond; the Harris window needs 3 + 1 px.
  return std::max({options.edge_threshold_px,
                   (options.patch_size_px / 2) * 3 / 2 + kBoxRadiusPx + 2, kHarrisBlockPx / 2 + 2});
}

}  // namespace

Status FeatureExtractorOptions::validate() const {
  ValidationReport report("FeatureExtractor");
  constexpr auto whole = ValidationReport::Numbers::whole;  // counts
  check_declared_ranges(*this, report, "");
  report.require_range("scale_factor", scale_factor, 1.01, 4.0, "");
  report.require_range("pyramid_levels", pyramid_levels, 1, FeatureExtractor::kMaxLevels, "",
                       whole);
  report.require_range("patch_size_px", patch_size_px, 3, 63, "px", whole);
  report.require(edge_threshold_px >= patch_size_px && edge_threshold_px <= 100,
                 "edge_threshold_px must be in [patch_size_px, 100] px");
  report.require_range("fast_threshold_dn", fast_threshold_dn, 1, 255, "grey levels", whole);
  report.require_range("min_contrast_dn", min_contrast_dn, 0, 255, "grey levels", whole);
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

void FeatureExtractor::level_sizes(const FeatureExtractorOptions& options, int width_px,
                                   int height_px, int sizes[][2], int& levels) {
  levels = std::max(1, std::min(options.pyramid_levels, kMaxLevels));
  double scale = 1.0;
  for (int l = 0; l < levels; ++l) {
    sizes[l][0] = std::max(1, static_cast<int>(std::lround(width_px / scale)));
    sizes[l][1] = std::max(1, static_cast<int>(std::lround(height_px / scale)));
    scale *= options.scale_factor;
  }
}

std::size_t FeatureExtractor::bytes_required(const FeatureExtractorOptions& options, int width_px,
                                             int height_px) {
  if (width_px < 1 || height_px < 1) return 0;
  int sizes[kMaxLevels][2];
  int levels = 0;
  level_sizes(options, width_px, height_px, sizes, levels);
  const std::size_t pixels = static_cast<std::size_t>(width_px) * height_px;
  std::size_t pyramid = 0, taps = 0;
  for (int l = 0; l < levels; ++l) {
    pyramid += static_cast<std::size_t>(sizes[l][0]) * sizes[l][1];
    taps += static_cast<std::size_t>(sizes[l][0]) + sizes[l][1];
  }
  const std::size_t candidates =
      static_cast<std::size_t>((width_px + 1) / 2) * static_cast<std::size_t>((height_px + 1) / 2);
  return pyramid + pixels * 3 * sizeof(std::uint16_t) + taps * sizeof(Tap) +
         static_cast<std::size_t>(levels) * sizeof(std::size_t) +
         FixedVector<Candidate>::bytes_for(candidates) +
         static_cast<std::size_t>(options.patch_size_px / 2 + 1) * sizeof(std::int16_t);
}

Status FeatureExtractor::configure(const FeatureExtractorOptions& options, int width_px,
                                   int height_px) {
  configured_ = false;
  if (Status s = options.validate(); !s) return s;
  if (width_px < 1 || height_px < 1 || width_px > 8192 || height_px > 8192)
    return Status::error("FeatureExtractor: image size must be in [1, 8192] px");
  options_ = options;
  width_px_ = width_px;
  height_px_ = height_px;

  int sizes[kMaxLevels][2];
  level_sizes(options, width_px, height_px, sizes, levels_);
  // ORB's split of max_features over the levels: a geometric series in 1 / scale_factor, the
  // remainder to the coarsest level.
  const double factor = 1.0 / options.scale_factor;
  // factor^levels by repeated multiplication: exact by construction on every C library (pow is
  // not, engine/libm.md).
  double factor_to_levels = 1.0;
  for (int l = 0; l < levels_; ++l) factor_to_levels *= factor;
  double desired = options.max_features * (1.0 - factor) / (1.0 - factor_to_levels);
  int assigned = 0;
  std::size_t pyramid = 0, taps = 0;
  for (int l = 0; l < levels_; ++l) {
    Level& level = level_[l];
    level.width_px = sizes[l][0];
    level.height_px = sizes[l][1];
    level.offset = pyramid;
    pyramid += static_cast<std::size_t>(level.width_px) * level.height_px;
    taps += static_cast<std::size_t>(level.width_px) + level.height_px;
    level.ratio_u = static_cast<double>(width_px) / level.width_px;
    level.ratio_v = static_cast<double>(height_px) / level.height_px;
    if (l + 1 < levels_) {
      level.quota = static_cast<int>(std::lround(desired));
      assigned += level.quota;
      desired *= factor;
    } else {
      level.quota = std::max(options.max_features - assigned, 0);
    }
  }
  const std::size_t pixels = static_cast<std::size_t>(width_px) * height_px;
  pyramid_.assign(pyramid, 0);
  fast_score_.assign(pixels, 0);
  box_rows_.assign(pixels, 0);
  smoothed_.assign(pixels, 0);

  // Bilinear taps from level l - 1 to level l, pixel centres aligned.
  taps_.assign(taps, Tap{});
  tap_offset_.assign(static_cast<std::size_t>(levels_), 0);
  std::size_t t = 0;
  for (int l = 0; l < levels_; ++l) {
    tap_offset_[static_cast<std::size_t>(l)] = t;
    const Level& level = level_[l];
    const Level& source = level_[l > 0 ? l - 1 : 0];
    const int dst_size[2] = {level.width_px, level.height_px};
    const int src_size[2] = {source.width_px, source.height_px};
    for (int axis = 0; axis < 2; ++axis) {
      const double ratio = static_cast<double>(src_size[axis]) / dst_size[axis];
      for (int i = 0; i < dst_size[axis]; ++i, ++t) {
        double x = (i + 0.5) * ratio - 0.5;
        x = std::max(0.0, std::min(x, static_cast<double>(src_size[axis] - 1)));
        const int x0 = static_cast<int>(std::floor(x));
        taps_[t].index = x0;
        taps_[t].weight = static_cast<std::int32_t>(std::lround((x - x0) * 256.0));
      }
    }
  }

  for (int k = 0; k < 511; ++k) {
    const int difference = k - 255;
    fast_class_[k] = static_cast<std::uint8_t>(difference < -options.fast_threshold_dn  ? 1
                                               : difference > options.fast_threshold_dn ? 2
                                                                                        : 0);
  }

  const std::size_t capacity =
      static_cast<std::size_t>((width_px + 1) / 2) * static_cast<std::size_t>((height_px + 1) / 2);
  candidates_.reserve_capacity(capacity);

  // Circular patch for the intensity centroid.
  const int half = options.patch_size_px / 2;
  circle_max_u_.assign(static_cast<std::size_t>(half + 1), 0);
  for (int dv = 0; dv <= half; ++dv) {
    int du = 0;
    while ((du + 1) * (du + 1) + dv * dv <= half * half) ++du;
    circle_max_u_[static_cast<std::size_t>(dv)] = static_cast<std::int16_t>(du);
  }

  // Steered BRIEF pattern: test points drawn from an isotropic Gaussian truncated to the square
  // patch. sigma = patch / 2.5 is wider than the BRIEF paper's patch / 5: on the rendered views
  // the wider tests kept more verified loop closures (bench_perception: 117 vs 114 of 300
  // accepted, median inliers 103 vs 79), being less sensitive to noise in the steering angle.
  Random random(kPatternSeed);
  const int radius = std::max(1, half);
  const double sigma = options.patch_size_px / 2.5;
  auto draw = [&](std::int8_t& u, std::int8_t& v) {
    for (int attempt = 0; attempt < 1000; ++attempt) {
      const long du = std::lround(random.normal(0.0, sigma));
      const long dv = std::lround(random.normal(0.0, sigma));
      if (std::labs(du) <= radius && std::labs(dv) <= radius) {
        u = static_cast<std::int8_t>(du);
        v = static_cast<std::int8_t>(dv);
        return;
      }
    }
    u = 0;
    v = 0;
  };
  for (int i = 0; i < kDescriptorTests; ++i) {
    std::int8_t* test = pattern_[i];
    draw(test[0], test[1]);
    for (int attempt = 0; attempt < 100; ++attempt) {
      draw(test[2], test[3]);
      if (test[2] != test[0] || test[3] != test[1]) break;
    }
  }
  configured_ = true;
  return Status::ok();
}

void FeatureExtractor::build_pyramid(const std::uint8_t* image) {
  std::memcpy(pyramid_.data(), image, static_cast<std::size_t>(width_px_) * height_px_);
  for (int l = 1; l < levels_; ++l) {
    const Level& level = level_[l];
    const Level& source = level_[l - 1];
    const std::uint8_t* src = pyramid_.data() + source.offset;
    std::uint8_t* dst = pyramid_.data() + level.offset;
    const Tap* column = taps_.data() + tap_offset_[static_cast<std::size_t>(l)];
    const Tap* row = column + level.width_px;
    const int last_u = source.width_px - 1, last_v = source.height_px - 1;
    for (int v = 0; v < level.height_px; ++v) {
      const int v0 = row[v].index, v1 = std::min(v0 + 1, last_v);
      const std::int32_t wv = row[v].weight;
      const std::uint8_t* top = src + static_cast<std::size_t>(v0) * source.width_px;
      const std::uint8_t* bottom = src + static_cast<std::size_t>(v1) * source.width_px;
      std::uint8_t* out = dst + static_cast<std::size_t>(v) * level.width_px;
      for (int u = 0; u < level.width_px; ++u) {
        const int u0 = column[u].index, u1 = std::min(u0 + 1, last_u);
        const std::int32_t wu = column[u].weight;
        const std::int32_t upper = top[u0] * (256 - wu) + top[u1] * wu;
        const std::int32_t lower = bottom[u0] * (256 - wu) + bottom[u1] * wu;
        out[u] = static_cast<std::uint8_t>((upper * (256 - wv) + lower * wv + 32768) >> 16);
      }
    }
  }
}

void FeatureExtractor::detect(const Level& level, int border_px) {
  candidates_.clear();
  const int w = level.width_px, h = level.height_px;
  if (w < 2 * border_px + 1 || h < 2 * border_px + 1) return;
  const std::uint8_t* image = pyramid_.data() + level.offset;
  std::uint16_t* score = fast_score_.data();
  std::fill(score, score + static_cast<std::size_t>(w) * h, std::uint16_t{0});
  int offsets[16];
  for (int k = 0; k < 16; ++k) offsets[k] = kCircleV[k] * w + kCircleU[k];
  const int threshold = options_.fast_threshold_dn;
  for (int v = border_px; v < h - border_px; ++v) {
    const std::uint8_t* row = image + static_cast<std::size_t>(v) * w;
    std::uint16_t* score_row = score + static_cast<std::size_t>(v) * w;
    for (int u = border_px; u < w - border_px; ++u) {
      const std::uint8_t* p = row + u;
      const int centre = *p;
      // Class of a circle pixel against the centre: 1 dark, 2 bright (table over the difference).
      const std::uint8_t* cls = fast_class_ + (255 - centre);
      // An arc of 9 of the 16 holds at least one pixel of every opposite pair (k, k + 8): a
      // corner class must survive all eight pairs. Cheap pairs first, most pixels stop early.
      int d_class = cls[p[offsets[0]]] | cls[p[offsets[8]]];
      if (d_class == 0) continue;
      d_class &= cls[p[offsets[4]]] | cls[p[offsets[12]]];
      if (d_class == 0) continue;
      d_class &= cls[p[offsets[2]]] | cls[p[offsets[10]]];
      d_class &= cls[p[offsets[6]]] | cls[p[offsets[14]]];
      if (d_class == 0) continue;
      d_class &= cls[p[offsets[1]]] | cls[p[offsets[9]]];
      d_class &= cls[p[offsets[3]]] | cls[p[offsets[11]]];
      d_class &= cls[p[offsets[5]]] | cls[p[offsets[13]]];
      d_class &= cls[p[offsets[7]]] | cls[p[offsets[15]]];
      if (d_class == 0) continue;
      int d[16];
      std::uint32_t bright_mask = 0, dark_mask = 0;
      for (int k = 0; k < 16; ++k) {
        d[k] = p[offsets[k]] - centre;
        bright_mask |= static_cast<std::uint32_t>(d[k] > threshold) << k;
        dark_mask |= static_cast<std::uint32_t>(d[k] < -threshold) << k;
      }
      const bool is_bright = (d_class & 2) != 0 && has_arc_of_nine(bright_mask);
      const bool is_dark = (d_class & 1) != 0 && has_arc_of_nine(dark_mask);
      if (!is_bright && !is_dark) continue;
      // Score: the largest threshold at which it would still be a corner (the best arc's
      // weakest difference). A circle cannot hold a bright and a dark arc of 9 at once (18 > 16
      // pixels), so one sign covers it; each window's minimum comes from windows of 2 and 4.
      const int sign = is_bright ? 1 : -1;
      int e[32], m2[24], m4[20];
      for (int k = 0; k < 32; ++k) e[k] = sign * d[k & 15];
      for (int k = 0; k < 24; ++k) m2[k] = std::min(e[k], e[k + 1]);
      for (int k = 0; k < 20; ++k) m4[k] = std::min(m2[k], m2[k + 2]);
      int best = 0;
      for (int k = 0; k < 16; ++k)
        best = std::max(best, std::min(std::min(m4[k], m4[k + 4]), e[k + 8]));
      // Ties of that score are common (it is an integer of one pixel difference); the summed
      // excess over the threshold along the circle breaks most of them without favouring a
      // direction: key = score * 256 + excess / 16.
      int excess = 0;
      for (int k = 0; k < 16; ++k) excess += std::max(0, sign * d[k] - threshold);
      score_row[u] = static_cast<std::uint16_t>(std::max(1, std::min(best, 255)) * 256 +
                                                std::min(255, excess / 16));
    }
  }
  // 3 x 3 non-maximum suppression, strict as in OpenCV's FAST: equal neighbours both go. That
  // keeps detection symmetric under image rotation and flips (a raster-order tie break would
  // not be), and two neighbours are never both kept, which bounds the count by the capacity.
  for (int v = border_px; v < h - border_px; ++v) {
    const std::uint16_t* s = score + static_cast<std::size_t>(v) * w;
    for (int u = border_px; u < w - border_px; ++u) {
      const int c = s[u];
      if (c == 0) continue;
      const std::uint16_t* up = s - w;
      const std::uint16_t* down = s + w;
      if (!(c > up[u - 1] && c > up[u] && c > up[u + 1] && c > s[u - 1])) continue;
      if (!(c > s[u + 1] && c > down[u - 1] && c > down[u] && c > down[u + 1])) continue;
      Candidate candidate;
      candidate.score = static_cast<float>(c);
      candidate.u = static_cast<std::int16_t>(u);
      candidate.v = static_cast<std::int16_t>(v);
      if (!candidates_.push_back(candidate)) return;  // cannot happen: capacity covers w*h/4
    }
  }
}

float FeatureExtractor::harris_response(const std::uint8_t* image, int stride, int u, int v) const {
  const int r = kHarrisBlockPx / 2;
  std::int64_t a = 0, b = 0, c = 0;
  for (int dv = -r; dv <= r; ++dv) {
    const std::uint8_t* row = image + static_cast<std::ptrdiff_t>(v + dv) * stride + u;
    for (int du = -r; du <= r; ++du) {
      const std::uint8_t* p = row + du;
      const int ix =
          (p[-stride + 1] - p[-stride - 1]) + 2 * (p[1] - p[-1]) + (p[stride + 1] - p[stride - 1]);
      const int iy = (p[stride - 1] - p[-stride - 1]) + 2 * (p[stride] - p[-stride]) +
                     (p[stride + 1] - p[-stride + 1]);
      a += ix * ix;
      b += iy * iy;
      c += ix * iy;
    }
  }
  // ORB's normalisation: gradients to [0, 1] grey levels, averaged over the block.
  const double scale = 1.0 / (4.0 * kHarrisBlockPx * 255.0);
  const double s2 = scale * scale, s4 = s2 * s2;
  const double da = static_cast<double>(a), db = static_cast<double>(b),
               dc = static_cast<double>(c);
  return static_cast<float>((da * db - dc * dc - kHarrisK * (da + db) * (da + db)) * s4);
}

float FeatureExtractor::orientation_deg(const std::uint8_t* image, int stride, int u, int v) const {
  const int half = options_.patch_size_px / 2;
  std::int64_t m10 = 0, m01 = 0;
  for (int dv = -half; dv <= half; ++dv) {
    const int reach = circle_max_u_[static_cast<std::size_t>(std::abs(dv))];
    const std::uint8_t* row = image + static_cast<std::ptrdiff_t>(v + dv) * stride + u;
    std::int64_t row_sum = 0;
    for (int du = -reach; du <= reach; ++du) {
      m10 += du * row[du];
      row_sum += row[du];
    }
    m01 += dv * row_sum;
  }
  if (m10 == 0 && m01 == 0) return 0.0f;
  double angle = sae::atan2(static_cast<double>(m01), static_cast<double>(m10)) * 180.0 / kPiValue;
  if (angle < 0.0) angle += 360.0;
  if (angle >= 360.0) angle -= 360.0;
  return static_cast<float>(angle);
}

void FeatureExtractor::describe(int stride, int u, int v, float angle_deg, Descriptor& out) const {
  const double angle = angle_deg * kPiValue / 180.0;
  const auto [c, s] = sae::cos_sin(angle);
  const std::uint16_t* centre = smoothed_.data() + static_cast<std::ptrdiff_t>(v) * stride + u;
  // Rotated sample offsets first (a simple loop the compiler vectorises), then the tests.
  // Round to nearest (halves up) without a library call or a sign branch: offsets are within
  // +-64, so truncating x + 64.5 is floor(x + 0.5) + 64.
  auto round_to_int = [](double x) { return static_cast<int>(x + 64.5) - 64; };
  std::ptrdiff_t offset[2 * kDescriptorTests];
  for (int i = 0; i < kDescriptorTests; ++i) {
    for (int point = 0; point < 2; ++point) {
      const int du = pattern_[i][2 * point], dv = pattern_[i][2 * point + 1];
      const int ru = round_to_int(c * du - s * dv);
      const int rv = round_to_int(s * du + c * dv);
      offset[2 * i + point] = static_cast<std::ptrdiff_t>(rv) * stride + ru;
    }
  }
  for (std::size_t byte = 0; byte < kDescriptorBytes; ++byte) {
    std::uint8_t value = 0;
    for (int bit = 0; bit < 8; ++bit) {
      const std::size_t test = byte * 8 + static_cast<std::size_t>(bit);
      value |= static_cast<std::uint8_t>((centre[offset[2 * test]] < centre[offset[2 * test + 1]])
                                         << bit);
    }
    out.bytes[byte] = value;
  }
}

void FeatureExtractor::smooth(const Level& level) {
  const int w = level.width_px, h = level.height_px, r = kBoxRadiusPx;
  if (w < 2 * r + 1 || h < 2 * r + 1) return;
  const std::uint8_t* image = pyramid_.data() + level.offset;
  for (int v = 0; v < h; ++v) {
    const std::uint8_t* row = image + static_cast<std::size_t>(v) * w;
    std::uint16_t* out = box_rows_.data() + static_cast<std::size_t>(v) * w;
    int sum = 0;
    for (int u = 0; u < 2 * r + 1; ++u) sum += row[u];
    out[r] = static_cast<std::uint16_t>(sum);
    for (int u = r + 1; u < w - r; ++u) {
      sum += row[u + r] - row[u - r - 1];
      out[u] = static_cast<std::uint16_t>(sum);
    }
  }
  for (int u = r; u < w - r; ++u) {
    int sum = 0;
    for (int v = 0; v < 2 * r + 1; ++v) sum += box_rows_[static_cast<std::size_t>(v) * w + u];
    smoothed_[static_cast<std::size_t>(r) * w + u] = static_cast<std::uint16_t>(sum);
    for (int v = r + 1; v < h - r; ++v) {
      sum += box_rows_[static_cast<std::size_t>(v + r) * w + u] -
             box_rows_[static_cast<std::size_t>(v - r - 1) * w + u];
      smoothed_[static_cast<std::size_t>(v) * w + u] = static_cast<std::uint16_t>(sum);
    }
  }
}

std::size_t FeatureExtractor::level_pixels(int level) const {
  if (level < 0 || level >= levels_) return 0;
  return static_cast<std::size_t>(level_[level].width_px) *
         static_cast<std::size_t>(level_[level].height_px);
}

std::size_t FeatureExtractor::extract(const std::uint8_t* image, int width_px, int height_px,
                                      KeyframeFeatures& out) {
  if (!begin(image, width_px, height_px, out)) return 0;
  while (!extract_level(out)) {
  }
  return out.size();
}

bool FeatureExtractor::begin(const std::uint8_t* image, int width_px, int height_px,
                             KeyframeFeatures& out) {
  out.clear();
  next_level_ = levels_;
  if (!configured_) {
    out.check = FrameCheck::not_configured;
    return false;
  }
  if (image == nullptr || width_px < 1 || height_px < 1) {
    out.check = FrameCheck::empty_image;
    return false;
  }
  if (width_px != width_px_ || height_px != height_px_) {
    out.check = FrameCheck::size_mismatch;
    return false;
  }
  const std::size_t pixels =
      static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px);
  if (!has_contrast(image, pixels, options_.min_contrast_dn)) {
    out.check = FrameCheck::no_contrast;
    return false;
  }
  out.check = FrameCheck::ok;
  build_pyramid(image);
  next_level_ = 0;
  carried_ = 0;
  return true;
}

bool FeatureExtractor::extract_level(KeyframeFeatures& out) {
  if (next_level_ >= levels_) return true;
  const int l = next_level_++;
  const int border = detection_border(options_);
  const Level& level = level_[l];
  const int wanted = level.quota + carried_;
  detect(level, border);
  Candidate* first = candidates_.data();
  std::size_t n = candidates_.size();
  // FAST is a weak ranking: keep twice the quota by FAST score, then rank by Harris (as ORB).
  const std::size_t pre = std::min(n, 2 * static_cast<std::size_t>(wanted));
  if (pre < n) std::nth_element(first, first + pre, first + n, stronger<Candidate>);
  n = pre;
  const std::uint8_t* level_image = pyramid_.data() + level.offset;
  for (std::size_t i = 0; i < n; ++i)
    first[i].score = harris_response(level_image, level.width_px, first[i].u, first[i].v);
  const std::size_t keep = std::min(n, static_cast<std::size_t>(wanted));
  if (keep < n) std::nth_element(first, first + keep, first + n, stronger<Candidate>);
  std::sort(first, first + keep, stronger<Candidate>);
  carried_ = wanted - static_cast<int>(keep);
  if (keep == 0) return next_level_ >= levels_;
  smooth(level);
  for (std::size_t i = 0; i < keep; ++i) {
    const Candidate& candidate = first[i];
    Keypoint keypoint;
    keypoint.u_px = static_cast<float>((candidate.u + 0.5) * level.ratio_u - 0.5);
    keypoint.v_px = static_cast<float>((candidate.v + 0.5) * level.ratio_v - 0.5);
    keypoint.response = candidate.score;
    keypoint.octave = static_cast<std::int16_t>(l);
    keypoint.angle_deg = orientation_deg(level_image, level.width_px, candidate.u, candidate.v);
    Descriptor descriptor;
    describe(level.width_px, candidate.u, candidate.v, keypoint.angle_deg, descriptor);
    if (!out.add(keypoint, descriptor)) {
      next_level_ = levels_;  // full: the remaining levels add nothing
      return true;
    }
  }
  return next_level_ >= levels_;
}

void FeatureExtractorOptions::declare_settings(SettingsScope scope) {
  scope.integer("max_features", max_features, "features", {1, 10000});
}

}  // namespace sae::algos
