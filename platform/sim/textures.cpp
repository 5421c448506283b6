#include "platform/sim/textures.hpp"

#include <cmath>

#include "hal/support/enum_name.hpp"

namespace sae::sim {

const char* to_string(TextureClass texture_class) {
  return enum_name(texture_class, {"rich", "medium", "bare"}, "unknown");
}

std::uint64_t hash_combine(std::uint64_t a, std::uint64_t b) {
  std::uint64_t z = a ^ ((b << 29) | (b >> 35)) ^ (b * 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

namespace {

std::uint64_t cell_hash(std::uint64_t key, std::int64_t i, std::int64_t j) {
  return hash_combine(hash_combine(key, static_cast<std::uint64_t>(i)),
                      static_cast<std::uint64_t>(j));
}

float paint_tone(std::uint64_t face_key) {
  return static_cast<float>(0.55 + 0.25 * hash_unit(hash_combine(face_key, 77)));
}

}  // namespace

float texture_albedo(TextureClass texture_class, std::uint64_t face_key, double along_m,
                     double height_m) {
  TextureSampler sampler(texture_class, face_key, along_m);
  return sampler.albedo(height_m);
}

TextureSampler::TextureSampler(TextureClass texture_class, std::uint64_t face_key, double along_m)
    : class_(texture_class), key_(face_key), along_m_(along_m) {
  switch (class_) {
    case TextureClass::rich: {
      // Small blobs (8 x 8 cm grid) over larger boxes (24 x 20 cm) over a panel tone (1.2 m).
      init_layer(fine_, hash_combine(face_key, 11), 0.08, 0.08, 0.45);
      init_layer(coarse_, hash_combine(face_key, 12), 0.24, 0.20, 0.85);
      const double panel = std::floor(along_m / 1.2);
      base_ = static_cast<float>(
          0.25 + 0.5 * hash_unit(cell_hash(face_key, static_cast<std::int64_t>(panel), 13)));
      break;
    }
    case TextureClass::medium:
      // A framed picture in about one of four 0.9 m x 0.8 m cells: a dark frame and a flat
      // inner tone, i.e. a handful of corners per picture.
      base_ = paint_tone(face_key);
      init_layer(coarse_, hash_combine(face_key, 21), 0.9, 0.8, 0.28);
      break;
    case TextureClass::bare:
    default:
      base_ = paint_tone(face_key);
      slow_ = 0.015 * std::sin(0.7 * along_m + 6.28 * hash_unit(face_key));
      break;
  }
}

void TextureSampler::init_layer(Layer& layer, std::uint64_t key, double cell_width_m,
                                double cell_height_m, double probability) {
  const double u = along_m_ / cell_width_m;
  const double cu = std::floor(u);
  layer.key = key;
  layer.column = static_cast<std::int64_t>(cu);
  layer.along_fraction = u - cu;
  layer.cell_height_m = cell_height_m;
  layer.probability = probability;
  layer.cached = false;
}

bool TextureSampler::Layer::enter_row(double height_m, double& row_fraction) {
  const double v = height_m / cell_height_m;
  const double cv = std::floor(v);
  row_fraction = v - cv;
  const std::int64_t row = static_cast<std::int64_t>(cv);
  if (cached && row == cached_row) return false;
  cached = true;
  cached_row = row;
  return true;
}

// One optional axis-aligned rectangle per grid cell. Rectangles keep a margin to the cell border
// so their corners are distinct (FAST needs corners, not touching edges).
bool TextureSampler::sample(Layer& layer, double height_m, float& tone) {
  double fv = 0.0;
  if (layer.enter_row(height_m, fv)) {
    layer.active = false;
    const std::uint64_t h = cell_hash(layer.key, layer.column, layer.cached_row);
    if (hash_unit(h) < layer.probability) {
      const std::uint64_t h2 = hash_combine(h, 1);
      const double u0 = 0.08 + 0.30 * hash_unit(h2);
      const double u1 = u0 + 0.25 + (0.92 - u0 - 0.25) * hash_unit(hash_combine(h2, 2));
      const double fu = layer.along_fraction;
      if (!(fu < u0 || fu > u1)) {
        layer.active = true;
        layer.v0 = 0.08 + 0.30 * hash_unit(hash_combine(h2, 3));
        layer.v1 = layer.v0 + 0.25 + (0.92 - layer.v0 - 0.25) * hash_unit(hash_combine(h2, 4));
        layer.tone = static_cast<float>(0.05 + 0.9 * hash_unit(hash_combine(h2, 5)));
      }
    }
  }
  if (!layer.active) return false;
  if (fv < layer.v0 || fv > layer.v1) return false;
  tone = layer.tone;
  return true;
}

float TextureSampler::medium(double height_m) {
  double fv = 0.0;
  if (coarse_.enter_row(height_m, fv)) {
    const std::uint64_t h = cell_hash(coarse_.key, coarse_.column, coarse_.cached_row);
    coarse_.active = hash_unit(h) < coarse_.probability;
    coarse_.tone = static_cast<float>(0.3 + 0.6 * hash_unit(hash_combine(h, 3)));
  }
  if (!coarse_.active) return base_;
  const double fu = coarse_.along_fraction;
  if (fu < 0.2 || fu > 0.8 || fv < 0.2 || fv > 0.8) return base_;
  if (fu < 0.26 || fu > 0.74 || fv < 0.26 || fv > 0.74) return 0.12f;
  return coarse_.tone;
}

float TextureSampler::albedo(double height_m) {
  switch (class_) {
    case TextureClass::rich: {
      float tone = 0.0f;
      if (sample(fine_, height_m, tone)) return tone;
      if (sample(coarse_, height_m, tone)) return tone;
      return base_;
    }
    case TextureClass::medium:
      return medium(height_m);
    case TextureClass::bare:
    default:
      // Slight vertical gradient (light from above) and a very slow variation along the wall.
      return static_cast<float>(base_ * (0.93 + 0.03 * height_m) + slow_);
  }
}

}  // namespace sae::sim
