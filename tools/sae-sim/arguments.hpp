#pragma once
// sae-sim's command line: the parsed arguments and the usage text.
#include <cstdint>
#include <string>
#include <vector>

#include "hal/support/status.hpp"
#include "platform/sim/stereo_renderer.hpp"

namespace sae::tools::sae_sim {

extern const char* const kUsage;

struct Arguments {
  std::string world;
  bool generate = false;
  std::uint64_t generate_seed = 1;
  std::uint64_t seed = 1;
  double drift = 1.0;
  double duration_s = 7200.0;
  std::string strategy = "sae";
  std::string config;
  std::vector<std::string> settings;
  std::string out = "out/sim";
  std::string save_map;
  std::string save_frames;
  sim::TextureAssignment textures = sim::TextureAssignment::automatic;
  std::string load_map;
  std::string record;
  std::uint64_t relocalise_poses = 0;
  std::uint64_t navigate_poses = 50;
  bool quiet = false;
  bool list_settings = false;
};

// Fills `a` from argv; an error names the argument. --help and --version print and exit.
Status parse_arguments(int argc, char** argv, Arguments& a);

}  // namespace sae::tools::sae_sim
