#include "tools/common/map_origin.hpp"

#include <cinttypes>
#include <cstdio>
#include <sstream>

#include "tools/common/version.hpp"

namespace sae::tools {

namespace {

std::string value_of(const std::string& text, const std::string& key) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line))
    if (line.compare(0, key.size() + 1, key + "=") == 0) return line.substr(key.size() + 1);
  return "(none)";
}

}  // namespace

std::uint64_t world_hash(const sim::World& world) {
  std::uint64_t h = 1469598103934665603ull;
  const auto add = [&h](const void* data, std::size_t n) {
    const auto* bytes = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ bytes[i]) * 1099511628211ull;
  };
  char header[160];
  std::snprintf(header, sizeof header, "%d %d %.17g %.17g %.17g", world.width, world.height,
                world.resolution_m, world.origin.x, world.origin.y);
  add(header, std::char_traits<char>::length(header));
  add(world.occupied.data(), world.occupied.size());
  return h;
}

std::string saved_map_origin(const sim::World& world, const std::string& world_name,
                             const engine::EngineOptions& options) {
  std::string settings;
  std::istringstream config(engine::config_text(options));
  std::string line;
  while (std::getline(config, line))
    if (line.rfind("map.", 0) == 0 || line.rfind("visual.stored_features ", 0) == 0)
      settings += (settings.empty() ? "" : "; ") + line;
  char hash[32];
  std::snprintf(hash, sizeof hash, "%016" PRIx64, world_hash(world));
  return "world=" + world_name + "\nworld_hash=" + hash + "\nbuild=" + version_text() +
         "\nsettings=" + settings + "\n";
}

Status check_saved_map_origin(const std::string& saved, const std::string& current,
                              const std::string& path) {
  if (saved.empty()) return Status::ok();
  const std::string saved_world = value_of(saved, "world");
  const std::string world = value_of(current, "world");
  if (value_of(saved, "world_hash") != value_of(current, "world_hash"))
    return Status::error(path + ": a map of world " + saved_world + " (raster " +
                         value_of(saved, "world_hash") + "), this run's world is " + world +
                         " (raster " + value_of(current, "world_hash") + ")");
  for (const char* key : {"build", "settings"})
    if (value_of(saved, key) != value_of(current, key))
      return Status::error(path + ": saved with " + key + " '" + value_of(saved, key) +
                           "', this run has '" + value_of(current, key) + "'");
  return Status::ok();
}

}  // namespace sae::tools
