#include "tools/sae-sim/arguments.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "hal/support/number_text.hpp"
#include "tools/common/command_line.hpp"

namespace sae::tools::sae_sim {

const char* const kUsage =
    "usage: sae-sim [--world FILE | --generate SEED] [--seed N] [--drift SCALE] [--duration-s S]\n"
    "               [--strategy sae|fe|route|navigate] [--config FILE] [--set KEY=VALUE]... [--out "
    "DIR] "
    "[--quiet]\n"
    "       sae-sim --list-settings\n"
    "  --world FILE     ROS map_server YAML or HouseExpo JSON (default: the generated home, seed "
    "1)\n"
    "  --generate SEED  a procedurally generated home\n"
    "  --seed N         run seed: every random source of the simulation derives from it (default "
    "1)\n"
    "  --drift SCALE    multiplies every odometry and gyro noise (0 = perfect, 1 = default)\n"
    "  --duration-s S   simulated time limit (default 7200)\n"
    "  --out DIR        output folder (default out/sim)\n"
    "  --save-map FILE  write the finished map (grid, keyframes, pose graph, features) to FILE\n"
    "  --load-map FILE  start localised in a saved map and relocalise every keyframe against it\n"
    "  --save-frames DIR  write every stereo pair the engine reads (one per keyframe) as PNG\n"
    "  --textures KIND  wall textures: automatic (rooms of generated homes, else seeded per wall\n"
    "                   segment; default), seeded, rich, medium or bare everywhere\n"
    "  --relocalise-poses N  with --load-map: instead of exploring, set the robot down at N\n"
    "                   poses fixed by the world and count the relocalisations "
    "(relocalisation.png)\n"
    "  --strategy navigate  with --load-map: drive through the world's fixed poses (the\n"
    "                   relocalisation test's) on the saved map, relocalising every keyframe\n"
    "                   (guided by the predicted pose) and correcting the pose, then home\n"
    "                   (summary.json \"navigation\", relocalisation_heatmap.png)\n"
    "  --navigate-poses N  poses of --strategy navigate (default 50)\n"
    "  --record FILE    write every HAL read and each tick's end to a replay log (sae-replay)\n"
    "  --version        the version and the source tree it was built from\n"
    "Exit status: 0 the run ended and its outputs are written (whatever the mission's outcome),\n"
    "2 bad arguments or input (the message names the file and line, offset or key), 3 an output\n"
    "that cannot be written (checked before the run; outputs written before the error stay).\n";

namespace {

bool parse_u64(const char* text, std::uint64_t& out) {
  std::size_t v = 0;
  if (text == nullptr || !parse_count(text, v)) return false;
  out = v;
  return true;
}
bool parse_double(const char* text, double& out) {
  return text != nullptr && parse_real(text, out);
}

const NameFlag<Arguments> kNameFlags[] = {
    {"--world", "a file", &Arguments::world},
    {"--out", "a folder", &Arguments::out},
    {"--save-map", "a file", &Arguments::save_map},
    {"--save-frames", "a folder", &Arguments::save_frames},
    {"--load-map", "a file", &Arguments::load_map},
    {"--record", "a file", &Arguments::record},
    {"--config", "a file", &Arguments::config},
};
const SwitchFlag<Arguments> kSwitches[] = {
    {"--quiet", &Arguments::quiet},
    {"--list-settings", &Arguments::list_settings},
};

}  // namespace

Status parse_arguments(int argc, char** argv, Arguments& a) {
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    const auto need = [&](const char* what) -> const char* {
      if (i + 1 >= argc) return nullptr;
      (void)what;
      return argv[++i];
    };
    if (const auto* named = find_flag(kNameFlags, flag)) {
      if (Status s = take_flag_value(argc, argv, i, named->what, a.*named->field); !s) return s;
    } else if (const auto* on = find_flag(kSwitches, flag)) {
      a.*on->field = true;
    } else if (flag == "--generate") {
      if (!parse_u64(need("SEED"), a.generate_seed))
        return Status::error("--generate needs a non-negative whole number");
      a.generate = true;
    } else if (flag == "--seed") {
      if (!parse_u64(need("N"), a.seed))
        return Status::error("--seed needs a non-negative whole number");
    } else if (flag == "--drift") {
      if (!parse_double(need("SCALE"), a.drift) || a.drift < 0.0 || a.drift > 100.0)
        return Status::error("--drift needs a number in [0, 100]");
    } else if (flag == "--duration-s") {
      if (!parse_double(need("S"), a.duration_s) || a.duration_s <= 0.0 || a.duration_s > 1e6)
        return Status::error("--duration-s needs a number of seconds in (0, 1e6]");
    } else if (flag == "--strategy") {
      if (Status s = take_flag_value(argc, argv, i, "a name", a.strategy); !s) return s;
      if (a.strategy != "route" && a.strategy != "fe" && a.strategy != "sae" &&
          a.strategy != "navigate")
        return Status::error("--strategy '" + a.strategy +
                             "' is unknown (known: sae, fe, route, navigate)");
    } else if (flag == "--textures") {
      const char* v = need("KIND");
      const std::string kind = v ? v : "";
      if (kind == "automatic")
        a.textures = sim::TextureAssignment::automatic;
      else if (kind == "seeded")
        a.textures = sim::TextureAssignment::seeded;
      else if (kind == "rich")
        a.textures = sim::TextureAssignment::all_rich;
      else if (kind == "medium")
        a.textures = sim::TextureAssignment::all_medium;
      else if (kind == "bare")
        a.textures = sim::TextureAssignment::all_bare;
      else
        return Status::error("--textures needs automatic, seeded, rich, medium or bare");
    } else if (flag == "--relocalise-poses") {
      if (!parse_u64(need("N"), a.relocalise_poses) || a.relocalise_poses < 1 ||
          a.relocalise_poses > 10000)
        return Status::error("--relocalise-poses needs a pose count in [1, 10000]");
    } else if (flag == "--navigate-poses") {
      if (!parse_u64(need("N"), a.navigate_poses) || a.navigate_poses > 1000)
        return Status::error("--navigate-poses needs a pose count in [0, 1000]");
    } else if (flag == "--set") {
      const char* v = need("KEY=VALUE");
      if (!v || !std::strchr(v, '=')) return Status::error("--set needs KEY=VALUE");
      a.settings.push_back(v);
    } else {
      return answer_common_flag(flag, "sae-sim", kUsage);
    }
  }
  if (a.generate && !a.world.empty())
    return Status::error("give either --world or --generate, not both");
  if (!a.record.empty() && !a.load_map.empty())
    return Status::error(
        "--record cannot record a run with --load-map (the log does not hold the map)");
  if (a.strategy == "navigate" && a.load_map.empty())
    return Status::error("--strategy navigate needs --load-map (the map to navigate on)");
  if (a.strategy == "navigate" && a.relocalise_poses > 0)
    return Status::error("give either --strategy navigate or --relocalise-poses, not both");
  if (a.relocalise_poses > 0 && a.load_map.empty())
    return Status::error("--relocalise-poses needs --load-map (the map to relocalise in)");
  return Status::ok();
}

}  // namespace sae::tools::sae_sim
