#pragma once
// Procedural wall and furniture textures for the stereo renderer. A texture is a pure function of
// a face key (which vertical face line of the raster), the position along the face and the height
// above the floor, so features are fixed in the world: the left and right images and every later
// view of the same face see the same pattern.
#include <cstdint>

namespace sae::sim {

// How much visual structure a face carries (what the paper's view score reacts to).
enum class TextureClass : std::uint8_t {
  rich = 0,    // dense rectangles and blobs at two scales (posters, bookshelves, clutter)
  medium = 1,  // plain paint with a few framed pictures
  bare = 2,    // flat paint with a slight gradient (no corners)
};
const char* to_string(TextureClass texture_class);

// Stateless 64-bit mixer (SplitMix64 finaliser of a ^ rotated b): deterministic everywhere.
std::uint64_t hash_combine(std::uint64_t a, std::uint64_t b);
// Uniform in [0, 1) from a hash.
inline double hash_unit(std::uint64_t h) { return static_cast<double>(h >> 11) * 0x1.0p-53; }

// Albedo in [0, 1] of face `face_key` at `along_m` metres along the face and `height_m` above
// the floor.
float texture_albedo(TextureClass texture_class, std::uint64_t face_key, double along_m,
                     double height_m);

// The same function for one image column of one face: everything that depends on the position
// along the face is computed once, and the per-cell draws are cached while consecutive rows stay
// in the same texture cell (the renderer's inner loop). Gives bit-identical values.
class TextureSampler {
 public:
  TextureSampler(TextureClass texture_class, std::uint64_t face_key, double along_m);
  float albedo(double height_m);
  std::uint64_t face_key() const { return key_; }

 private:
  struct Layer {  // one grid of optional rectangles, at a fixed column of cells
    std::uint64_t key = 0;
    std::int64_t column = 0;
    double along_fraction = 0.0;
    double cell_height_m = 1.0;
    double probability = 0.0;
    std::int64_t cached_row = 0;
    bool cached = false;
    bool active = false;  // this cell has a rectangle that covers along_fraction
    double v0 = 0.0, v1 = 0.0;
    float tone = 0.0f;

    // The row of cells at `height_m` becomes the cached one, with the height's fraction within
    // it; true when it was not cached yet (its rectangle is to be drawn).
    bool enter_row(double height_m, double& row_fraction);
  };
  void init_layer(Layer& layer, std::uint64_t key, double cell_width_m, double cell_height_m,
                  double probability);
  bool sample(Layer& layer, double height_m, float& tone);
  float medium(double height_m);

  TextureClass class_;
  std::uint64_t key_;  // the face this texture belongs to
  double along_m_;
  Layer fine_, coarse_;
  float base_ = 0.0f;  // rich: panel tone; medium/bare: paint tone
  double slow_ = 0.0;  // bare: variation along the wall
};

}  // namespace sae::sim
