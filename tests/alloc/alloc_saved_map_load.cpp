// Loading a saved map from its path holds a window of the file, not a copy of it (issue 13: the
// --load-map run's peak memory). The features are most of a map's bytes; load_map() reads them
// one keyframe record at a time, so what it allocates is bounded by its largest other section
// (here the grid's) and one record, whatever the number of keyframes. Reading the whole file and
// loading its bytes, as the tools did before, allocates the file's size: the same count on that
// path shows the counter sees the difference.
#include <algorithm>
#include <catch2/catch.hpp>
#include <string>
#include <vector>

#include "algos/map_file/loaded_map.hpp"
#include "algos/map_file/saved_map.hpp"
#include "engine/allocation_counter.hpp"
#include "engine/loaded_map_capacities.hpp"
#include "hal/support/input_file.hpp"
#include "tests/support.hpp"

using namespace sae;

namespace {

constexpr int kGridCells = 100 * 80;
constexpr std::size_t kKeyframes = 96;
constexpr std::size_t kFeatures = 400;

// A 100 x 80 grid, 96 keyframes in a chain, each with 400 features: the features are 96 records of
// 8 + 400 * 49 bytes (1.9 MB), the grid 32 kB.
struct FeatureHeavyMap {
  algos::OccupancyGrid grid;
  algos::KeyframeStore keyframes;
  algos::slam::PoseGraph graph;
  algos::FeatureStore features;

  FeatureHeavyMap() {
    algos::OccupancyOptions options;
    REQUIRE(grid.reserve(options, 100, 80, Point2{-2.5, -2.0}));
    for (std::size_t i = 0; i < grid.cell_count(); ++i)
      grid.set_log_odds(grid.cell_of_index(i), static_cast<float>(i % 7) * 0.25f - 0.75f);
    REQUIRE(keyframes.reserve({kKeyframes}, 4));
    REQUIRE(graph.reserve({kKeyframes, kKeyframes}));
    REQUIRE(features.reserve({kKeyframes, kFeatures}));
    const float ranges[4] = {1.0f, 1.5f, 2.0f, 2.5f};
    algos::KeyframeFeatures f;
    f.reserve(kFeatures);
    for (std::size_t k = 0; k < kKeyframes; ++k) {
      algos::Keyframe kf;
      kf.id = static_cast<std::uint32_t>(k);
      kf.stamp_ns = static_cast<std::int64_t>(k) * 500'000'000;
      kf.pose = {0.05 * static_cast<double>(k), 0.0, 0.0};
      kf.odometry_pose = kf.pose;
      REQUIRE(keyframes.add(kf, ranges));
      REQUIRE(graph.add_node(kf.pose, kf.stamp_ns, 0, nullptr, static_cast<std::int64_t>(k)) ==
              algos::slam::GraphStatus::ok);
      if (k > 0)
        REQUIRE(graph.add_edge(static_cast<int>(k - 1), static_cast<int>(k), {0.05, 0.0, 0.0},
                               Eigen::Matrix3d::Identity() * 100.0,
                               algos::slam::EdgeKind::odometry) == algos::slam::GraphStatus::ok);
      f.clear();
      for (std::size_t j = 0; j < kFeatures; ++j) {
        algos::Descriptor d;
        for (std::size_t b = 0; b < algos::kDescriptorBytes; ++b)
          d.bytes[b] = static_cast<std::uint8_t>(k * 131 + j * 7 + b);
        REQUIRE(f.add(algos::Keypoint{}, d));
        f.point(f.size() - 1) = {1.0f + 0.001f * static_cast<float>(j), 0.1f, 0.2f, 12.0f, true};
      }
      REQUIRE(features.add(static_cast<std::uint32_t>(k), f) == algos::StoreResult::stored);
    }
    REQUIRE(graph.set_anchor(0) == algos::slam::GraphStatus::ok);
  }
};

}  // namespace

TEST_CASE("a saved map loads from its path through a window, not a copy of the file") {
  REQUIRE(engine::allocation_counting_enabled());
  const std::string path = test::temporary_dir("alloc-saved-map-load") + "/heavy.saemap";
  std::uint64_t file_bytes = 0;
  {
    const FeatureHeavyMap map;
    REQUIRE(
        algos::map_file::save_map({&map.grid, &map.keyframes, &map.graph, &map.features}, path));
  }
  REQUIRE(check_input_file(path, algos::map_file::kMaxSavedMapBytes, &file_bytes));
  const std::uint64_t record_bytes = 8 + kFeatures * (algos::kDescriptorBytes + 17);
  const std::uint64_t grid_section_bytes = 96 + kGridCells * 4;
  // The layout of algos/map_file/map_format.hpp: the features are nearly all of the file.
  REQUIRE(file_bytes > kKeyframes * record_bytes);

  algos::map_file::LoadedMapCapacities capacities;
  capacities.max_grid_cells = kGridCells;
  capacities.max_keyframes = kKeyframes;
  capacities.graph = {kKeyframes, kKeyframes};
  capacities.features = {kKeyframes, kFeatures};
  algos::map_file::LoadedMap loaded;
  REQUIRE(loaded.reserve(capacities));

  std::uint64_t streamed_bytes = 0;
  Status streamed;
  {
    const engine::AllocationScope scope;
    streamed = algos::map_file::load_map(path, loaded);
    streamed_bytes = scope.bytes();
  }
  REQUIRE(streamed);
  CHECK(loaded.features().size() == kKeyframes);
  CHECK(loaded.graph().edge_count() == kKeyframes - 1);
  // The window grows to the largest piece read: the 64 KiB the CRCs are read through, the
  // grid's payload (the largest section but the features) or one record; its growth allocates
  // at most twice that. 16 kB covers the path and message strings and the FILE's own buffer.
  const std::uint64_t largest_window =
      std::max<std::uint64_t>({65536, grid_section_bytes, record_bytes});
  INFO("load_map allocated " << streamed_bytes << " bytes for a file of " << file_bytes);
  CHECK(streamed_bytes <= 2 * largest_window + 16384);
  CHECK(streamed_bytes < file_bytes / 10);

  // The whole file in memory, then its bytes: the file's size at least.
  std::uint64_t copied_bytes = 0;
  {
    const engine::AllocationScope scope;
    std::vector<std::uint8_t> bytes;
    REQUIRE(read_input_file(path, algos::map_file::kMaxSavedMapBytes, bytes));
    REQUIRE(algos::map_file::load_map_bytes(bytes.data(), bytes.size(), path, loaded));
    copied_bytes = scope.bytes();
  }
  CHECK(copied_bytes >= file_bytes);

  // The capacities read from the path are those read from the bytes, through a header-sized
  // window.
  engine::EngineOptions options;
  options.keyframes.capacity = 4 * kKeyframes;
  options.visual.store_capacity_keyframes = 2 * kKeyframes;
  algos::map_file::LoadedMapCapacities from_path;
  std::uint64_t capacity_bytes = 0;
  {
    const engine::AllocationScope scope;
    REQUIRE(algos::map_file::fitted_capacities(engine::loaded_map_capacities(options), path,
                                               from_path));
    capacity_bytes = scope.bytes();
  }
  std::vector<std::uint8_t> bytes;
  REQUIRE(read_input_file(path, algos::map_file::kMaxSavedMapBytes, bytes));
  const algos::map_file::LoadedMapCapacities from_bytes = algos::map_file::fitted_capacities(
      engine::loaded_map_capacities(options), bytes.data(), bytes.size());
  CHECK(from_path.max_keyframes == kKeyframes);
  CHECK(from_path.max_keyframes == from_bytes.max_keyframes);
  CHECK(from_path.graph.max_nodes == from_bytes.graph.max_nodes);
  CHECK(from_path.graph.max_edges == from_bytes.graph.max_edges);
  CHECK(from_path.features.capacity_keyframes == kKeyframes);
  CHECK(from_path.features.capacity_keyframes == from_bytes.features.capacity_keyframes);
  CHECK(from_path.max_grid_cells == from_bytes.max_grid_cells);
  CHECK(capacity_bytes <= 16384);
}
