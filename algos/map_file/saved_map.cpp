#include "algos/map_file/saved_map.hpp"

#include <cstdio>
#include <fstream>
#include <vector>

#include "algos/map_file/section_framing.hpp"
#include "algos/map_file/sections.hpp"
#include "hal/support/byte_stream.hpp"

namespace sae::algos::map_file {

Status save_map(const SavedMapView& map, const std::string& path, const std::string& origin) {
  const auto fail = [&](const Status& s) { return s.with_context(path + ": not saved"); };
  if (map.grid == nullptr) return fail(Status::error("no occupancy grid given"));
  if (map.keyframes == nullptr) return fail(Status::error("no keyframe store given"));
  std::vector<std::uint8_t> data;
  ByteWriter w(data);
  w.bytes(kMagic, sizeof kMagic);
  w.u32(kSavedMapFormatVersion);
  w.u32(static_cast<std::uint32_t>(kSectionOrder.size() + (origin.empty() ? 0 : 1)));
  std::size_t start = detail::begin_section(w, kGridTag);
  if (const Status s = detail::write_grid(*map.grid, w); !s) return fail(s);
  detail::end_section(w, data, start);
  start = detail::begin_section(w, kKeyframesTag);
  if (const Status s = detail::write_keyframes(*map.keyframes, w); !s) return fail(s);
  detail::end_section(w, data, start);
  start = detail::begin_section(w, kGraphTag);
  if (const Status s = detail::write_graph(map.graph, w); !s) return fail(s);
  detail::end_section(w, data, start);
  start = detail::begin_section(w, kFeaturesTag);
  if (const Status s = detail::write_features(map.features, w, data); !s) return fail(s);
  detail::end_section(w, data, start);
  if (!origin.empty()) {
    if (origin.size() > kMaxSavedMapOriginBytes)
      return fail(Status::error("origin text of " + std::to_string(origin.size()) +
                                " bytes, more than " + std::to_string(kMaxSavedMapOriginBytes)));
    start = detail::begin_section(w, kOriginTag);
    w.u32(static_cast<std::uint32_t>(origin.size()));
    w.bytes(origin.data(), origin.size());
    detail::end_section(w, data, start);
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

}  // namespace sae::algos::map_file
