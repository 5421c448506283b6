#include "algos/map_file/loaded_map.hpp"

#include <algorithm>
#include <cstring>

#include "algos/map_file/map_bytes.hpp"
#include "algos/map_file/section_framing.hpp"
#include "algos/map_file/sections.hpp"
#include "hal/support/byte_stream.hpp"

namespace sae::algos::map_file {

namespace {

using detail::MapBytes;
using detail::SectionReader;
using detail::tag_name;

// The most payload bytes a section may have and still be read within `caps` (its parser refuses
// a longer one, after reading no further than this): the window the file is read through.
std::size_t payload_limit(std::uint32_t tag, const LoadedMapCapacities& caps) {
  if (tag == kGridTag) return detail::kGridHeaderBytes + caps.max_grid_cells * sizeof(float);
  if (tag == kKeyframesTag) return 8 + caps.max_keyframes * detail::kKeyframeBytes;
  if (tag == kGraphTag)
    return 8 + 8 + 4 + caps.graph.max_nodes * detail::kNodeBytes +
           caps.graph.max_edges * detail::kEdgeBytes;
  return 4 + kMaxSavedMapOriginBytes;  // kOriginTag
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
    if (const Status s = detail::crc_of(bytes, start, payload_end, computed_crc); !s) return s;
    if (const Status s = bytes.window(payload_end, kSectionTrailerBytes, r); !s) return s;
    r.u32(stored_crc);
    if (stored_crc != computed_crc)
      return error_at(start, name + ": CRC mismatch (stored " + detail::hex32(stored_crc) +
                                 ", computed " + detail::hex32(computed_crc) +
                                 "): the file is corrupt");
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
        st = detail::read_features(bytes, s, caps, features, scratch);
      } else {
        st = s.window(bytes, payload_begin,
                      std::min(static_cast<std::size_t>(length), payload_limit(tag, caps)));
        if (st && tag == kGridTag) st = detail::read_grid(s, caps, grid);
        if (st && tag == kKeyframesTag) st = detail::read_keyframes(s, caps, version, keyframes);
        if (st && tag == kGraphTag) st = detail::read_graph(s, caps, version, graph);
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

}  // namespace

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

}  // namespace sae::algos::map_file
