#pragma once
// The simulated stereo camera as the perception, rendering and allocation tests set it up: the
// simulator's default camera, a generated home, and renderers of a generated home or of a
// rich-walled room.
#include <cstdint>
#include <stdexcept>
#include <string>

#include "platform/sim/sim_backend.hpp"
#include "platform/sim/stereo_renderer.hpp"
#include "platform/sim/world.hpp"

namespace sae::test {

// The simulator's default camera: 320 x 240 px, 70 degrees, 6 cm baseline.
inline hal::StereoCameraInfo default_camera() {
  return sim::stereo_camera_info(sim::StereoSimOptions{});
}

// Generated home `seed` with the default generator options; throws when it cannot be generated
// (the test fails with the message).
inline sim::World generated_home(std::uint64_t seed) {
  sim::World home;
  const Status s = sim::generate_home(seed, sim::HomeGeneratorOptions{}, home);
  if (!s) throw std::runtime_error("generated home " + std::to_string(seed) + ": " + s.message());
  return home;
}

// Sets `renderer` up with `camera` in a 10 m x 10 m room (5 cm cells, 10 cm walls) whose walls all
// have the rich texture, rendering with run seed `seed`.
inline Status init_rich_room(sim::StereoRenderer& renderer, const hal::StereoCameraInfo& camera,
                             std::uint64_t seed) {
  sim::StereoRendererOptions options;
  options.texture_assignment = sim::TextureAssignment::all_rich;
  return renderer.init(sim::make_rectangle_room(10.0, 10.0, 0.05, 0.1), camera, options, seed);
}

}  // namespace sae::test
