// The saved-map file: round trip, layout, and every refusal (missing, not a map, other version,
// truncated at every length, any flipped byte, capacities, non-finite values).
#include <zlib.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "algos/map_file/crc32.hpp"
#include "algos/map_file/loaded_map.hpp"
#include "algos/map_file/saved_map.hpp"
#include "engine/loaded_map_capacities.hpp"
#include "hal/support/random.hpp"
#include "tests/support.hpp"

using namespace sae;
namespace map_file = sae::algos::map_file;
using map_file::LoadedMap;
using map_file::LoadedMapCapacities;

namespace {

std::vector<std::uint8_t> read_all(const std::string& path) {
  std::vector<std::uint8_t> data;
  std::FILE* f = std::fopen(path.c_str(), "rb");
  REQUIRE(f != nullptr);
  int c;
  while ((c = std::fgetc(f)) != EOF) data.push_back(static_cast<std::uint8_t>(c));
  std::fclose(f);
  return data;
}

void write_all(const std::string& path, const std::vector<std::uint8_t>& data) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  REQUIRE(f != nullptr);
  if (!data.empty()) REQUIRE(std::fwrite(data.data(), 1, data.size(), f) == data.size());
  std::fclose(f);
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

std::uint32_t get_u32(const std::vector<std::uint8_t>& d, std::size_t at) {
  return static_cast<std::uint32_t>(d[at]) | static_cast<std::uint32_t>(d[at + 1]) << 8 |
         static_cast<std::uint32_t>(d[at + 2]) << 16 | static_cast<std::uint32_t>(d[at + 3]) << 24;
}
std::uint64_t get_u64(const std::vector<std::uint8_t>& d, std::size_t at) {
  return static_cast<std::uint64_t>(get_u32(d, at)) | static_cast<std::uint64_t>(get_u32(d, at + 4))
                                                          << 32;
}
void put_u32(std::vector<std::uint8_t>& d, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) d[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void put_f32(std::vector<std::uint8_t>& d, std::size_t at, float v) {
  std::uint32_t bits = 0;
  std::memcpy(&bits, &v, 4);
  put_u32(d, at, bits);
}
void put_f64(std::vector<std::uint8_t>& d, std::size_t at, double v) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &v, 8);
  put_u32(d, at, static_cast<std::uint32_t>(bits));
  put_u32(d, at + 4, static_cast<std::uint32_t>(bits >> 32));
}

// Where a section sits in a file, found by walking the layout of the format description (not
// through the library's reader).
struct SectionSpan {
  std::string tag;
  std::size_t start = 0;                                    // tag
  std::size_t payload = 0;                                  // first payload byte
  std::size_t length = 0;                                   // payload bytes
  std::size_t end() const { return payload + length + 4; }  // after the CRC
};
std::vector<SectionSpan> sections_of(const std::vector<std::uint8_t>& d) {
  std::vector<SectionSpan> out;
  std::size_t at = 14;
  const std::uint32_t count = get_u32(d, 10);
  for (std::uint32_t i = 0; i < count; ++i) {
    SectionSpan s;
    s.tag.assign(reinterpret_cast<const char*>(&d[at]), 4);
    s.start = at;
    s.payload = at + 12;
    s.length = static_cast<std::size_t>(get_u64(d, at + 4));
    out.push_back(s);
    at = s.end();
  }
  return out;
}
const SectionSpan& section(const std::vector<SectionSpan>& spans, const std::string& tag) {
  for (const SectionSpan& s : spans)
    if (s.tag == tag) return s;
  FAIL("no section " << tag);
  return spans.front();
}
// Recomputes a section's CRC with zlib, so that a deliberately edited payload passes the CRC
// and reaches the content checks.
void fix_crc(std::vector<std::uint8_t>& d, const SectionSpan& s) {
  const uLong crc = ::crc32(0L, &d[s.start], static_cast<uInt>(s.payload + s.length - s.start));
  put_u32(d, s.payload + s.length, static_cast<std::uint32_t>(crc));
}

// A small hand-built map: 7 x 5 grid, 3 keyframes, a 3-node graph with a loop closure, features
// of 3 keyframes (3, 0 and 2 features).
struct SmallMap {
  algos::OccupancyGrid grid;
  algos::KeyframeStore keyframes;
  algos::slam::PoseGraph graph;
  algos::FeatureStore features;

  SmallMap() {
    algos::OccupancyOptions options;
    options.resolution_m = 0.1;
    REQUIRE(grid.reserve(options, 7, 5, Point2{-0.35, -0.25}));
    for (std::size_t i = 0; i < grid.cell_count(); ++i)
      grid.set_log_odds(grid.cell_of_index(i),
                        static_cast<float>(static_cast<int>(i % 9) - 4) * 0.37f);
    grid.set_log_odds({6, 4}, 4.0f);
    grid.set_log_odds({0, 0}, -0.0f);

    REQUIRE(keyframes.reserve({4}, 3));
    const float ranges[3] = {1.0f, 2.0f, 3.0f};
    for (std::uint32_t k = 0; k < 3; ++k) {
      algos::Keyframe kf;
      kf.id = 10 + k;
      kf.stamp_ns = 1'000'000'007LL * (k + 1);
      kf.pose = {0.1 * k + 0.01, -0.2 * k, wrap_angle(0.7 * k + 0.1)};
      kf.odometry_pose = kf.pose;
      kf.phase = static_cast<std::uint8_t>(k);
      REQUIRE(keyframes.add(kf, ranges));
    }

    REQUIRE(graph.reserve({8, 8}));
    for (std::size_t k = 0; k < 3; ++k)
      REQUIRE(graph.add_node(keyframes[k].pose, keyframes[k].stamp_ns, keyframes[k].phase, nullptr,
                             static_cast<std::int64_t>(keyframes[k].id)) ==
              algos::slam::GraphStatus::ok);
    // An optimiser may leave a heading outside [-pi, pi): set_pose keeps it as given.
    graph.set_pose(2, {0.3, -0.4, 3.5});
    Eigen::Matrix3d odometry = Eigen::Matrix3d::Identity() * 100.0;
    odometry(2, 2) = 400.0;
    Eigen::Matrix3d loop;
    loop << 50.0, 3.0, -1.5, 3.0, 60.0, 2.25, -1.5, 2.25, 900.0;
    REQUIRE(graph.add_edge(0, 1, {0.1, -0.2, 0.7}, odometry, algos::slam::EdgeKind::odometry) ==
            algos::slam::GraphStatus::ok);
    REQUIRE(graph.add_edge(1, 2, {0.1, -0.2, 0.7}, odometry, algos::slam::EdgeKind::odometry) ==
            algos::slam::GraphStatus::ok);
    REQUIRE(graph.add_edge(2, 0, {-0.2, 0.4, -1.4}, loop, algos::slam::EdgeKind::loop_closure) ==
            algos::slam::GraphStatus::ok);
    REQUIRE(graph.set_anchor(1) == algos::slam::GraphStatus::ok);

    REQUIRE(features.reserve({4, 5}));
    algos::KeyframeFeatures f;
    f.reserve(5);
    const int counts[3] = {3, 0, 2};
    for (int k = 0; k < 3; ++k) {
      f.clear();
      for (int j = 0; j < counts[k]; ++j) {
        algos::Descriptor d;
        for (std::size_t b = 0; b < algos::kDescriptorBytes; ++b)
          d.bytes[b] = static_cast<std::uint8_t>(31 * k + 7 * j + static_cast<int>(b) * 13);
        REQUIRE(f.add(algos::Keypoint{10.5f + j, 20.25f * k, 0.001f * (j + 1),
                                      static_cast<std::int16_t>(j - 1), 359.5f - j},
                      d));
        algos::CameraPoint& p = f.point(f.size() - 1);
        p.valid = j != 1;
        if (p.valid) p = {1.5f + j, -0.25f * j, 0.125f, 4.75f + j, true};
      }
      REQUIRE(features.add(static_cast<std::uint32_t>(10 + k), f) == algos::StoreResult::stored);
    }
  }
  map_file::SavedMapView view() const { return {&grid, &keyframes, &graph, &features}; }
};

LoadedMapCapacities small_capacities() {
  LoadedMapCapacities c;
  c.max_grid_cells = 35;
  c.max_keyframes = 3;
  c.graph.max_nodes = 3;
  c.graph.max_edges = 3;
  c.features.capacity_keyframes = 3;
  c.features.max_features = 3;
  return c;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool same_pose(const Pose2& a, const Pose2& b) {
  return same_bits(a.x, b.x) && same_bits(a.y, b.y) && same_bits(a.yaw, b.yaw);
}

// Every field of `loaded` equals the one of `map`, bit for bit.
void check_identical(const SmallMap& map, const LoadedMap& loaded) {
  REQUIRE(loaded.loaded());
  const algos::OccupancyGrid& g = loaded.grid();
  CHECK(g.width() == map.grid.width());
  CHECK(g.height() == map.grid.height());
  CHECK(same_bits(g.origin().x, map.grid.origin().x));
  CHECK(same_bits(g.origin().y, map.grid.origin().y));
  const algos::OccupancyOptions& a = g.options();
  const algos::OccupancyOptions& b = map.grid.options();
  CHECK(same_bits(a.resolution_m, b.resolution_m));
  CHECK(same_bits(a.width_m, b.width_m));
  CHECK(same_bits(a.height_m, b.height_m));
  CHECK(same_bits(a.log_odds_hit, b.log_odds_hit));
  CHECK(same_bits(a.log_odds_miss, b.log_odds_miss));
  CHECK(same_bits(a.log_odds_min, b.log_odds_min));
  CHECK(same_bits(a.log_odds_max, b.log_odds_max));
  CHECK(same_bits(a.free_threshold, b.free_threshold));
  CHECK(same_bits(a.occupied_threshold, b.occupied_threshold));
  REQUIRE(g.cell_count() == map.grid.cell_count());
  CHECK(std::memcmp(g.cells().data(), map.grid.cells().data(), g.cell_count() * sizeof(float)) ==
        0);

  REQUIRE(loaded.keyframes().size() == map.keyframes.size());
  for (std::size_t k = 0; k < map.keyframes.size(); ++k) {
    CHECK(loaded.keyframes()[k].id == map.keyframes[k].id);
    CHECK(loaded.keyframes()[k].stamp_ns == map.keyframes[k].stamp_ns);
    CHECK(loaded.keyframes()[k].phase == map.keyframes[k].phase);
    CHECK(same_pose(loaded.keyframes()[k].pose, map.keyframes[k].pose));
  }

  const algos::slam::PoseGraph& lg = loaded.graph();
  REQUIRE(lg.node_count() == map.graph.node_count());
  REQUIRE(lg.edge_count() == map.graph.edge_count());
  CHECK(lg.anchor() == map.graph.anchor());
  for (std::size_t i = 0; i < lg.node_count(); ++i) {
    CHECK(same_pose(lg.node(i).pose, map.graph.node(i).pose));
    CHECK(lg.node(i).timestamp_ns == map.graph.node(i).timestamp_ns);
    CHECK(lg.node(i).external_id == map.graph.node(i).external_id);
    CHECK(lg.node(i).phase == map.graph.node(i).phase);
  }
  for (std::size_t i = 0; i < lg.edge_count(); ++i) {
    CHECK(lg.edge(i).from == map.graph.edge(i).from);
    CHECK(lg.edge(i).to == map.graph.edge(i).to);
    CHECK(same_pose(lg.edge(i).measurement, map.graph.edge(i).measurement));
    CHECK(lg.edge(i).kind == map.graph.edge(i).kind);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        CHECK(same_bits(lg.edge(i).information(r, c), map.graph.edge(i).information(r, c)));
  }

  const algos::FeatureStore& lf = loaded.features();
  REQUIRE(lf.size() == map.features.size());
  for (std::size_t k = 0; k < lf.size(); ++k) {
    CHECK(lf.keyframe_id(k) == map.features.keyframe_id(k));
    const algos::KeyframeFeatures& x = lf.features(k);
    const algos::KeyframeFeatures& y = map.features.features(k);
    REQUIRE(x.size() == y.size());
    for (std::size_t j = 0; j < x.size(); ++j) {
      // The store keeps no keypoints (nothing reads them), so the file holds none.
      CHECK_FALSE(x.has_keypoints());
      CHECK_FALSE(y.has_keypoints());
      CHECK(std::memcmp(x.descriptor(j).bytes, y.descriptor(j).bytes, algos::kDescriptorBytes) ==
            0);
      CHECK(x.point(j).valid == y.point(j).valid);
      CHECK(same_bits(x.point(j).x_m, y.point(j).x_m));
      CHECK(same_bits(x.point(j).y_m, y.point(j).y_m));
      CHECK(same_bits(x.point(j).z_m, y.point(j).z_m));
      CHECK(same_bits(x.point(j).disparity_px, y.point(j).disparity_px));
    }
  }
}

// A SmallMap and the file it is saved to, `path`: the file's bytes and their section table read
// back, and a map reserved with small_capacities() to load them (or edits of them) into.
struct SavedSmallMap {
  SmallMap map;
  std::vector<std::uint8_t> bytes;
  std::vector<SectionSpan> spans;
  LoadedMap loaded;
  explicit SavedSmallMap(const std::string& path) {
    REQUIRE(map_file::save_map(map.view(), path));
    bytes = read_all(path);
    spans = sections_of(bytes);
    REQUIRE(loaded.reserve(small_capacities()));
  }
};

}  // namespace

TEST_CASE("crc32 matches zlib and the published check value") {
  const char* check = "123456789";
  CHECK(map_file::crc32(reinterpret_cast<const std::uint8_t*>(check), 9) == 0xCBF43926u);
  CHECK(map_file::crc32(nullptr, 0) == 0u);
  Random random(7);
  std::vector<std::uint8_t> data(1000);
  for (std::uint8_t& b : data) b = static_cast<std::uint8_t>(random.below(256));
  for (std::size_t n : {1u, 2u, 63u, 1000u})
    CHECK(map_file::crc32(data.data(), n) ==
          static_cast<std::uint32_t>(::crc32(0L, data.data(), static_cast<uInt>(n))));
  // Continuing from an earlier CRC equals one pass over the whole.
  CHECK(map_file::crc32(data.data() + 400, 600, map_file::crc32(data.data(), 400)) ==
        map_file::crc32(data.data(), 1000));
}

TEST_CASE("a saved map loads back bit-identical, with the documented layout") {
  SmallMap map;
  const std::string dir = test::temporary_dir("saved_map_round_trip");
  const std::string path = dir + "/home.saemap";
  REQUIRE(map_file::save_map(map.view(), path));
  const std::vector<std::uint8_t> bytes = read_all(path);

  // Layout worked out from the format description: header 14; GRID 12 + 96 + 35 * 4 + 4;
  // KEYF 12 + 8 + 3 * 37 + 4; GRPH 12 + 20 + 3 * 41 + 3 * 81 + 4; FEAT 12 + 8 + (8 + 3 * 49) +
  // 8 + (8 + 2 * 49) + 4 (a feature: 32 descriptor bytes, 4 f32 of the point, the valid flag).
  const std::size_t grid = 12 + 96 + 35 * 4 + 4;
  const std::size_t keyframes = 12 + 8 + 3 * 37 + 4;
  const std::size_t graph = 12 + 20 + 3 * 41 + 3 * 81 + 4;
  const std::size_t features = 12 + 8 + (8 + 3 * 49) + 8 + (8 + 2 * 49) + 4;
  CHECK(bytes.size() == 14 + grid + keyframes + graph + features);
  CHECK(std::memcmp(bytes.data(), "SAEMAP", 6) == 0);
  CHECK(get_u32(bytes, 6) == 3);
  CHECK(get_u32(bytes, 10) == 4);
  const std::vector<SectionSpan> spans = sections_of(bytes);
  REQUIRE(spans.size() == 4);
  CHECK(spans[0].tag == "GRID");
  CHECK(spans[1].tag == "KEYF");
  CHECK(spans[2].tag == "GRPH");
  CHECK(spans[3].tag == "FEAT");
  CHECK(spans[3].end() == bytes.size());
  for (const SectionSpan& s : spans)
    CHECK(get_u32(bytes, s.payload + s.length) ==
          static_cast<std::uint32_t>(
              ::crc32(0L, &bytes[s.start], static_cast<uInt>(s.payload + s.length - s.start))));
  // The grid's width and height cells follow the nine options.
  CHECK(get_u32(bytes, spans[0].payload + 72) == 7);
  CHECK(get_u32(bytes, spans[0].payload + 76) == 5);
  CHECK(std::ifstream(path + ".tmp").good() == false);  // the temporary was renamed away

  LoadedMap loaded;
  REQUIRE(loaded.reserve(small_capacities()));
  const float* storage = loaded.grid().cells().data();
  const std::size_t storage_capacity = loaded.grid().cells().capacity();
  REQUIRE(map_file::load_map(path, loaded));
  check_identical(map, loaded);
  // The geometry came from the file, the storage is the one reserved up front.
  CHECK(loaded.grid().cells().data() == storage);
  CHECK(loaded.grid().cells().capacity() == storage_capacity);
  // Classification through the loaded thresholds: -0.37 * 4 free, 0.37 * 4 occupied.
  CHECK(loaded.grid().state({0, 0}) == algos::CellState::unknown);  // -0.0
  CHECK(loaded.grid().state({1, 0}) == algos::CellState::free);     // (1 - 4) * 0.37
  CHECK(loaded.grid().state({6, 4}) == algos::CellState::occupied);

  // Loading again into the same storage gives the same map; the same map saves to the same
  // bytes (determinism).
  REQUIRE(map_file::load_map(path, loaded));
  check_identical(map, loaded);
  REQUIRE(map_file::save_map(map.view(), dir + "/again.saemap"));
  CHECK(read_all(dir + "/again.saemap") == bytes);
}

TEST_CASE("a larger random grid and a map without graph or features round-trip") {
  Random random(2026);
  algos::OccupancyGrid grid;
  algos::OccupancyOptions options;
  REQUIRE(grid.reserve(options, 213, 97, Point2{-5.325, -2.425}));
  for (std::size_t i = 0; i < grid.cell_count(); ++i)
    grid.add_log_odds(i, static_cast<float>(random.uniform(-6.0, 6.0)));
  algos::KeyframeStore keyframes;
  REQUIRE(keyframes.reserve({100}, 1));
  const float range = 1.0f;
  for (std::uint32_t k = 0; k < 100; ++k) {
    algos::Keyframe kf;
    kf.id = 1000 - k;
    kf.pose = {random.uniform(-5, 5), random.uniform(-2, 2), random.uniform(-kPi, kPi)};
    REQUIRE(keyframes.add(kf, &range));
  }
  const std::string path = test::temporary_dir("saved_map_large") + "/large.saemap";
  REQUIRE(map_file::save_map({&grid, &keyframes, nullptr, nullptr}, path));
  LoadedMap loaded;
  LoadedMapCapacities capacities;
  capacities.max_grid_cells = 213 * 97;
  capacities.max_keyframes = 100;
  capacities.graph = {1, 0};
  capacities.features = {1, 1};
  REQUIRE(loaded.reserve(capacities));
  REQUIRE(map_file::load_map(path, loaded));
  REQUIRE(loaded.grid().cell_count() == grid.cell_count());
  CHECK(loaded.grid().width() == 213);
  CHECK(std::memcmp(loaded.grid().cells().data(), grid.cells().data(),
                    grid.cell_count() * sizeof(float)) == 0);
  REQUIRE(loaded.keyframes().size() == 100);
  for (std::size_t k = 0; k < 100; ++k) {
    CHECK(loaded.keyframes()[k].id == keyframes[k].id);
    CHECK(same_pose(loaded.keyframes()[k].pose, keyframes[k].pose));
  }
  CHECK(loaded.graph().node_count() == 0);
  CHECK(loaded.graph().edge_count() == 0);
  CHECK(loaded.features().size() == 0);
  CHECK(read_all(path).size() ==
        14 + (12 + 96 + 213 * 97 * 4 + 4) + (12 + 8 + 100 * 37 + 4) + (12 + 20 + 4) + (12 + 8 + 4));
}

TEST_CASE("missing, foreign and other-version files are refused by name") {
  const std::string dir = test::temporary_dir("saved_map_foreign");
  const std::string good = dir + "/good.saemap";
  SavedSmallMap saved(good);
  const std::string bad = dir + "/bad.saemap";

  Status s = map_file::load_map(dir + "/absent.saemap", saved.loaded);
  CHECK_FALSE(s);
  CHECK(s.message() == dir + "/absent.saemap: cannot open: no such file");
  // A folder, or a device that never ends, where the map is expected: refused before reading.
  s = map_file::load_map(dir, saved.loaded);
  CHECK(s.message() == dir + ": a folder, not a file");
  s = map_file::load_map("/dev/zero", saved.loaded);
  CHECK(s.message() == "/dev/zero: a character device, not a file");

  std::vector<std::uint8_t> data = saved.bytes;
  data[3] = 'F';  // "SAEFAP"
  write_all(bad, data);
  s = map_file::load_map(bad, saved.loaded);
  CHECK(s.message() == bad + ": byte 0: not a saved map (magic \"SAEMAP\" expected)");
  write_all(bad, read_all(test::source_dir() + "/tests/test_saved_map.cpp"));
  CHECK(contains(map_file::load_map(bad, saved.loaded).message(), "not a saved map"));

  data = saved.bytes;
  put_u32(data, 6, 7);
  write_all(bad, data);
  s = map_file::load_map(bad, saved.loaded);
  CHECK(s.message() == bad + ": byte 6: format version 7, this build reads 2 and 3");
  CHECK_FALSE(saved.loaded.loaded());
  put_u32(data, 6, 1);  // feature records with keypoints
  write_all(bad, data);
  CHECK(map_file::load_map(bad, saved.loaded).message() ==
        bad + ": byte 6: format version 1, this build reads 2 and 3");

  // Not reserved, and capacities that are themselves invalid.
  LoadedMap unreserved;
  CHECK(contains(map_file::load_map(good, unreserved).message(), "not reserved"));
  LoadedMapCapacities zero = small_capacities();
  zero.max_grid_cells = 0;
  zero.features.max_features = 0;
  s = unreserved.reserve(zero);
  CHECK(contains(s.message(), "max_grid_cells = 0"));
  CHECK(contains(s.message(), "max_features"));
}

TEST_CASE("keyframe phases: format 3 keeps them and refuses unknown ones, format 2 reads none") {
  SmallMap map;  // keyframes (and graph nodes) of phases 0, 1 and 2: none, discovery, refinement
  const std::string dir = test::temporary_dir("saved_map_phases");
  const std::string path = dir + "/home.saemap";
  REQUIRE(map_file::save_map(map.view(), path));
  const std::vector<std::uint8_t> bytes = read_all(path);
  LoadedMap loaded;
  REQUIRE(loaded.reserve(small_capacities()));
  REQUIRE(map_file::load_map(path, loaded));
  for (std::size_t k = 0; k < 3; ++k) {
    CHECK(loaded.keyframes()[k].phase == k);
    CHECK(loaded.graph().node(k).phase == k);
  }

  // A format 2 file (the same layout; its phase byte was never set by an engine): every phase
  // none, whatever the byte, the rest as saved. The header is outside every CRC.
  std::vector<std::uint8_t> old = bytes;
  put_u32(old, 6, 2);
  REQUIRE(map_file::load_map_bytes(old.data(), old.size(), "old.saemap", loaded));
  for (std::size_t k = 0; k < 3; ++k) {
    CHECK(loaded.keyframes()[k].phase == static_cast<std::uint8_t>(algos::KeyframePhase::none));
    CHECK(loaded.graph().node(k).phase == 0);
    CHECK(loaded.keyframes()[k].id == map.keyframes[k].id);
    CHECK(same_pose(loaded.keyframes()[k].pose, map.keyframes[k].pose));
  }
  CHECK(map_file::fitted_capacities(engine::loaded_map_capacities(engine::EngineOptions{}),
                                    old.data(), old.size())
            .max_keyframes == 3);  // fitted to a format 2 file as well

  // Format 3 with a phase beyond refinement: refused at the byte, keyframe 1's phase (KEYF
  // payload: u64 count, then 37-byte records whose phase follows u32 id and i64 stamp).
  std::vector<std::uint8_t> odd = bytes;
  const SectionSpan keyf = section(sections_of(odd), "KEYF");
  const std::size_t phase_byte = keyf.payload + 8 + 37 + 12;
  REQUIRE(odd[phase_byte] == 1);
  odd[phase_byte] = 3;
  fix_crc(odd, keyf);
  const Status s = map_file::load_map_bytes(odd.data(), odd.size(), "odd.saemap", loaded);
  CHECK(s.message() == "odd.saemap: byte " + std::to_string(phase_byte) +
                           ": section KEYF: keyframe 1 (id 11) phase 3 is not 0 (none), 1 "
                           "(discovery) or 2 (refinement)");
  CHECK_FALSE(loaded.loaded());
  // The same byte in a format 2 file is read as none.
  put_u32(odd, 6, 2);
  REQUIRE(map_file::load_map_bytes(odd.data(), odd.size(), "odd.saemap", loaded));
  CHECK(loaded.keyframes()[1].phase == 0);
}

TEST_CASE("every truncation of a saved map is refused") {
  const std::string dir = test::temporary_dir("saved_map_truncated");
  const std::string good = dir + "/good.saemap";
  SavedSmallMap saved(good);
  const std::string cut = dir + "/cut.saemap";
  std::size_t refused = 0;
  for (std::size_t n = 0; n < saved.bytes.size(); ++n) {
    write_all(cut, std::vector<std::uint8_t>(saved.bytes.begin(), saved.bytes.begin() + n));
    const Status s = map_file::load_map(cut, saved.loaded);
    INFO("prefix of " << n << " bytes: " << s.message());
    CHECK_FALSE(s);
    CHECK_FALSE(saved.loaded.loaded());
    // The file is read a window at a time, its bytes in memory all at once: one reader, the
    // same refusal.
    CHECK(map_file::load_map_bytes(saved.bytes.data(), n, cut, saved.loaded).message() ==
          s.message());
    CHECK(contains(s.message(), cut + ": byte "));
    if (n >= 6 && n < 14) CHECK(contains(s.message(), "truncated header"));
    // Cut inside a section: the message names that section (its header, once read, or its
    // position in the table).
    for (const SectionSpan& sp : saved.spans)
      if (n >= sp.start + 12 && n < sp.end()) CHECK(contains(s.message(), "section " + sp.tag));
    refused += s ? 0 : 1;
  }
  CHECK(refused == saved.bytes.size());
  // The complete file still loads (the loop above did not pass by never succeeding).
  write_all(cut, saved.bytes);
  CHECK(map_file::load_map(cut, saved.loaded));
  // One byte more is refused too.
  std::vector<std::uint8_t> longer = saved.bytes;
  longer.push_back(0);
  write_all(cut, longer);
  CHECK(contains(
      map_file::load_map(cut, saved.loaded).message(),
      "byte " + std::to_string(saved.bytes.size()) + ": 1 trailing bytes after the last section"));
}

TEST_CASE("any flipped byte is detected; a payload flip names its section's CRC") {
  const std::string dir = test::temporary_dir("saved_map_flipped");
  SavedSmallMap saved(dir + "/good.saemap");
  std::size_t refused = 0;
  const std::string flipped = dir + "/flipped.saemap";
  for (std::size_t i = 0; i < saved.bytes.size(); ++i) {
    std::vector<std::uint8_t> data = saved.bytes;
    data[i] ^= 0x5A;
    const Status s =
        map_file::load_map_bytes(data.data(), data.size(), "flipped.saemap", saved.loaded);
    INFO("byte " << i << ": " << s.message());
    CHECK_FALSE(s);
    write_all(flipped, data);
    CHECK(map_file::load_map(flipped, saved.loaded).message() ==
          flipped + s.message().substr(std::string("flipped.saemap").size()));
    refused += s ? 0 : 1;
    for (const SectionSpan& sp : saved.spans)
      if (i >= sp.payload && i < sp.end())
        CHECK(contains(s.message(), "flipped.saemap: byte " + std::to_string(sp.start) +
                                        ": section " + sp.tag + ": CRC mismatch"));
  }
  CHECK(refused == saved.bytes.size());
}

TEST_CASE("a map larger than the reserved capacities is refused naming the capacity") {
  SmallMap map;
  const std::string dir = test::temporary_dir("saved_map_capacity");
  const std::string path = dir + "/home.saemap";
  REQUIRE(map_file::save_map(map.view(), path));
  const auto load_with = [&](const LoadedMapCapacities& capacities) {
    LoadedMap loaded;
    REQUIRE(loaded.reserve(capacities));
    const Status s = map_file::load_map(path, loaded);
    CHECK_FALSE(loaded.loaded());
    CHECK(loaded.keyframes().size() == 0);
    CHECK(loaded.graph().node_count() == 0);
    CHECK(loaded.features().size() == 0);
    return s.message();
  };
  LoadedMapCapacities c = small_capacities();
  c.max_grid_cells = 34;
  CHECK(contains(load_with(c),
                 "section GRID: 35 cells (7 x 5) exceed the capacity max_grid_cells (34)"));
  c = small_capacities();
  c.max_keyframes = 2;
  CHECK(contains(load_with(c), "section KEYF: 3 keyframes exceed the capacity max_keyframes (2)"));
  c = small_capacities();
  c.graph.max_nodes = 2;
  CHECK(contains(load_with(c),
                 "section GRPH: 3 pose graph nodes exceed the capacity graph.max_nodes (2)"));
  c = small_capacities();
  c.graph.max_edges = 2;
  CHECK(contains(load_with(c),
                 "section GRPH: 3 pose graph edges exceed the capacity graph.max_edges (2)"));
  c = small_capacities();
  c.features.capacity_keyframes = 2;
  CHECK(contains(load_with(c),
                 "section FEAT: 3 keyframes with features exceed the capacity "
                 "features.capacity_keyframes (2)"));
  c = small_capacities();
  c.features.max_features = 2;
  CHECK(contains(load_with(c),
                 "section FEAT: keyframe 0: 3 features exceed the capacity "
                 "features.max_features (2)"));
  // Exactly the map's sizes are enough.
  LoadedMap exact;
  REQUIRE(exact.reserve(small_capacities()));
  CHECK(map_file::load_map(path, exact));
}

TEST_CASE("a loaded map reserves what the file holds, within the configured capacities") {
  SmallMap map;  // 3 keyframes, 3 graph nodes and 3 edges, 3 keyframes with features
  const std::string path = test::temporary_dir("saved_map_fitted") + "/home.saemap";
  REQUIRE(map_file::save_map(map.view(), path));
  const std::vector<std::uint8_t> bytes = read_all(path);
  engine::EngineOptions options;
  const LoadedMapCapacities configured = engine::loaded_map_capacities(options);
  const LoadedMapCapacities fitted =
      map_file::fitted_capacities(configured, bytes.data(), bytes.size());
  CHECK(fitted.max_keyframes == 3);
  CHECK(fitted.graph.max_nodes == 3);
  CHECK(fitted.graph.max_edges == 3);
  CHECK(fitted.features.capacity_keyframes == 3);
  // What is not counted in the file stays as configured: the grid must match the configuration,
  // a stored keyframe's features are up to visual.stored_features.
  CHECK(fitted.max_grid_cells == configured.max_grid_cells);
  CHECK(fitted.features.max_features == configured.features.max_features);
  CHECK(LoadedMap::bytes_required(fitted) < LoadedMap::bytes_required(configured));
  LoadedMap loaded;
  REQUIRE(loaded.reserve(fitted));
  CHECK(map_file::load_map_bytes(bytes.data(), bytes.size(), "home.saemap", loaded));
  // A count above the configuration keeps the configured capacity, so the load names it.
  options.keyframes.capacity = 2;
  const LoadedMapCapacities small = map_file::fitted_capacities(
      engine::loaded_map_capacities(options), bytes.data(), bytes.size());
  CHECK(small.max_keyframes == 2);
  LoadedMap refused;
  REQUIRE(refused.reserve(small));
  CHECK(contains(
      map_file::load_map_bytes(bytes.data(), bytes.size(), "home.saemap", refused).message(),
      "3 keyframes exceed the capacity max_keyframes (2)"));
  // Bytes that are not a saved map of this version: the configured capacities.
  std::vector<std::uint8_t> other = bytes;
  other[6] = 1;  // format version 1
  const LoadedMapCapacities unfitted = map_file::fitted_capacities(
      engine::loaded_map_capacities(engine::EngineOptions{}), other.data(), other.size());
  CHECK(unfitted.max_keyframes == configured.max_keyframes);
  CHECK(unfitted.features.capacity_keyframes == configured.features.capacity_keyframes);
  // From a path: the same capacities, and a path that is no saved-map file is refused by name.
  const std::string folder = test::temporary_dir("saved_map_fitted_folder");
  LoadedMapCapacities from_path;
  REQUIRE(map_file::fitted_capacities(engine::loaded_map_capacities(engine::EngineOptions{}), path,
                                      from_path));
  CHECK(from_path.max_keyframes == 3);
  CHECK(from_path.graph.max_edges == 3);
  CHECK(from_path.features.capacity_keyframes == 3);
  const Status folder_status = map_file::fitted_capacities(
      engine::loaded_map_capacities(engine::EngineOptions{}), folder, from_path);
  CHECK(contains(folder_status.message(), folder + ": a folder, not a file"));
  const std::uint8_t text[] = "hello";
  CHECK(map_file::fitted_capacities(engine::loaded_map_capacities(engine::EngineOptions{}), text,
                                    sizeof text)
            .max_keyframes == configured.max_keyframes);
}

TEST_CASE("non-finite cells and poses are refused on save and on load") {
  const std::string dir = test::temporary_dir("saved_map_nan");
  const std::string path = dir + "/home.saemap";
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  {
    SmallMap map;
    map.grid.set_log_odds({3, 2}, nan);
    const Status s = map_file::save_map(map.view(), path);
    CHECK(s.message() == path + ": not saved: occupancy grid cell (3, 2) log odds is not finite");
    CHECK_FALSE(std::ifstream(path).good());
  }
  {
    SmallMap map;
    map.keyframes[1].pose.y = inf;
    CHECK(contains(map_file::save_map(map.view(), path).message(),
                   "keyframe 1 (id 11) pose is not finite"));
    SmallMap other;
    other.graph.set_pose(0, {std::nan(""), 0.0, 0.0});
    CHECK(contains(map_file::save_map(other.view(), path).message(),
                   "pose graph node 0 pose is not finite"));
    // A valid point behind the camera could not be loaded: refused on save already.
    algos::FeatureStore behind;
    REQUIRE(behind.reserve({1, 2}));
    algos::KeyframeFeatures f;
    f.reserve(2);
    REQUIRE(f.add(algos::Keypoint{1.0f, 2.0f, 0.5f, 0, 0.0f}, algos::Descriptor{}));
    REQUIRE(f.add(algos::Keypoint{3.0f, 4.0f, 0.5f, 0, 0.0f}, algos::Descriptor{}));
    f.point(1) = {-1.0f, 0.0f, 0.0f, 2.0f, true};
    REQUIRE(behind.add(5, f) == algos::StoreResult::stored);
    CHECK(map_file::save_map({&other.grid, &other.keyframes, nullptr, &behind}, path).message() ==
          path + ": not saved: feature store slot 0, feature 1: non-finite or invalid values");
    CHECK(
        contains(map_file::save_map({nullptr, &other.keyframes, nullptr, nullptr}, path).message(),
                 "no occupancy grid"));
  }
  SavedSmallMap saved(path);
  const auto load_edited = [&](std::vector<std::uint8_t>& data, const std::string& tag) {
    fix_crc(data, section(sections_of(data), tag));
    return map_file::load_map_bytes(data.data(), data.size(), "edited.saemap", saved.loaded)
        .message();
  };
  // Cell (3, 2) = index 17, after the 96-byte grid header.
  const SectionSpan& grid = section(saved.spans, "GRID");
  std::vector<std::uint8_t> data = saved.bytes;
  const std::size_t cell = grid.payload + 96 + 17 * 4;
  put_f32(data, cell, nan);
  CHECK(load_edited(data, "GRID") == "edited.saemap: byte " + std::to_string(cell) +
                                         ": section GRID: cell (3, 2) log odds is not finite");
  data = saved.bytes;
  put_f32(data, cell, std::numeric_limits<float>::infinity());
  CHECK(contains(load_edited(data, "GRID"), "cell (3, 2) log odds is not finite"));
  // The origin (after the nine options and the two cell counts).
  data = saved.bytes;
  put_f64(data, grid.payload + 80, inf);
  CHECK(contains(load_edited(data, "GRID"), "section GRID: grid origin is not finite"));
  // Options that do not validate: log_odds_hit (the fourth option) negative.
  data = saved.bytes;
  put_f64(data, grid.payload + 24, -1.0);
  CHECK(contains(load_edited(data, "GRID"), "log_odds_hit"));

  // Keyframe 1's y: payload + 8 (count) + 37 (keyframe 0) + 4 + 8 + 1 + 8.
  const SectionSpan& kf = section(saved.spans, "KEYF");
  data = saved.bytes;
  put_f64(data, kf.payload + 8 + 37 + 21, inf);
  CHECK(load_edited(data, "KEYF") == "edited.saemap: byte " + std::to_string(kf.payload + 8 + 37) +
                                         ": section KEYF: keyframe 1 (id 11) pose is not finite");

  // Node 0's yaw, and edge 2's information made indefinite, and an unknown edge kind.
  const SectionSpan& gr = section(saved.spans, "GRPH");
  data = saved.bytes;
  put_f64(data, gr.payload + 20 + 16, std::nan(""));
  CHECK(contains(load_edited(data, "GRPH"), "section GRPH: node 0: non-finite value"));
  const std::size_t edge2 = gr.payload + 20 + 3 * 41 + 2 * 81;
  data = saved.bytes;
  put_f64(data, edge2 + 8 + 24, -50.0);  // I00
  CHECK(contains(load_edited(data, "GRPH"),
                 "byte " + std::to_string(edge2) +
                     ": section GRPH: edge 2 (2 -> 0): information matrix not positive definite"));
  data = saved.bytes;
  data[edge2 + 80] = 3;
  CHECK(contains(load_edited(data, "GRPH"), "edge 2: kind 3 is none of"));
  data = saved.bytes;
  data[edge2 + 80] = 2;  // a scan match: a kind of its own, loaded as it is
  CHECK(load_edited(data, "GRPH").empty());
  data = saved.bytes;
  put_u32(data, edge2 + 4, 9);  // edge 2 now ends at node 9
  CHECK(contains(load_edited(data, "GRPH"), "edge 2 (2 -> 9): edge endpoint is not a node"));
  data = saved.bytes;
  put_u32(data, gr.payload + 16, 3);  // anchor 3 of 3 nodes
  CHECK(contains(load_edited(data, "GRPH"), "anchor 3 is not a node"));

  // Keyframe 0, feature 0's point x (the descriptor before it).
  const SectionSpan& ft = section(saved.spans, "FEAT");
  const std::size_t feature0 = ft.payload + 8 + 8;
  data = saved.bytes;
  put_f32(data, feature0 + 32, nan);
  CHECK(load_edited(data, "FEAT") ==
        "edited.saemap: byte " + std::to_string(feature0) +
            ": section FEAT: keyframe 0, feature 0: non-finite or invalid values");
  CHECK_FALSE(saved.loaded.loaded());
  // And the unedited bytes still load into the same storage.
  CHECK(map_file::load_map_bytes(saved.bytes.data(), saved.bytes.size(), "good", saved.loaded));
}

TEST_CASE("section table: unknown sections are skipped, missing or repeated ones refused") {
  const std::string dir = test::temporary_dir("saved_map_sections");
  SavedSmallMap saved(dir + "/good.saemap");
  const auto load = [&](const std::vector<std::uint8_t>& data) {
    return map_file::load_map_bytes(data.data(), data.size(), "t.saemap", saved.loaded);
  };

  // A later writer's extra section "NOTE" (5 payload bytes) between GRPH and FEAT.
  std::vector<std::uint8_t> extra = {'N', 'O', 'T', 'E', 5,   0,   0, 0, 0, 0, 0,
                                     0,   'h', 'e', 'l', 'l', 'o', 0, 0, 0, 0};
  put_u32(extra, 17, static_cast<std::uint32_t>(::crc32(0L, extra.data(), 17)));
  std::vector<std::uint8_t> data(saved.bytes.begin(), saved.bytes.begin() + saved.spans[3].start);
  data.insert(data.end(), extra.begin(), extra.end());
  data.insert(data.end(), saved.bytes.begin() + saved.spans[3].start, saved.bytes.end());
  put_u32(data, 10, 5);
  REQUIRE(load(data));
  check_identical(saved.map, saved.loaded);
  // Its CRC is still checked.
  data[saved.spans[3].start + 14] ^= 1;
  CHECK(contains(load(data).message(), "section NOTE: CRC mismatch"));

  // FEAT dropped: missing.
  data.assign(saved.bytes.begin(), saved.bytes.begin() + saved.spans[3].start);
  put_u32(data, 10, 3);
  CHECK(load(data).message() == "t.saemap: byte " + std::to_string(saved.spans[3].start) +
                                    ": section FEAT is missing (the file has 3 sections)");
  // KEYF twice.
  data.assign(saved.bytes.begin(), saved.bytes.begin() + saved.spans[2].start);
  data.insert(data.end(), saved.bytes.begin() + saved.spans[1].start,
              saved.bytes.begin() + saved.spans[1].end());
  put_u32(data, 10, 3);
  CHECK(contains(load(data).message(),
                 "section KEYF is repeated or out of order (expected section GRPH)"));
  // A declared count larger than the sections present reads as truncated.
  data = saved.bytes;
  put_u32(data, 10, 6);
  CHECK(contains(load(data).message(), "truncated: section 4 of 6"));
  // A payload length that disagrees with the contents (CRC made to match).
  data = saved.bytes;
  data.insert(
      data.begin() + static_cast<std::ptrdiff_t>(saved.spans[1].payload + saved.spans[1].length),
      0);
  data[saved.spans[1].start + 4] = static_cast<std::uint8_t>(saved.spans[1].length + 1);
  fix_crc(data, sections_of(data)[1]);
  CHECK(contains(load(data).message(),
                 "section KEYF: 3 keyframes need 111 bytes, the section holds 112"));
}

TEST_CASE("random payload corruption behind a matching CRC is refused or loaded, never a crash") {
  const std::string dir = test::temporary_dir("saved_map_random");
  SavedSmallMap saved(dir + "/good.saemap");
  Random random(99);
  std::size_t refused = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    std::vector<std::uint8_t> data = saved.bytes;
    const SectionSpan& s = saved.spans[random.below(saved.spans.size())];
    const std::uint64_t edits = 1 + random.below(4);
    for (std::uint64_t e = 0; e < edits; ++e)
      data[s.payload + random.below(s.length)] = static_cast<std::uint8_t>(random.below(256));
    fix_crc(data, s);
    const Status st = map_file::load_map_bytes(data.data(), data.size(), "r.saemap", saved.loaded);
    INFO("trial " << trial << ": " << st.message());
    CHECK(saved.loaded.loaded() == st.is_ok());
    if (!st) {
      CHECK(contains(st.message(), "r.saemap: byte "));
      CHECK(contains(st.message(), "section " + s.tag));
      ++refused;
    }
  }
  // Most edits hit values any bit pattern of which is a valid map (cell log odds, ids,
  // descriptors); the rest (counts, flags, non-finite values) must be among the refused.
  CHECK(refused > 0);
  CHECK(refused < 4000);
}
