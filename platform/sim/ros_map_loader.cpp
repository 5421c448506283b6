// The ROS map_server world loader: the YAML (the flat key: value subset map_server writes) and
// its PGM image (P2 or P5). Load-time code: allocation is fine here; every error names the file
// and the line (YAML) or byte offset (PGM).
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <map>
#include <sstream>
#include <string>

#include "hal/support/input_file.hpp"
#include "hal/support/number_text.hpp"
#include "platform/sim/world.hpp"
#include "platform/sim/world_loader_support.hpp"

namespace sae::sim {
namespace {

using loader_detail::choose_start_by_clearance;
using loader_detail::kMaxTextBytes;

// An image is at most kMaxWorldCells pixels of two bytes (P5 at maxval > 255) plus its header, or
// about four times that as P2 text.
constexpr std::uint64_t kMaxImageBytes = 8 * kMaxWorldCells + (1u << 20);

std::string directory_of(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return std::string();
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

bool parse_double(const std::string& text, double& value) { return parse_real(trim(text), value); }

struct YamlEntry {
  std::string value;
  int line = 0;
};

Status parse_map_yaml(const std::string& text, const std::string& path,
                      std::map<std::string, YamlEntry>& entries) {
  std::istringstream in(text);
  std::string raw;
  int line_number = 0;
  while (std::getline(in, raw)) {
    ++line_number;
    // Strip a comment that is not inside quotes.
    bool quoted = false;
    char quote = 0;
    std::string line;
    for (const char c : raw) {
      if (quoted) {
        if (c == quote) quoted = false;
      } else if (c == '"' || c == '\'') {
        quoted = true;
        quote = c;
      } else if (c == '#') {
        break;
      }
      line += c;
    }
    line = trim(line);
    if (line.empty() || line == "---") continue;
    const auto colon = line.find(':');
    if (colon == std::string::npos || colon == 0)
      return Status::error(path + ":" + std::to_string(line_number) +
                           ": expected 'key: value', got '" + line + "'");
    const std::string key = trim(line.substr(0, colon));
    std::string value = trim(line.substr(colon + 1));
    if (value.size() >= 2 && (value.front() == '"' || value.front() == '\'') &&
        value.back() == value.front())
      value = value.substr(1, value.size() - 2);
    if (entries.count(key))
      return Status::error(path + ":" + std::to_string(line_number) + ": duplicate key '" + key +
                           "' (first on line " + std::to_string(entries[key].line) + ")");
    // A misspelt key would otherwise leave its default in force without a word.
    static const char* const kKnown[] = {"image",           "resolution",  "origin", "negate",
                                         "occupied_thresh", "free_thresh", "mode"};
    if (std::find(std::begin(kKnown), std::end(kKnown), key) == std::end(kKnown))
      return Status::error(path + ":" + std::to_string(line_number) + ": unknown key '" + key +
                           "' (a map_server map has image, resolution, origin, negate, "
                           "occupied_thresh, free_thresh and mode)");
    entries[key] = {value, line_number};
  }
  return Status::ok();
}

Status yaml_number(const std::map<std::string, YamlEntry>& entries, const std::string& key,
                   const std::string& path, bool required, double fallback, double& value) {
  const auto it = entries.find(key);
  if (it == entries.end()) {
    if (required) return Status::error(path + ": missing key '" + key + "'");
    value = fallback;
    return Status::ok();
  }
  if (!parse_double(it->second.value, value))
    return Status::error(path + ":" + std::to_string(it->second.line) + ": key '" + key +
                         "': malformed number '" + it->second.value + "'");
  return Status::ok();
}

struct PgmImage {
  int width = 0, height = 0, max_value = 0;
  std::vector<int> pixels;  // row-major, row 0 = top (as stored)
};

// Reads one header token, skipping whitespace and '#' comments; records its byte offset.
bool pgm_token(const std::string& data, std::size_t& pos, std::string& token, std::size_t& offset) {
  while (pos < data.size()) {
    const char c = data[pos];
    if (c == '#') {
      while (pos < data.size() && data[pos] != '\n' && data[pos] != '\r') ++pos;
    } else if (c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f') {
      ++pos;
    } else {
      break;
    }
  }
  offset = pos;
  token.clear();
  while (pos < data.size()) {
    const char c = data[pos];
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f' || c == '#')
      break;
    token += c;
    ++pos;
  }
  return !token.empty();
}

bool parse_positive_int(const std::string& token, long long limit, int& value) {
  if (token.empty() || token.size() > 10 ||
      token.find_first_not_of("0123456789") != std::string::npos)
    return false;
  const long long v = std::stoll(token);
  if (v <= 0 || v > limit) return false;
  value = static_cast<int>(v);
  return true;
}

Status parse_pgm(const std::string& data, const std::string& path, PgmImage& image) {
  std::size_t pos = 0, offset = 0;
  std::string token;
  if (data.size() < 2 || data[0] != 'P' || (data[1] != '5' && data[1] != '2'))
    return Status::error(path + ": byte 0: bad magic (expected P5 or P2 PGM)");
  const bool binary = data[1] == '5';
  pos = 2;
  const char* fields[3] = {"width", "height", "maxval"};
  int values[3] = {0, 0, 0};
  const long long limits[3] = {100000, 100000, 65535};
  for (int i = 0; i < 3; ++i) {
    if (!pgm_token(data, pos, token, offset))
      return Status::error(path + ": byte " + std::to_string(offset) +
                           ": truncated header, missing " + fields[i]);
    if (!parse_positive_int(token, limits[i], values[i]))
      return Status::error(path + ": byte " + std::to_string(offset) + ": header field " +
                           fields[i] + " malformed or out of range: '" + token + "'");
  }
  image.width = values[0];
  image.height = values[1];
  image.max_value = values[2];
  if (static_cast<std::uint64_t>(image.width) * static_cast<std::uint64_t>(image.height) >
      kMaxWorldCells)
    return Status::error(path + ": image " + std::to_string(image.width) + " x " +
                         std::to_string(image.height) + " pixels is more than the " +
                         std::to_string(kMaxWorldCells) + " cells a world may have");
  const std::size_t count =
      static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height);
  // The raster's size is checked against the file before it is allocated: a 20-byte header
  // claiming 14000 x 14000 pixels must not cost 800 MB (found by fuzz_world_loaders).
  if (binary) {
    // Exactly one whitespace byte separates maxval from the raster.
    if (pos >= data.size())
      return Status::error(path + ": byte " + std::to_string(pos) + ": truncated data, no raster");
    ++pos;
    const std::size_t bytes_per_pixel = image.max_value < 256 ? 1 : 2;
    const std::size_t need = count * bytes_per_pixel;
    if (data.size() - pos < need)
      return Status::error(path + ": byte " + std::to_string(data.size()) +
                           ": truncated data, raster needs " + std::to_string(need) +
                           " bytes from byte " + std::to_string(pos) + ", file has " +
                           std::to_string(data.size() - pos));
    image.pixels.assign(count, 0);
    for (std::size_t i = 0; i < count; ++i) {
      int v = 0;
      if (bytes_per_pixel == 1) {
        v = static_cast<unsigned char>(data[pos + i]);
      } else {
        v = static_cast<unsigned char>(data[pos + 2 * i]) * 256 +
            static_cast<unsigned char>(data[pos + 2 * i + 1]);
      }
      if (v > image.max_value)
        return Status::error(path + ": byte " + std::to_string(pos + i * bytes_per_pixel) +
                             ": pixel value " + std::to_string(v) + " exceeds maxval " +
                             std::to_string(image.max_value));
      image.pixels[i] = v;
    }
    if (data.size() - pos > need)
      return Status::error(
          path + ": byte " + std::to_string(pos + need) + ": " +
          std::to_string(data.size() - pos - need) + " bytes after the raster (the header gives " +
          std::to_string(image.width) + " x " + std::to_string(image.height) + " pixels)");
  } else {
    // Each ASCII pixel takes a digit and a separator (the last one no separator).
    if ((data.size() - pos + 1) / 2 < count)
      return Status::error(path + ": byte " + std::to_string(data.size()) + ": truncated data, " +
                           std::to_string(count) + " ASCII pixels cannot fit in the " +
                           std::to_string(data.size() - pos) + " bytes from byte " +
                           std::to_string(pos));
    image.pixels.assign(count, 0);
    for (std::size_t i = 0; i < count; ++i) {
      if (!pgm_token(data, pos, token, offset))
        return Status::error(path + ": byte " + std::to_string(offset) +
                             ": truncated data, pixel " + std::to_string(i) + " of " +
                             std::to_string(count) + " missing");
      int v = 0;
      if (token == "0") {
        v = 0;
      } else if (!parse_positive_int(token, image.max_value, v)) {
        return Status::error(path + ": byte " + std::to_string(offset) + ": malformed pixel '" +
                             token + "'");
      }
      image.pixels[i] = v;
    }
    if (pgm_token(data, pos, token, offset))
      return Status::error(path + ": byte " + std::to_string(offset) + ": data '" +
                           token.substr(0, 16) + "' after the " + std::to_string(count) +
                           " pixels the header gives");
  }
  return Status::ok();
}

}  // namespace

Status load_ros_map(const std::string& yaml_path, World& out) {
  std::string text;
  Status read = read_input_file(yaml_path, kMaxTextBytes, text);
  if (!read) return read;
  std::map<std::string, YamlEntry> entries;
  Status status = parse_map_yaml(text, yaml_path, entries);
  if (!status) return status;

  const auto image_it = entries.find("image");
  if (image_it == entries.end() || image_it->second.value.empty())
    return Status::error(yaml_path + ": missing key 'image'");
  double resolution = 0, negate = 0, occupied_thresh = 0, free_thresh = 0;
  if (!(status = yaml_number(entries, "resolution", yaml_path, true, 0, resolution))) return status;
  if (!(status = yaml_number(entries, "negate", yaml_path, false, 0, negate))) return status;
  if (!(status = yaml_number(entries, "occupied_thresh", yaml_path, false, 0.65, occupied_thresh)))
    return status;
  if (!(status = yaml_number(entries, "free_thresh", yaml_path, false, 0.196, free_thresh)))
    return status;
  const int resolution_line = entries["resolution"].line;
  if (!(resolution >= 0.001 && resolution <= 10.0))
    return Status::error(yaml_path + ":" + std::to_string(resolution_line) + ": resolution " +
                         entries["resolution"].value + " m outside [0.001, 10] m");
  if (negate != 0.0 && negate != 1.0)
    return Status::error(yaml_path + ":" + std::to_string(entries["negate"].line) +
                         ": negate must be 0 or 1");
  if (!(free_thresh >= 0.0 && free_thresh <= occupied_thresh && occupied_thresh <= 1.0))
    return Status::error(yaml_path + ": thresholds must satisfy 0 <= free_thresh (" +
                         std::to_string(free_thresh) + ") <= occupied_thresh (" +
                         std::to_string(occupied_thresh) + ") <= 1");

  const auto origin_it = entries.find("origin");
  if (origin_it == entries.end()) return Status::error(yaml_path + ": missing key 'origin'");
  std::string origin_text = trim(origin_it->second.value);
  const std::string origin_where = yaml_path + ":" + std::to_string(origin_it->second.line);
  if (origin_text.size() < 2 || origin_text.front() != '[' || origin_text.back() != ']')
    return Status::error(origin_where + ": origin must be a list [x, y, yaw], got '" + origin_text +
                         "'");
  origin_text = origin_text.substr(1, origin_text.size() - 2);
  double origin[3] = {0, 0, 0};
  {
    std::istringstream parts(origin_text);
    std::string part;
    int n = 0;
    while (std::getline(parts, part, ',')) {
      if (n >= 3) return Status::error(origin_where + ": origin has more than 3 values");
      if (!parse_double(part, origin[n]))
        return Status::error(origin_where + ": origin value " + std::to_string(n) +
                             ": malformed number '" + trim(part) + "'");
      ++n;
    }
    if (n != 3)
      return Status::error(origin_where + ": origin needs 3 values [x, y, yaw], got " +
                           std::to_string(n));
  }
  if (std::abs(origin[2]) > 1e-9)
    return Status::error(origin_where + ": rotated map origins (yaw " + std::to_string(origin[2]) +
                         ") are not supported");

  std::string mode = "trinary";
  if (entries.count("mode")) mode = entries["mode"].value;
  if (mode != "trinary" && mode != "scale" && mode != "raw")
    return Status::error(yaml_path + ":" + std::to_string(entries["mode"].line) +
                         ": unknown mode '" + mode + "' (trinary, scale or raw)");

  std::string image_path = image_it->second.value;
  if (image_path.front() != '/') image_path = directory_of(yaml_path) + image_path;
  std::string data;
  read = read_input_file(image_path, kMaxImageBytes, data);
  if (!read)
    return read.with_context(yaml_path + ":" + std::to_string(image_it->second.line) + ": image");
  PgmImage image;
  if (!(status = parse_pgm(data, image_path, image))) return status;

  World world;
  const auto slash = yaml_path.find_last_of('/');
  world.name = slash == std::string::npos ? yaml_path : yaml_path.substr(slash + 1);
  world.resolution_m = resolution;
  world.width = image.width;
  world.height = image.height;
  world.origin = {origin[0], origin[1]};
  world.occupied.assign(static_cast<std::size_t>(image.width) * image.height, 1);
  const double max_value = image.max_value;
  for (int row = 0; row < image.height; ++row) {
    const int image_row = image.height - 1 - row;  // PGM row 0 is the top
    for (int column = 0; column < image.width; ++column) {
      const int v = image.pixels[static_cast<std::size_t>(image_row) * image.width + column];
      bool free = false;
      if (mode == "raw") {
        free = v <= 100 && v / 100.0 < free_thresh;
      } else {
        const double p = negate != 0.0 ? v / max_value : (max_value - v) / max_value;
        free = p < free_thresh;  // occupied and unknown both block the robot
      }
      world.occupied[world.index(column, row)] = free ? 0 : 1;
    }
  }
  world.compute_clearance();
  if (!choose_start_by_clearance(world)) return Status::error(yaml_path + ": map has no free cell");
  out = std::move(world);
  return Status::ok();
}

}  // namespace sae::sim
