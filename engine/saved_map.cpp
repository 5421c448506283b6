// The saved-map file format, writer and reader together, section by section (grid, keyframes,
// pose graph, features, origin), with the CRC and the windowed reader. Over 600 lines on
// purpose: one format in one file, so a change to a section's layout is made once on both sides.
#include "engine/saved_map.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <vector>

#include "algos/perception/feature_store_io.hpp"
#include "hal/core/byte_stream.hpp"
#include "hal/core/input_file.hpp"

namespace sae::engine {

namespace detail {

// The saved map's bytes as the loader reads them: a window at a time, at the file's offsets,
// either from bytes already in memory or from the file itself. Reading the file a window at a
// time holds at most one section other than the features (the grid's, a few MB) or one keyframe
// record beside the map it fills, instead of a copy of a file of tens of MB (issue 13: the
// --load-map run's peak memory). One loader over both keeps their messages identical.
class MapBytes {
 public:
  virtual ~MapBytes() = default;
  std::size_t size() const { return size_; }
  // Points `out` at bytes [offset, offset + count) (within size()), with the file's offsets. The
  // window stays valid until the next call.
  virtual Status window(std::size_t offset, std::size_t count, ByteReader& out) = 0;

 protected:
  std::size_t size_ = 0;
};

class MemoryBytes final : public MapBytes {
 public:
  MemoryBytes(const std::uint8_t* data, std::size_t size) : data_(data) { size_ = size; }
  Status window(std::size_t offset, std::size_t count, ByteReader& out) override {
    out = ByteReader(data_, offset + count, offset);
    return Status::ok();
  }

 private:
  const std::uint8_t* data_;
};

class FileBytes final : public MapBytes {
 public:
  FileBytes() = default;
  FileBytes(const FileBytes&) = delete;
  FileBytes& operator=(const FileBytes&) = delete;
  ~FileBytes() override {
    if (file_ != nullptr) std::fclose(file_);
  }

  // A regular file of at most kMaxSavedMapBytes (check_input_file), opened for reading.
  Status open(const std::string& path) {
    std::uint64_t size = 0;
    if (const Status s = check_input_file(path, kMaxSavedMapBytes, &size); !s) return s;
    file_ = std::fopen(path.c_str(), "rb");
    if (file_ == nullptr)
      return Status::error(path + ": cannot open for reading (" + std::strerror(errno) + ")");
    size_ = static_cast<std::size_t>(size);
    return Status::ok();
  }

  Status window(std::size_t offset, std::size_t count, ByteReader& out) override {
    if (buffer_.size() < count) buffer_.resize(count);
    // kMaxSavedMapBytes (1 GiB) fits a long on every target, 32-bit ones included.
    if (std::fseek(file_, static_cast<long>(offset), SEEK_SET) != 0)
      return Status::error("byte " + std::to_string(offset) + ": cannot seek (" +
                           std::strerror(errno) + ")");
    const std::size_t read = count > 0 ? std::fread(buffer_.data(), 1, count, file_) : 0;
    if (read != count) {
      if (std::ferror(file_) != 0)
        return Status::error("byte " + std::to_string(offset + read) + ": read error");
      return Status::error("byte " + std::to_string(offset + read) +
                           ": the file shrank while read (" + std::to_string(size_) +
                           " bytes expected)");
    }
    out = ByteReader::window(buffer_.data(), count, offset);
    return Status::ok();
  }

  // Whether the file now holds more than size() bytes (it grew while it was read).
  bool grew() {
    char extra = 0;
    return std::fseek(file_, static_cast<long>(size_), SEEK_SET) == 0 &&
           std::fread(&extra, 1, 1, file_) == 1;
  }

 private:
  std::FILE* file_ = nullptr;
  std::vector<std::uint8_t> buffer_;  // the current window
};

}  // namespace detail

namespace {

constexpr char kMagic[6] = {'S', 'A', 'E', 'M', 'A', 'P'};
constexpr std::size_t kFileHeaderBytes = 6 + 4 + 4;  // magic, version, section count
constexpr std::size_t kSectionHeaderBytes = 4 + 8;   // tag, payload length
constexpr std::size_t kSectionTrailerBytes = 4;      // CRC-32
constexpr std::size_t kGridHeaderBytes = 9 * 8 + 2 * 4 + 2 * 8;
constexpr std::size_t kKeyframeBytes = 4 + 8 + 1 + 3 * 8;
constexpr std::size_t kNodeBytes = 3 * 8 + 8 + 8 + 1;
constexpr std::size_t kEdgeBytes = 2 * 4 + 3 * 8 + 6 * 8 + 1;

constexpr std::uint32_t make_tag(char a, char b, char c, char d) {
  return static_cast<std::uint32_t>(static_cast<unsigned char>(a)) |
         static_cast<std::uint32_t>(static_cast<unsigned char>(b)) << 8 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(c)) << 16 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(d)) << 24;
}
constexpr std::uint32_t kGridTag = make_tag('G', 'R', 'I', 'D');
constexpr std::uint32_t kKeyframesTag = make_tag('K', 'E', 'Y', 'F');
constexpr std::uint32_t kGraphTag = make_tag('G', 'R', 'P', 'H');
constexpr std::uint32_t kFeaturesTag = make_tag('F', 'E', 'A', 'T');
constexpr std::uint32_t kOriginTag = make_tag('O', 'R', 'I', 'G');
// The required sections in file order.
constexpr std::array<std::uint32_t, 4> kSectionOrder = {kGridTag, kKeyframesTag, kGraphTag,
                                                        kFeaturesTag};

constexpr std::array<std::uint32_t, 256> make_crc_table() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t n = 0; n < 256; ++n) {
    std::uint32_t c = n;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    table[n] = c;
  }
  return table;
}
constexpr std::array<std::uint32_t, 256> kCrcTable = make_crc_table();

// "GRID", or the tag in hex when it is not four printable characters.
std::string tag_name(std::uint32_t tag) {
  std::string name;
  for (int i = 0; i < 4; ++i) {
    const char c = static_cast<char>((tag >> (8 * i)) & 0xFFu);
    if (c < 0x21 || c > 0x7E) {
      char hex[16];
      std::snprintf(hex, sizeof hex, "0x%08X", static_cast<unsigned>(tag));
      return hex;
    }
    name += c;
  }
  return name;
}

std::string hex32(std::uint32_t v) {
  char hex[16];
  std::snprintf(hex, sizeof hex, "0x%08X", static_cast<unsigned>(v));
  return hex;
}

bool finite_pose(const Pose2& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.yaw);
}

// --- writing ---------------------------------------------------------------------------------

// Starts a section; returns the offset of its header for end_section().
std::size_t begin_section(ByteWriter& w, std::uint32_t tag) {
  const std::size_t start = w.size();
  w.u32(tag);
  w.u64(0);  // payload length, patched by end_section()
  return start;
}

void end_section(ByteWriter& w, std::vector<std::uint8_t>& data, std::size_t start) {
  w.patch_u64(start + 4, w.size() - start - kSectionHeaderBytes);
  w.u32(crc32(data.data() + start, w.size() - start));
}

Status write_grid(const algos::OccupancyGrid& grid, ByteWriter& w) {
  if (grid.width() <= 0 || grid.height() <= 0)
    return Status::error("the occupancy grid is not reserved (no cells)");
  const algos::OccupancyOptions& o = grid.options();
  for (double v : {o.resolution_m, o.width_m, o.height_m, o.log_odds_hit, o.log_odds_miss,
                   o.log_odds_min, o.log_odds_max, o.free_threshold, o.occupied_threshold})
    w.f64(v);
  w.u32(static_cast<std::uint32_t>(grid.width()));
  w.u32(static_cast<std::uint32_t>(grid.height()));
  if (!std::isfinite(grid.origin().x) || !std::isfinite(grid.origin().y))
    return Status::error("the occupancy grid origin is not finite");
  w.f64(grid.origin().x);
  w.f64(grid.origin().y);
  for (std::size_t i = 0; i < grid.cell_count(); ++i) {
    const float v = grid.log_odds_at(i);
    if (!std::isfinite(v)) {
      const algos::CellIndex c = grid.cell_of_index(i);
      return Status::error("occupancy grid cell (" + std::to_string(c.x) + ", " +
                           std::to_string(c.y) + ") log odds is not finite");
    }
    w.f32(v);
  }
  return Status::ok();
}

Status write_keyframes(const algos::KeyframeStore& keyframes, ByteWriter& w) {
  w.u64(keyframes.size());
  for (std::size_t i = 0; i < keyframes.size(); ++i) {
    const algos::Keyframe& k = keyframes[i];
    if (!finite_pose(k.pose))
      return Status::error("keyframe " + std::to_string(i) + " (id " + std::to_string(k.id) +
                           ") pose is not finite");
    w.u32(k.id);
    w.i64(k.stamp_ns);
    w.u8(k.phase);
    w.f64(k.pose.x);
    w.f64(k.pose.y);
    w.f64(k.pose.yaw);
  }
  return Status::ok();
}

Status write_graph(const algos::slam::PoseGraph* graph, ByteWriter& w) {
  const std::size_t nodes = graph ? graph->node_count() : 0;
  const std::size_t edges = graph ? graph->edge_count() : 0;
  w.u64(nodes);
  w.u64(edges);
  w.i32(graph ? graph->anchor() : 0);
  for (std::size_t i = 0; i < nodes; ++i) {
    const algos::slam::PoseNode& n = graph->node(i);
    if (!finite_pose(n.pose))
      return Status::error("pose graph node " + std::to_string(i) + " pose is not finite");
    w.f64(n.pose.x);
    w.f64(n.pose.y);
    w.f64(n.pose.yaw);
    w.i64(n.timestamp_ns);
    w.i64(n.external_id);
    w.u8(n.phase);
  }
  for (std::size_t i = 0; i < edges; ++i) {
    const algos::slam::PoseEdge& e = graph->edge(i);
    w.i32(e.from);
    w.i32(e.to);
    w.f64(e.measurement.x);
    w.f64(e.measurement.y);
    w.f64(e.measurement.yaw);
    const Eigen::Matrix3d& m = e.information;
    for (double v : {m(0, 0), m(0, 1), m(0, 2), m(1, 1), m(1, 2), m(2, 2)}) w.f64(v);
    w.u8(static_cast<std::uint8_t>(e.kind));
  }
  return Status::ok();
}

Status write_features(const algos::FeatureStore* store, ByteWriter& w,
                      std::vector<std::uint8_t>& data) {
  const std::size_t keyframes = store ? store->size() : 0;
  w.u64(keyframes);
  std::size_t max_features = 0;
  for (std::size_t i = 0; i < keyframes; ++i)
    max_features = std::max(max_features, store->features(i).size());
  // Each record is read back as load_map() will read it, so that a map that saves also loads.
  algos::KeyframeFeatures check;
  check.reserve(max_features, algos::Keypoints::dropped);
  for (std::size_t i = 0; i < keyframes; ++i) {
    const std::size_t start = w.size();
    algos::write_keyframe_record(store->keyframe_id(i), store->features(i), w);
    ByteReader r(data.data(), data.size(), start);
    std::uint32_t id = 0;
    const Status read = algos::read_keyframe_record(r, "feature store slot " + std::to_string(i),
                                                    "the largest keyframe", id, check);
    if (!read) return Status::error(read.message().substr(read.message().find(": ") + 2));
  }
  return Status::ok();
}

// --- reading ---------------------------------------------------------------------------------

using detail::FileBytes;
using detail::MapBytes;
using detail::MemoryBytes;

// Reads one section's payload [begin, end) through windows of it; errors name the byte offset
// and the section. remaining() is the payload's, whatever the current window holds.
class SectionReader {
 public:
  SectionReader(std::size_t payload_begin, std::size_t payload_end, std::uint32_t tag)
      : in(nullptr, payload_begin, payload_begin), end_(payload_end), tag_(tag) {}

  Status window(MapBytes& bytes, std::size_t offset, std::size_t count) {
    return bytes.window(offset, count, in);
  }
  std::size_t remaining() const { return end_ - in.offset(); }
  Status error_at(std::size_t offset, const std::string& what) const {
    return Status::error("byte " + std::to_string(offset) + ": section " + tag_name(tag_) + ": " +
                         what);
  }
  Status error(const std::string& what) const { return error_at(in.offset(), what); }
  // The payload must hold exactly `bytes` more bytes.
  Status expect_remaining(std::size_t bytes, const std::string& what) const {
    if (remaining() == bytes) return Status::ok();
    return error(what + " need " + std::to_string(bytes) + " bytes, the section holds " +
                 std::to_string(remaining()));
  }
  std::string section() const { return "section " + tag_name(tag_); }

  ByteReader in;

 private:
  std::size_t end_;
  std::uint32_t tag_;
};

Status capacity_error(const SectionReader& s, std::size_t offset, std::uint64_t count,
                      const char* what, const char* capacity_name, std::size_t capacity) {
  return s.error_at(offset, std::to_string(count) + " " + what + " exceed the capacity " +
                                capacity_name + " (" + std::to_string(capacity) + ")");
}

Status read_grid(SectionReader& s, const LoadedMapCapacities& caps, algos::OccupancyGrid& grid) {
  if (s.remaining() < kGridHeaderBytes)
    return s.error("grid header needs " + std::to_string(kGridHeaderBytes) +
                   " bytes, the section holds " + std::to_string(s.remaining()));
  algos::OccupancyOptions o;
  for (double* v : {&o.resolution_m, &o.width_m, &o.height_m, &o.log_odds_hit, &o.log_odds_miss,
                    &o.log_odds_min, &o.log_odds_max, &o.free_threshold, &o.occupied_threshold})
    s.in.f64(*v);
  if (const Status valid = o.validate(); !valid)
    return s.error_at(s.in.offset() - 72, valid.message());
  std::uint32_t width = 0, height = 0;
  Point2 origin;
  const std::size_t size_offset = s.in.offset();
  s.in.u32(width);
  s.in.u32(height);
  s.in.f64(origin.x);
  s.in.f64(origin.y);
  if (width == 0 || height == 0)
    return s.error_at(size_offset, "grid of " + std::to_string(width) + " x " +
                                       std::to_string(height) + " cells has no cells");
  const std::uint64_t cells = std::uint64_t{width} * height;
  if (cells > caps.max_grid_cells)
    return s.error_at(size_offset, std::to_string(cells) + " cells (" + std::to_string(width) +
                                       " x " + std::to_string(height) +
                                       ") exceed the capacity max_grid_cells (" +
                                       std::to_string(caps.max_grid_cells) + ")");
  if (!std::isfinite(origin.x) || !std::isfinite(origin.y))
    return s.error_at(size_offset + 8, "grid origin is not finite");
  if (const Status st = s.expect_remaining(cells * 4, std::to_string(cells) + " cells"); !st)
    return st;
  // Within the reserved capacity (checked above), so the cell storage is reused, not regrown.
  if (const Status st = grid.reserve(o, static_cast<int>(width), static_cast<int>(height), origin);
      !st)
    return s.error_at(size_offset, st.message());
  for (std::size_t i = 0; i < cells; ++i) {
    float v = 0.0f;
    s.in.f32(v);
    const algos::CellIndex c = grid.cell_of_index(i);
    if (!std::isfinite(v))
      return s.error_at(s.in.offset() - 4, "cell (" + std::to_string(c.x) + ", " +
                                               std::to_string(c.y) + ") log odds is not finite");
    grid.set_log_odds(c, v);
  }
  return Status::ok();
}

// Format 2 wrote a phase byte no engine set: its keyframes and graph nodes are read as phase none
// (algos::KeyframePhase), whatever the byte.
std::uint8_t phase_of(std::uint32_t version, std::uint8_t stored) {
  return version < 3 ? static_cast<std::uint8_t>(algos::KeyframePhase::none) : stored;
}

Status read_keyframes(SectionReader& s, const LoadedMapCapacities& caps, std::uint32_t version,
                      FixedVector<MapKeyframe>& keyframes) {
  std::uint64_t count = 0;
  if (!s.in.u64(count)) return s.error("keyframe count truncated");
  if (count > caps.max_keyframes)
    return capacity_error(s, s.in.offset() - 8, count, "keyframes", "max_keyframes",
                          caps.max_keyframes);
  if (const Status st =
          s.expect_remaining(count * kKeyframeBytes, std::to_string(count) + " keyframes");
      !st)
    return st;
  for (std::uint64_t i = 0; i < count; ++i) {
    const std::size_t start = s.in.offset();
    MapKeyframe k;
    s.in.u32(k.id);
    s.in.i64(k.stamp_ns);
    s.in.u8(k.phase);
    s.in.f64(k.pose.x);
    s.in.f64(k.pose.y);
    s.in.f64(k.pose.yaw);
    if (!finite_pose(k.pose))
      return s.error_at(start, "keyframe " + std::to_string(i) + " (id " + std::to_string(k.id) +
                                   ") pose is not finite");
    if (version >= 3 && k.phase >= algos::kKeyframePhaseCount)
      return s.error_at(start + 12, "keyframe " + std::to_string(i) + " (id " +
                                        std::to_string(k.id) + ") phase " +
                                        std::to_string(k.phase) +
                                        " is not 0 (none), 1 (discovery) or 2 (refinement)");
    k.phase = phase_of(version, k.phase);
    keyframes.push_back(k);  // within capacity: count was checked
  }
  return Status::ok();
}

Status read_graph(SectionReader& s, const LoadedMapCapacities& caps, std::uint32_t version,
                  algos::slam::PoseGraph& graph) {
  std::uint64_t nodes = 0, edges = 0;
  std::int32_t anchor = 0;
  const std::size_t start = s.in.offset();
  if (!s.in.u64(nodes) || !s.in.u64(edges) || !s.in.i32(anchor))
    return s.error("graph header truncated");
  if (nodes > caps.graph.max_nodes)
    return capacity_error(s, start, nodes, "pose graph nodes", "graph.max_nodes",
                          caps.graph.max_nodes);
  if (edges > caps.graph.max_edges)
    return capacity_error(s, start + 8, edges, "pose graph edges", "graph.max_edges",
                          caps.graph.max_edges);
  if (const Status st = s.expect_remaining(
          nodes * kNodeBytes + edges * kEdgeBytes,
          std::to_string(nodes) + " nodes and " + std::to_string(edges) + " edges");
      !st)
    return st;
  for (std::uint64_t i = 0; i < nodes; ++i) {
    const std::size_t at = s.in.offset();
    Pose2 pose;
    std::int64_t timestamp_ns = 0, external_id = 0;
    std::uint8_t phase = 0;
    s.in.f64(pose.x);
    s.in.f64(pose.y);
    s.in.f64(pose.yaw);
    s.in.i64(timestamp_ns);
    s.in.i64(external_id);
    s.in.u8(phase);
    const algos::slam::GraphStatus added =
        graph.add_node(pose, timestamp_ns, phase_of(version, phase), nullptr, external_id);
    if (added != algos::slam::GraphStatus::ok)
      return s.error_at(at, "node " + std::to_string(i) + ": " + algos::slam::to_string(added));
    // add_node wraps the heading; the saved value is restored bit for bit.
    graph.set_pose(i, pose);
  }
  for (std::uint64_t i = 0; i < edges; ++i) {
    const std::size_t at = s.in.offset();
    std::int32_t from = 0, to = 0;
    Pose2 z;
    double v[6] = {};
    std::uint8_t kind = 0;
    s.in.i32(from);
    s.in.i32(to);
    s.in.f64(z.x);
    s.in.f64(z.y);
    s.in.f64(z.yaw);
    for (double& x : v) s.in.f64(x);
    s.in.u8(kind);
    if (kind > 2)
      return s.error_at(at + kEdgeBytes - 1,
                        "edge " + std::to_string(i) + ": kind " + std::to_string(kind) +
                            " is none of odometry (0), loop closure (1), scan match (2)");
    Eigen::Matrix3d information;
    information << v[0], v[1], v[2], v[1], v[3], v[4], v[2], v[4], v[5];
    const algos::slam::GraphStatus added =
        graph.add_edge(from, to, z, information, static_cast<algos::slam::EdgeKind>(kind));
    if (added != algos::slam::GraphStatus::ok)
      return s.error_at(at, "edge " + std::to_string(i) + " (" + std::to_string(from) + " -> " +
                                std::to_string(to) + "): " + algos::slam::to_string(added));
  }
  if (nodes > 0 || anchor != 0) {
    if (graph.set_anchor(anchor) != algos::slam::GraphStatus::ok)
      return s.error_at(start + 16, "anchor " + std::to_string(anchor) + " is not a node");
  }
  return Status::ok();
}

// Keyframe record by keyframe record: the features are most of a saved map's bytes, and a window
// of one record is all that is held of them. A record's window reaches as far as its feature
// count says (no further than the payload); a count above the capacity is refused after the
// record's header, so its window holds only that.
Status read_features(MapBytes& bytes, SectionReader& s, const LoadedMapCapacities& caps,
                     algos::FeatureStore& store, algos::KeyframeFeatures& scratch) {
  if (const Status st = s.window(bytes, s.in.offset(), std::min<std::size_t>(8, s.remaining()));
      !st)
    return st;
  std::uint64_t keyframes = 0;
  if (!s.in.u64(keyframes)) return s.error("keyframe count truncated");
  if (keyframes > caps.features.capacity_keyframes)
    return capacity_error(s, s.in.offset() - 8, keyframes, "keyframes with features",
                          "features.capacity_keyframes", caps.features.capacity_keyframes);
  for (std::uint64_t i = 0; i < keyframes; ++i) {
    const std::size_t at = s.in.offset();
    const std::size_t left = s.remaining();
    if (const Status st = s.window(bytes, at, std::min(algos::kKeyframeRecordHeaderBytes, left));
        !st)
      return st;
    std::uint32_t id = 0, count = 0;
    std::size_t record_bytes = algos::kKeyframeRecordHeaderBytes;
    if (s.in.u32(id) && s.in.u32(count) && count <= scratch.capacity())
      record_bytes += std::size_t{count} * algos::kFeatureRecordBytes;
    if (const Status st = s.window(bytes, at, std::min(record_bytes, left)); !st) return st;
    const Status read =
        algos::read_keyframe_record(s.in, s.section() + ": keyframe " + std::to_string(i),
                                    "the capacity features.max_features", id, scratch);
    if (!read) return read;
    if (store.add(id, scratch) != algos::StoreResult::stored)  // capacities match: cannot happen
      return s.error("keyframe " + std::to_string(i) + ": the feature store refused it");
  }
  if (s.remaining() != 0)
    return s.error(std::to_string(s.remaining()) + " bytes after the last keyframe record");
  return Status::ok();
}

// The most payload bytes a section may have and still be read within `caps` (its parser refuses
// a longer one, after reading no further than this): the window the file is read through.
std::size_t payload_limit(std::uint32_t tag, const LoadedMapCapacities& caps) {
  if (tag == kGridTag) return kGridHeaderBytes + caps.max_grid_cells * sizeof(float);
  if (tag == kKeyframesTag) return 8 + caps.max_keyframes * kKeyframeBytes;
  if (tag == kGraphTag)
    return 8 + 8 + 4 + caps.graph.max_nodes * kNodeBytes + caps.graph.max_edges * kEdgeBytes;
  return 4 + kMaxSavedMapOriginBytes;  // kOriginTag
}

// The CRC of bytes [begin, end), read through windows of 64 KiB.
Status crc_of(MapBytes& bytes, std::size_t begin, std::size_t end, std::uint32_t& crc) {
  constexpr std::size_t kWindowBytes = 65536;
  crc = 0;
  for (std::size_t at = begin; at < end;) {
    const std::size_t n = std::min(kWindowBytes, end - at);
    ByteReader r;
    if (const Status s = bytes.window(at, n, r); !s) return s;
    std::uint8_t piece[4096];
    for (std::size_t done = 0; done < n;) {
      const std::size_t m = std::min(sizeof piece, n - done);
      r.bytes(piece, m);
      crc = crc32(piece, m, crc);
      done += m;
    }
    at += n;
  }
  return Status::ok();
}

Status load_sections(MapBytes& bytes, const LoadedMapCapacities& caps, algos::OccupancyGrid& grid,
                     FixedVector<MapKeyframe>& keyframes, algos::slam::PoseGraph& graph,
                     algos::FeatureStore& features, algos::KeyframeFeatures& scratch,
                     std::string& origin) {
  bool origin_seen = false;
  const auto error_at = [](std::size_t offset, const std::string& what) {
    return Status::error("byte " + std::to_string(offset) + ": " + what);
  };
  const std::size_t size = bytes.size();
  ByteReader r;
  if (const Status s = bytes.window(0, std::min(size, kFileHeaderBytes), r); !s) return s;
  char magic[sizeof kMagic] = {};
  const std::size_t magic_bytes = size < sizeof kMagic ? size : sizeof kMagic;
  r.bytes(magic, magic_bytes);
  if (std::memcmp(magic, kMagic, magic_bytes) != 0)
    return error_at(0, "not a saved map (magic \"SAEMAP\" expected)");
  if (size < kFileHeaderBytes)
    return error_at(size, "truncated header (" + std::to_string(kFileHeaderBytes) +
                              " bytes needed, the file has " + std::to_string(size) + ")");
  std::uint32_t version = 0, sections = 0;
  r.u32(version);
  if (version != kSavedMapFormatVersion && version != kSavedMapOldestReadableVersion)
    return error_at(6, "format version " + std::to_string(version) + ", this build reads " +
                           std::to_string(kSavedMapOldestReadableVersion) + " and " +
                           std::to_string(kSavedMapFormatVersion));
  r.u32(sections);
  std::size_t next_required = 0;
  std::size_t start = kFileHeaderBytes;  // of the next section
  for (std::uint32_t i = 0; i < sections; ++i) {
    const std::size_t remaining = size - start;
    if (const Status s = bytes.window(start, std::min(remaining, kSectionHeaderBytes), r); !s)
      return s;
    std::uint32_t tag = 0;
    std::uint64_t length = 0;
    if (!r.u32(tag) || !r.u64(length))
      return error_at(start, "truncated: section " + std::to_string(i) + " of " +
                                 std::to_string(sections) + " needs a " +
                                 std::to_string(kSectionHeaderBytes) + "-byte header, " +
                                 std::to_string(remaining) + " bytes remain");
    const std::string name = "section " + tag_name(tag);
    const std::size_t payload_begin = start + kSectionHeaderBytes;
    const std::size_t after_header = size - payload_begin;
    if (length > after_header || after_header - length < kSectionTrailerBytes)
      return error_at(start, "truncated: " + name + " declares " + std::to_string(length) +
                                 " payload bytes and a 4-byte CRC, " +
                                 std::to_string(after_header) + " bytes remain");
    const std::size_t payload_end = payload_begin + static_cast<std::size_t>(length);
    std::uint32_t computed_crc = 0, stored_crc = 0;
    if (const Status s = crc_of(bytes, start, payload_end, computed_crc); !s) return s;
    if (const Status s = bytes.window(payload_end, kSectionTrailerBytes, r); !s) return s;
    r.u32(stored_crc);
    if (stored_crc != computed_crc)
      return error_at(start, name + ": CRC mismatch (stored " + hex32(stored_crc) + ", computed " +
                                 hex32(computed_crc) + "): the file is corrupt");
    const bool known =
        std::find(kSectionOrder.begin(), kSectionOrder.end(), tag) != kSectionOrder.end();
    SectionReader s(payload_begin, payload_end, tag);
    if (known) {
      if (next_required >= kSectionOrder.size() || tag != kSectionOrder[next_required])
        return error_at(start, name + " is repeated or out of order (expected " +
                                   (next_required < kSectionOrder.size()
                                        ? "section " + tag_name(kSectionOrder[next_required])
                                        : std::string("no more required sections")) +
                                   ")");
      ++next_required;
      Status st;
      if (tag == kFeaturesTag) {
        st = read_features(bytes, s, caps, features, scratch);
      } else {
        st = s.window(bytes, payload_begin,
                      std::min(static_cast<std::size_t>(length), payload_limit(tag, caps)));
        if (st && tag == kGridTag) st = read_grid(s, caps, grid);
        if (st && tag == kKeyframesTag) st = read_keyframes(s, caps, version, keyframes);
        if (st && tag == kGraphTag) st = read_graph(s, caps, version, graph);
      }
      if (!st) return st;
      if (s.remaining() != 0)
        return s.error(std::to_string(s.remaining()) + " unread bytes at the end");
    } else if (tag == kOriginTag) {
      if (origin_seen) return s.error("repeated");
      origin_seen = true;
      if (const Status st =
              s.window(bytes, payload_begin,
                       std::min(static_cast<std::size_t>(length), payload_limit(tag, caps)));
          !st)
        return st;
      std::uint32_t text_bytes = 0;
      if (!s.in.u32(text_bytes)) return s.error("truncated: no text length");
      if (text_bytes > kMaxSavedMapOriginBytes)
        return s.error("text of " + std::to_string(text_bytes) + " bytes, more than " +
                       std::to_string(kMaxSavedMapOriginBytes));
      if (const Status st = s.expect_remaining(text_bytes, "the origin text's"); !st) return st;
      origin.resize(text_bytes);
      if (text_bytes > 0) s.in.bytes(&origin[0], text_bytes);
    }
    start = payload_end + kSectionTrailerBytes;
  }
  if (next_required < kSectionOrder.size())
    return error_at(start, "section " + tag_name(kSectionOrder[next_required]) +
                               " is missing (the file has " + std::to_string(sections) +
                               " sections)");
  if (start != size)
    return error_at(start, std::to_string(size - start) + " trailing bytes after the last section");
  return Status::ok();
}

// The capacities the counts at the start of each section's payload ask for; see the header.
LoadedMapCapacities capacities_in(const EngineOptions& options, MapBytes& bytes) {
  LoadedMapCapacities c = loaded_map_capacities(options);
  // Only the counts at the start of each section's payload are read; load_map() checks the rest
  // (CRCs, order, values), and a count above the configured capacity keeps the capacity, so that
  // load_map() refuses the file with the message naming it.
  const std::size_t size = bytes.size();
  ByteReader r;
  char magic[sizeof kMagic] = {};
  if (size < kFileHeaderBytes || !bytes.window(0, kFileHeaderBytes, r) ||
      !r.bytes(magic, sizeof magic) || std::memcmp(magic, kMagic, sizeof kMagic) != 0)
    return c;
  std::uint32_t version = 0, sections = 0;
  r.u32(version);
  r.u32(sections);
  if (version != kSavedMapFormatVersion && version != kSavedMapOldestReadableVersion) return c;
  std::size_t start = kFileHeaderBytes;
  for (std::uint32_t i = 0; i < sections; ++i) {
    std::uint32_t tag = 0;
    std::uint64_t length = 0;
    if (!bytes.window(start, std::min(size - start, kSectionHeaderBytes), r) || !r.u32(tag) ||
        !r.u64(length) || length > size - start - kSectionHeaderBytes)
      return c;
    const std::size_t payload_begin = start + kSectionHeaderBytes;
    ByteReader payload;
    if (!bytes.window(payload_begin, std::min<std::size_t>(static_cast<std::size_t>(length), 16),
                      payload))
      return c;
    std::uint64_t first = 0, second = 0;
    if (payload.u64(first)) {
      if (tag == kKeyframesTag && first <= c.max_keyframes)
        c.max_keyframes = static_cast<std::size_t>(first);
      if (tag == kGraphTag && payload.u64(second) && first <= c.graph.max_nodes &&
          second <= c.graph.max_edges) {
        c.graph.max_nodes = std::max<std::size_t>(1, static_cast<std::size_t>(first));
        c.graph.max_edges = static_cast<std::size_t>(second);
      }
      if (tag == kFeaturesTag && first <= c.features.capacity_keyframes)
        c.features.capacity_keyframes = std::max<std::size_t>(1, static_cast<std::size_t>(first));
    }
    const std::size_t after = size - payload_begin - static_cast<std::size_t>(length);
    if (after < kSectionTrailerBytes) return c;
    start = payload_begin + static_cast<std::size_t>(length) + kSectionTrailerBytes;
  }
  return c;
}

}  // namespace

std::uint32_t crc32(const std::uint8_t* data, std::size_t size, std::uint32_t crc) {
  crc = ~crc;
  for (std::size_t i = 0; i < size; ++i) crc = kCrcTable[(crc ^ data[i]) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

Status LoadedMapCapacities::validate() const {
  ValidationReport report("loaded map");
  report.require(max_grid_cells >= 1 && max_grid_cells <= static_cast<std::size_t>(INT_MAX),
                 "max_grid_cells = " + std::to_string(max_grid_cells) + " cells is outside [1, " +
                     std::to_string(INT_MAX) + "]");
  report.require(max_keyframes <= 1000000, "max_keyframes = " + std::to_string(max_keyframes) +
                                               " keyframes is outside [0, 1000000]");
  if (const Status s = graph.validate(); !s) report.require(false, s.message());
  if (const Status s = features.validate(); !s) report.require(false, s.message());
  return report.status();
}

std::size_t LoadedMap::bytes_required(const LoadedMapCapacities& capacities) {
  return capacities.max_grid_cells * sizeof(float) +
         FixedVector<MapKeyframe>::bytes_for(capacities.max_keyframes) +
         algos::slam::PoseGraph::bytes_required(capacities.graph) +
         algos::FeatureStore::bytes_required(capacities.features) +
         algos::KeyframeFeatures::bytes_required(capacities.features.max_features,
                                                 algos::Keypoints::dropped);
}

Status LoadedMap::reserve(const LoadedMapCapacities& capacities) {
  if (const Status s = capacities.validate(); !s) return s;
  // The grid's geometry comes from the file; reserving it as one long row of the full capacity
  // sizes its storage, and a later reshape within that size reuses the storage.
  if (const Status s = grid_.reserve(algos::OccupancyOptions{},
                                     static_cast<int>(capacities.max_grid_cells), 1, Point2{});
      !s)
    return s;
  keyframes_.reserve_capacity(capacities.max_keyframes);
  if (const Status s = graph_.reserve(capacities.graph); !s) return s;
  if (const Status s = features_.reserve(capacities.features); !s) return s;
  scratch_.reserve(capacities.features.max_features, algos::Keypoints::dropped);
  capacities_ = capacities;
  reserved_ = true;
  loaded_ = false;
  return Status::ok();
}

void LoadedMap::clear() {
  grid_.clear();
  grid_.clear_dirty();
  keyframes_.clear();
  graph_.clear();
  features_.clear();
  scratch_.clear();
  origin_.clear();
  loaded_ = false;
}

Status save_map(const SavedMapView& map, const std::string& path, const std::string& origin) {
  const auto fail = [&](const Status& s) { return s.with_context(path + ": not saved"); };
  if (map.grid == nullptr) return fail(Status::error("no occupancy grid given"));
  if (map.keyframes == nullptr) return fail(Status::error("no keyframe store given"));
  std::vector<std::uint8_t> data;
  ByteWriter w(data);
  w.bytes(kMagic, sizeof kMagic);
  w.u32(kSavedMapFormatVersion);
  w.u32(static_cast<std::uint32_t>(kSectionOrder.size() + (origin.empty() ? 0 : 1)));
  std::size_t start = begin_section(w, kGridTag);
  if (const Status s = write_grid(*map.grid, w); !s) return fail(s);
  end_section(w, data, start);
  start = begin_section(w, kKeyframesTag);
  if (const Status s = write_keyframes(*map.keyframes, w); !s) return fail(s);
  end_section(w, data, start);
  start = begin_section(w, kGraphTag);
  if (const Status s = write_graph(map.graph, w); !s) return fail(s);
  end_section(w, data, start);
  start = begin_section(w, kFeaturesTag);
  if (const Status s = write_features(map.features, w, data); !s) return fail(s);
  end_section(w, data, start);
  if (!origin.empty()) {
    if (origin.size() > kMaxSavedMapOriginBytes)
      return fail(Status::error("origin text of " + std::to_string(origin.size()) +
                                " bytes, more than " + std::to_string(kMaxSavedMapOriginBytes)));
    start = begin_section(w, kOriginTag);
    w.u32(static_cast<std::uint32_t>(origin.size()));
    w.bytes(origin.data(), origin.size());
    end_section(w, data, start);
  }

  const std::string temporary = path + ".tmp";
  {
    std::ofstream file(temporary, std::ios::binary | std::ios::trunc);
    if (!file) return Status::error(temporary + ": cannot open for writing");
    file.write(reinterpret_cast<const char*>(data.data()),
               static_cast<std::streamsize>(data.size()));
    file.close();
    if (!file) {
      std::remove(temporary.c_str());
      return Status::error(temporary + ": write failed");
    }
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    std::remove(temporary.c_str());
    return Status::error(path + ": cannot replace with " + temporary);
  }
  return Status::ok();
}

Status LoadedMap::load_from(detail::MapBytes& bytes, const std::string& name) {
  clear();
  const Status s =
      load_sections(bytes, capacities_, grid_, keyframes_, graph_, features_, scratch_, origin_);
  if (!s) {
    clear();
    return s.with_context(name);
  }
  loaded_ = true;
  return Status::ok();
}

Status load_map_bytes(const std::uint8_t* data, std::size_t size, const std::string& name,
                      LoadedMap& out) {
  if (!out.reserved_)
    return Status::error(name + ": the loaded map storage is not reserved (call reserve())");
  detail::MemoryBytes bytes(data, size);
  return out.load_from(bytes, name);
}

Status load_map(const std::string& path, LoadedMap& out) {
  detail::FileBytes bytes;
  if (const Status s = bytes.open(path); !s) return s;
  if (!out.reserved_)
    return Status::error(path + ": the loaded map storage is not reserved (call reserve())");
  if (const Status s = out.load_from(bytes, path); !s) return s;
  if (bytes.grew()) {
    out.clear();
    return Status::error(path + ": the file grew while read (more than " +
                         std::to_string(bytes.size()) + " bytes)");
  }
  return Status::ok();
}

LoadedMapCapacities loaded_map_capacities(const EngineOptions& options) {
  LoadedMapCapacities c;
  c.max_grid_cells = algos::OccupancyGrid::bytes_required(options.map) / sizeof(float);
  c.max_keyframes = options.keyframes.capacity;
  c.graph.max_nodes = options.keyframes.capacity;
  c.graph.max_edges = options.slam.max_edges;
  c.features.capacity_keyframes = options.visual.store_capacity_keyframes;
  c.features.max_features = options.visual.stored_features;
  return c;
}

LoadedMapCapacities loaded_map_capacities(const EngineOptions& options, const std::uint8_t* data,
                                          std::size_t size) {
  MemoryBytes bytes(data, size);
  return capacities_in(options, bytes);
}

Status loaded_map_capacities(const EngineOptions& options, const std::string& path,
                             LoadedMapCapacities& out) {
  FileBytes bytes;
  if (const Status s = bytes.open(path); !s) return s;
  out = capacities_in(options, bytes);
  return Status::ok();
}

}  // namespace sae::engine
