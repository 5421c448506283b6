// World loaders: ROS map_server maps (YAML + PGM) and HouseExpo JSON floor plans. Load-time code:
// allocation is fine here; every error names the file and the line (text) or byte offset (PGM).
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>

#include "hal/core/input_file.hpp"
#include "platform/sim/world.hpp"

namespace sae::sim {
namespace {

// Map text files are small; an image is at most kMaxWorldCells pixels of two bytes (P5 at
// maxval > 255) plus its header, or about four times that as P2 text.
constexpr std::uint64_t kMaxTextBytes = 64u << 20;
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

bool parse_double(const std::string& text, double& value) {
  const std::string t = trim(text);
  if (t.empty()) return false;
  char* end = nullptr;
  errno = 0;
  value = std::strtod(t.c_str(), &end);
  return errno == 0 && end == t.c_str() + t.size() && std::isfinite(value);
}

// Selects the world start: the free cell with the largest clearance (first in row-major order on
// ties), facing +x. Needs clearance_m.
bool choose_start_by_clearance(World& world) {
  std::size_t best = 0;
  float best_clearance = 0.0f;
  for (std::size_t i = 0; i < world.clearance_m.size(); ++i) {
    if (world.clearance_m[i] > best_clearance) {
      best_clearance = world.clearance_m[i];
      best = i;
    }
  }
  if (best_clearance <= 0.0f) return false;
  const int row = static_cast<int>(best / static_cast<std::size_t>(world.width));
  const int column = static_cast<int>(best % static_cast<std::size_t>(world.width));
  const Point2 c = world.center_of(column, row);
  world.start = {c.x, c.y, 0.0};
  return true;
}

// ---------------------------------------------------------------------------------------------
// ROS map_server YAML (the flat key: value subset map_server writes).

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

// -----------------------------------------------------------------------------------------------
// Strict JSON (RFC 8259) with positions, enough for HouseExpo files.
namespace {

struct JsonValue {
  enum class Type { null, boolean, number, string, array, object } type = Type::null;
  bool boolean = false;
  double number = 0.0;
  std::string string;
  std::vector<JsonValue> items;                            // array
  std::vector<std::pair<std::string, JsonValue>> members;  // object (in file order)
  int line = 0, column = 0;
  const JsonValue* find(const std::string& key) const {
    for (const auto& m : members)
      if (m.first == key) return &m.second;
    return nullptr;
  }
};

class JsonParser {
 public:
  JsonParser(const std::string& text, const std::string& source) : text_(text), source_(source) {}

  Status parse(JsonValue& root) {
    skip_space();
    Status s = value(root, 0);
    if (!s) return s;
    skip_space();
    if (pos_ != text_.size()) return error("unexpected trailing characters");
    return Status::ok();
  }

 private:
  Status error(const std::string& what) const {
    return Status::error(source_ + ":" + std::to_string(line_) + ":" + std::to_string(column_) +
                         ": " + what);
  }
  bool at_end() const { return pos_ >= text_.size(); }
  char peek() const { return at_end() ? '\0' : text_[pos_]; }
  void advance() {
    if (at_end()) return;
    if (text_[pos_] == '\n') {
      ++line_;
      column_ = 1;
    } else {
      ++column_;
    }
    ++pos_;
  }
  void skip_space() {
    while (!at_end() && (peek() == ' ' || peek() == '\t' || peek() == '\n' || peek() == '\r'))
      advance();
  }
  bool literal(const char* word) {
    const std::string w(word);
    if (text_.compare(pos_, w.size(), w) != 0) return false;
    for (std::size_t i = 0; i < w.size(); ++i) advance();
    return true;
  }

  Status value(JsonValue& out, int depth) {
    if (depth > 64) return error("nesting deeper than 64");
    out.line = line_;
    out.column = column_;
    if (at_end()) return error("unexpected end of input, expected a value");
    const char c = peek();
    if (c == '{') return object(out, depth);
    if (c == '[') return array(out, depth);
    if (c == '"') {
      out.type = JsonValue::Type::string;
      return string(out.string);
    }
    if (c == '-' || (c >= '0' && c <= '9')) return number(out);
    if (literal("true")) {
      out.type = JsonValue::Type::boolean;
      out.boolean = true;
      return Status::ok();
    }
    if (literal("false")) {
      out.type = JsonValue::Type::boolean;
      return Status::ok();
    }
    if (literal("null")) return Status::ok();
    return error(std::string("unexpected character '") + c + "'");
  }

  Status object(JsonValue& out, int depth) {
    out.type = JsonValue::Type::object;
    advance();  // {
    skip_space();
    if (peek() == '}') {
      advance();
      return Status::ok();
    }
    while (true) {
      skip_space();
      if (peek() != '"') return error("expected a string key");
      std::string key;
      Status s = string(key);
      if (!s) return s;
      skip_space();
      if (peek() != ':') return error("expected ':' after key \"" + key + "\"");
      advance();
      skip_space();
      JsonValue member;
      if (!(s = value(member, depth + 1))) return s;
      for (const auto& m : out.members)
        if (m.first == key) return error("duplicate key \"" + key + "\"");
      out.members.emplace_back(key, std::move(member));
      skip_space();
      if (peek() == ',') {
        advance();
        continue;
      }
      if (peek() == '}') {
        advance();
        return Status::ok();
      }
      return error("expected ',' or '}' in object");
    }
  }

  Status array(JsonValue& out, int depth) {
    out.type = JsonValue::Type::array;
    advance();  // [
    skip_space();
    if (peek() == ']') {
      advance();
      return Status::ok();
    }
    while (true) {
      skip_space();
      JsonValue item;
      Status s = value(item, depth + 1);
      if (!s) return s;
      out.items.push_back(std::move(item));
      skip_space();
      if (peek() == ',') {
        advance();
        continue;
      }
      if (peek() == ']') {
        advance();
        return Status::ok();
      }
      return error("expected ',' or ']' in array");
    }
  }

  Status string(std::string& out) {
    advance();  // opening quote
    out.clear();
    while (true) {
      if (at_end()) return error("unterminated string");
      const char c = peek();
      if (c == '"') {
        advance();
        return Status::ok();
      }
      if (static_cast<unsigned char>(c) < 0x20) return error("control character in string");
      if (c == '\\') {
        advance();
        const char e = peek();
        switch (e) {
          case '"':
            out += '"';
            break;
          case '\\':
            out += '\\';
            break;
          case '/':
            out += '/';
            break;
          case 'b':
            out += '\b';
            break;
          case 'f':
            out += '\f';
            break;
          case 'n':
            out += '\n';
            break;
          case 'r':
            out += '\r';
            break;
          case 't':
            out += '\t';
            break;
          case 'u': {
            for (int i = 0; i < 4; ++i) {
              advance();
              const char h = peek();
              if (!std::isxdigit(static_cast<unsigned char>(h))) return error("bad \\u escape");
            }
            out += '?';  // names only; code points are not needed
            break;
          }
          default:
            return error("bad escape in string");
        }
        advance();
        continue;
      }
      out += c;
      advance();
    }
  }

  Status number(JsonValue& out) {
    const std::size_t start = pos_;
    if (peek() == '-') advance();
    if (peek() == '0') {
      advance();
    } else if (peek() >= '1' && peek() <= '9') {
      while (peek() >= '0' && peek() <= '9') advance();
    } else {
      return error("malformed number");
    }
    if (peek() == '.') {
      advance();
      if (!(peek() >= '0' && peek() <= '9'))
        return error("malformed number: digit expected after '.'");
      while (peek() >= '0' && peek() <= '9') advance();
    }
    if (peek() == 'e' || peek() == 'E') {
      advance();
      if (peek() == '+' || peek() == '-') advance();
      if (!(peek() >= '0' && peek() <= '9'))
        return error("malformed number: exponent digits expected");
      while (peek() >= '0' && peek() <= '9') advance();
    }
    const std::string token = text_.substr(start, pos_ - start);
    out.type = JsonValue::Type::number;
    out.number = std::strtod(token.c_str(), nullptr);
    if (!std::isfinite(out.number)) return error("number out of range '" + token + "'");
    return Status::ok();
  }

  const std::string& text_;
  std::string source_;
  std::size_t pos_ = 0;
  int line_ = 1, column_ = 1;
};

std::string where(const std::string& source, const JsonValue& v) {
  return source + ":" + std::to_string(v.line) + ":" + std::to_string(v.column);
}

}  // namespace

Status parse_houseexpo(const std::string& text, const std::string& source_name, double resolution_m,
                       World& out) {
  if (!(resolution_m >= 0.001 && resolution_m <= 1.0))
    return Status::error(source_name + ": resolution_m " + std::to_string(resolution_m) +
                         " outside [0.001, 1] m");
  JsonValue root;
  JsonParser parser(text, source_name);
  Status status = parser.parse(root);
  if (!status) return status;
  if (root.type != JsonValue::Type::object)
    return Status::error(where(source_name, root) + ": top level must be an object");
  const JsonValue* verts = root.find("verts");
  if (verts == nullptr) return Status::error(source_name + ": missing key \"verts\"");
  if (verts->type != JsonValue::Type::array)
    return Status::error(where(source_name, *verts) + ": \"verts\" must be an array");
  if (verts->items.size() < 3)
    return Status::error(where(source_name, *verts) + ": \"verts\" needs at least 3 vertices");
  std::vector<Point2> polygon;
  for (const auto& v : verts->items) {
    if (v.type != JsonValue::Type::array || v.items.size() != 2 ||
        v.items[0].type != JsonValue::Type::number || v.items[1].type != JsonValue::Type::number)
      return Status::error(where(source_name, v) + ": vertex must be [x, y] numbers in metres");
    if (std::abs(v.items[0].number) > 1000.0 || std::abs(v.items[1].number) > 1000.0)
      return Status::error(where(source_name, v) + ": vertex beyond 1000 m");
    polygon.push_back({v.items[0].number, v.items[1].number});
  }
  std::string id = "houseexpo";
  if (const JsonValue* id_value = root.find("id")) {
    if (id_value->type != JsonValue::Type::string)
      return Status::error(where(source_name, *id_value) + ": \"id\" must be a string");
    id = id_value->string;
  }
  if (const JsonValue* room_num = root.find("room_num")) {
    if (room_num->type != JsonValue::Type::number || room_num->number < 0)
      return Status::error(where(source_name, *room_num) + ": \"room_num\" must be a number >= 0");
  }
  if (const JsonValue* bbox = root.find("bbox")) {
    const JsonValue* lo = bbox->type == JsonValue::Type::object ? bbox->find("min") : nullptr;
    const JsonValue* hi = bbox->type == JsonValue::Type::object ? bbox->find("max") : nullptr;
    const auto is_pair = [](const JsonValue* p) {
      return p != nullptr && p->type == JsonValue::Type::array && p->items.size() == 2 &&
             p->items[0].type == JsonValue::Type::number &&
             p->items[1].type == JsonValue::Type::number;
    };
    if (!is_pair(lo) || !is_pair(hi))
      return Status::error(where(source_name, *bbox) +
                           ": \"bbox\" must be {\"min\": [x, y], \"max\": [x, y]}");
  }

  double min_x = polygon[0].x, max_x = min_x, min_y = polygon[0].y, max_y = min_y;
  for (const auto& p : polygon) {
    min_x = std::min(min_x, p.x);
    max_x = std::max(max_x, p.x);
    min_y = std::min(min_y, p.y);
    max_y = std::max(max_y, p.y);
  }
  if (max_x - min_x < 4 * resolution_m || max_y - min_y < 4 * resolution_m)
    return Status::error(where(source_name, *verts) +
                         ": polygon is degenerate (smaller than 4 cells)");
  const double margin = 0.5;
  const double cells = std::ceil((max_x - min_x + 2 * margin) / resolution_m) *
                       std::ceil((max_y - min_y + 2 * margin) / resolution_m);
  if (cells > static_cast<double>(kMaxWorldCells))
    return Status::error(where(source_name, *verts) + ": the floor plan spans " +
                         std::to_string(max_x - min_x) + " m x " + std::to_string(max_y - min_y) +
                         " m, " + std::to_string(static_cast<std::uint64_t>(cells)) + " cells at " +
                         std::to_string(resolution_m) + " m: more than the " +
                         std::to_string(kMaxWorldCells) + " cells a world may have");
  World world;
  world.name = id;
  world.resolution_m = resolution_m;
  world.origin = {min_x - margin, min_y - margin};
  world.width = static_cast<int>(std::ceil((max_x - min_x + 2 * margin) / resolution_m));
  world.height = static_cast<int>(std::ceil((max_y - min_y + 2 * margin) / resolution_m));
  world.occupied.assign(static_cast<std::size_t>(world.width) * world.height, 1);
  // Even-odd scanline fill at cell centres.
  std::vector<double> crossings;
  for (int row = 0; row < world.height; ++row) {
    const double y = world.origin.y + (row + 0.5) * resolution_m;
    crossings.clear();
    for (std::size_t i = 0; i < polygon.size(); ++i) {
      const Point2& a = polygon[i];
      const Point2& b = polygon[(i + 1) % polygon.size()];
      if ((a.y <= y && b.y > y) || (b.y <= y && a.y > y))
        crossings.push_back(a.x + (y - a.y) * (b.x - a.x) / (b.y - a.y));
    }
    std::sort(crossings.begin(), crossings.end());
    for (std::size_t i = 0; i + 1 < crossings.size(); i += 2) {
      const int c0 =
          static_cast<int>(std::ceil((crossings[i] - world.origin.x) / resolution_m - 0.5));
      const int c1 =
          static_cast<int>(std::floor((crossings[i + 1] - world.origin.x) / resolution_m - 0.5));
      for (int column = std::max(0, c0); column <= std::min(world.width - 1, c1); ++column)
        world.occupied[world.index(column, row)] = 0;
    }
  }
  world.compute_clearance();
  if (!choose_start_by_clearance(world))
    return Status::error(source_name + ": floor plan has no free cell at " +
                         std::to_string(resolution_m) + " m");
  out = std::move(world);
  return Status::ok();
}

Status load_houseexpo(const std::string& json_path, double resolution_m, World& out) {
  std::string text;
  const Status read = read_input_file(json_path, kMaxTextBytes, text);
  if (!read) return read;
  return parse_houseexpo(text, json_path, resolution_m, out);
}

}  // namespace sae::sim
