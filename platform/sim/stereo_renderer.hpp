#pragma once
// Rectified grayscale stereo pairs rendered from a truth World, for the simulated StereoCamera.
// A column ray caster (Amanatides-Woo DDA on the raster, Wolfenstein style): every obstacle cell is
// a vertical extrusion with its own height, so a ray passes over low furniture and shows the
// taller structure behind. Heights come from the raster once at init(): a square morphological
// opening (opening_size_m) keeps thick blobs; a blob that is small and does not touch the raster
// border is furniture (height drawn per blob from the seed), everything else (thin walls, the
// outer margin, unknown space of loaded maps) is wall height. A thin wall that runs behind a piece
// of furniture flush against it stays wall height (see mark_walls_behind_furniture()).
//
// Faces carry procedural textures (textures.hpp) keyed by the face line and the hit position, so
// the pattern is fixed in the world. Texture classes: walls of generated homes by room (living
// room rich; kitchen and bedrooms medium; hallway and bathroom bare), walls of loaded maps by a
// seeded draw per face segment, furniture by a seeded draw per blob (rich or medium); an option
// forces one class everywhere. The floor and the ceiling are smooth shades (no features). Then
// contrast falls with range, the exposure scales the image, and every pixel gets sensor noise.
//
// Deterministic: the appearance is a function of the world (or options.appearance_seed), the
// sensor noise of the run seed given to init(); render() allocates nothing (pgm_directory aside,
// see below).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "hal/stereo_camera.hpp"
#include "hal/support/pose2.hpp"
#include "hal/support/random.hpp"
#include "hal/support/status.hpp"
#include "platform/sim/textures.hpp"
#include "platform/sim/world.hpp"

namespace sae::sim {

enum class TextureAssignment : std::uint8_t {
  automatic = 0,  // rooms of a generated home when present, else a seeded draw per face segment
  seeded = 1,     // seeded draw per face segment everywhere (ignore rooms)
  all_rich = 2,
  all_medium = 3,
  all_bare = 4,
};

struct StereoRendererOptions {
  double camera_height_m = 0.25;         // optical centres above the floor
  double wall_height_m = 2.4;            // walls reach the ceiling
  double furniture_min_height_m = 0.45;  // per-blob height draw, uniform in [min, max]
  double furniture_max_height_m = 1.0;
  double opening_size_m = 0.25;         // obstacles thinner than this are never furniture
  double furniture_max_extent_m = 3.0;  // larger blobs (bounding box side) are structure
  double furniture_max_area_m2 = 5.0;   // larger blobs are structure
  double max_wall_thickness_m = 0.15;   // thin walls behind furniture keep wall height
  double max_range_m = 15.0;            // rays stop here (the far end is drawn as fog)
  int rays_per_column = 4;            // horizontal supersampling (anti-aliasing, sub-pixel stereo)
  int max_layers_per_ray = 6;         // faces of increasing height remembered per ray
  double noise_sigma_dn = 2.0;        // per-pixel Gaussian sensor noise, grey levels
  double attenuation_length_m = 7.0;  // contrast falls as exp(-range / length)
  double fog_albedo = 0.45;           // what contrast falls towards
  TextureAssignment texture_assignment = TextureAssignment::automatic;
  double seeded_rich_probability = 0.35;    // per face segment (seeded assignment)
  double seeded_medium_probability = 0.35;  // the rest is bare
  double face_segment_m = 2.0;              // seeded classes are drawn per segment of a face line
  double furniture_rich_probability = 0.6;  // the rest of the furniture is medium
  // > 0: textures (not geometry) repeat with this period along world x, so two places look the
  // same. Only for tests of perceptual aliasing.
  double texture_period_x_m = 0.0;
  // Seed of the world's appearance (furniture, texture classes and patterns); 0: derived from the
  // world raster (world_appearance_seed), so it is the same for every run in that world.
  std::uint64_t appearance_seed = 0;
  // Non-empty: render() also writes <dir>/left_<n>.pgm and right_<n>.pgm (binary PGM). This is a
  // debugging aid that opens files (the C library allocates a FILE buffer).
  std::string pgm_directory;

  Status validate() const;
};

enum class RenderResult : std::uint8_t { rendered = 0, wrong_frame_size, not_initialised };

class StereoRenderer {
 public:
  // Copies the raster, derives cell heights and furniture classes, reserves all buffers.
  Status init(const World& world, const hal::StereoCameraInfo& camera,
              const StereoRendererOptions& options, std::uint64_t seed);
  static std::size_t bytes_required(const World& world, const hal::StereoCameraInfo& camera,
                                    const StereoRendererOptions& options);

  // Renders the pair seen from the left optical centre at `left_camera_pose` (world frame, yaw =
  // optical axis); the right camera is baseline_m to its right. `frame` must be allocated to the
  // camera size (frame.allocate(camera.intrinsics)). `exposure` (> 0, 1 = nominal) scales the
  // brightness before noise and clipping; it is stored in frame.exposure.
  RenderResult render(const Pose2& left_camera_pose, double exposure, hal::StereoFrame& frame);
  // One noiseless image from any optical centre (for tests), width*height bytes.
  RenderResult render_noiseless(const Pose2& camera_pose, std::uint8_t* image);

  // Truth, for tests: obstacle height (0 free) and whether a cell is furniture.
  double cell_height_m(int column, int row) const;
  bool is_furniture(int column, int row) const;
  std::size_t furniture_blobs() const { return furniture_blobs_; }
  // Texture class of the face hit by the ray through image column `column` from the camera pose
  // (first face), for tests; returns false when nothing is hit.
  bool first_face(const Pose2& camera_pose, double column_px, double& depth_m, double& height_m,
                  TextureClass& texture_class) const;
  const StereoRendererOptions& options() const { return options_; }
  std::uint32_t frames_rendered() const { return sequence_; }

 private:
  struct Layer {
    float depth_m;
    float height_m;
    float along_m;
    float shade;
    std::uint64_t face_key;
    TextureClass texture_class;
  };
  struct RoomClass {
    Point2 min;
    Point2 max;
    TextureClass texture_class;
  };
  void derive_heights(std::uint64_t seed);
  void mark_walls_behind_furniture(const std::vector<std::int32_t>& blob_of,
                                   const std::vector<int>& blob_bbox);
  int cast(const Point2& from, double dir_x, double dir_y, Layer* layers) const;
  TextureClass wall_class(const Point2& front, std::uint64_t face_key, double along_m) const;
  void render_image(const Pose2& camera_pose, float* accumulator) const;
  Status write_frames(const hal::StereoFrame& frame) const;

  StereoRendererOptions options_;
  hal::StereoCameraInfo camera_;
  bool initialised_ = false;
  World world_;                  // raster geometry only (occupied, origin, resolution, rooms)
  std::vector<float> height_m_;  // per cell, 0 free
  std::vector<std::uint8_t> furniture_class_;  // per cell, kNotFurniture for walls and free
  std::size_t furniture_blobs_ = 0;
  std::vector<RoomClass> room_classes_;
  std::uint64_t seed_ = 0;
  Random noise_random_;
  std::vector<float> noise_table_;     // N(0,1) samples, indexed per pixel by the noise stream
  std::vector<float> floor_albedo_;    // per image row: floor / ceiling shade where no face covers
  std::vector<float> accumulator_;     // width*height, one image
  mutable std::vector<Layer> layers_;  // max_layers_per_ray
  std::uint32_t sequence_ = 0;
};

// A hash of the world's raster: the default appearance seed.
std::uint64_t world_appearance_seed(const World& world);

// Writes a binary (P5) 8-bit PGM. Errors name the path.
Status write_pgm(const char* path, int width_px, int height_px, const std::uint8_t* pixels);

}  // namespace sae::sim
