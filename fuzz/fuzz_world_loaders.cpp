// Fuzzes the simulator's world loaders: the ROS map_server YAML + PGM pair (load_ros_map, which
// only takes paths: the harness writes both files to a scratch folder) and the HouseExpo JSON
// floor plan (parse_houseexpo, from memory). First byte: bit 0 selects the loader; for HouseExpo
// bits 1-2 the resolution (0.05, 0.1, 0.2 or 0.5 m). ROS: the bytes up to the first NUL are
// map.yaml, the rest map.pgm. abort() on any violated invariant: a refusal has a message naming
// the file; an accepted world validates, holds width * height cells of 0 or 1, starts on a free
// cell and has finite clearances.
//
// HouseExpo vertices may lie 1000 m apart, a floor plan of 4e8 cells at 5 cm: inputs whose
// numbers could span more than 4e6 cells are skipped here (the size cap of a legal but huge
// world is a loader matter, issue 18 item 3), so that each run stays within milliseconds.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "fuzz/fuzz_input.hpp"
#include "platform/sim/world.hpp"

using namespace sae;
using sae::fuzz::require;

namespace {

void check_world(const sim::World& w) {
  require(static_cast<bool>(w.validate()));
  require(w.width > 0 && w.height > 0);
  require(w.occupied.size() ==
          static_cast<std::size_t>(w.width) * static_cast<std::size_t>(w.height));
  for (std::uint8_t cell : w.occupied) require(cell == 0 || cell == 1);
  require(w.clearance_m.size() == w.occupied.size());
  for (float c : w.clearance_m) require(std::isfinite(c) && c >= 0.0f);
  require(std::isfinite(w.origin.x) && std::isfinite(w.origin.y));
  require(!w.occupied_at(w.start.position()));
}

// The largest magnitude of any number-like token in the text (strtod at each token start).
double largest_number(const std::string& text) {
  double largest = 0.0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (!(c == '-' || c == '+' || c == '.' || (c >= '0' && c <= '9'))) continue;
    char* end = nullptr;
    const double v = std::strtod(text.c_str() + i, &end);
    if (end == text.c_str() + i) continue;
    largest = std::max(largest, std::isfinite(v) ? std::abs(v) : 1e300);
    i = static_cast<std::size_t>(end - text.c_str()) - 1;
  }
  return largest;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::uint8_t mode = data[0];
  const std::string body(reinterpret_cast<const char*>(data + 1), size - 1);
  sim::World world;
  if ((mode & 1u) == 0) {
    const std::size_t nul = body.find('\0');
    const std::string yaml = body.substr(0, nul);
    const std::string pgm = nul == std::string::npos ? std::string() : body.substr(nul + 1);
    // Only the scratch folder's own files: an absolute or parent path could name any file of the
    // machine (a device, a huge file) and make the run depend on it.
    if (yaml.find('/') != std::string::npos) return 0;
    const std::string yaml_path = fuzz::write_scratch_file("map.yaml", yaml.data(), yaml.size());
    fuzz::write_scratch_file("map.pgm", pgm.data(), pgm.size());
    const Status s = sim::load_ros_map(yaml_path, world);
    if (!s) {
      require(s.message().find(fuzz::scratch_folder()) != std::string::npos);
      return 0;
    }
    check_world(world);
    require(world.resolution_m >= 0.001 && world.resolution_m <= 10.0);
    // One cell per pixel: the PGM's raster bounds the world.
    require(world.occupied.size() <= pgm.size());
  } else {
    const double resolutions[4] = {0.05, 0.1, 0.2, 0.5};
    const double resolution = resolutions[(mode >> 1) & 3u];
    const double span_cells = (2.0 * std::min(largest_number(body), 1000.0) + 1.0) / resolution;
    if (span_cells * span_cells > 4e6) return 0;
    const Status s = sim::parse_houseexpo(body, "fuzz-input.json", resolution, world);
    if (!s) {
      require(s.message().find("fuzz-input.json") != std::string::npos);
      return 0;
    }
    check_world(world);
    require(world.resolution_m == resolution);
  }
  return 0;
}
