// Saving / loading the visual map, its error messages, and relocalisation against a loaded map.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "algos/perception/feature_store_io.hpp"
#include "algos/perception/keyframe_perception.hpp"
#include "algos/perception/loop_closure.hpp"
#include "platform/sim/sim_backend.hpp"
#include "platform/sim/stereo_renderer.hpp"
#include "tests/support.hpp"
#include "tests/test_stereo_support.hpp"

using namespace sae;

namespace {

std::vector<unsigned char> read_all(const std::string& path) {
  std::vector<unsigned char> data;
  std::FILE* f = std::fopen(path.c_str(), "rb");
  REQUIRE(f != nullptr);
  int c;
  while ((c = std::fgetc(f)) != EOF) data.push_back(static_cast<unsigned char>(c));
  std::fclose(f);
  return data;
}

void write_all(const std::string& path, const std::vector<unsigned char>& data) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  REQUIRE(f != nullptr);
  if (!data.empty()) std::fwrite(data.data(), 1, data.size(), f);
  std::fclose(f);
}

// A lighthouse of 8 views at the start of a generated home.
struct MapFixture {
  hal::StereoCameraInfo camera = test::default_camera();
  sim::World home = test::generated_home(1);
  sim::StereoRenderer renderer;
  algos::KeyframePerception perception;
  algos::FeatureStore store;
  hal::StereoFrame frame;
  algos::KeyframeFeatures features;
  Pose2 poses[8];
  MapFixture() {
    REQUIRE(renderer.init(home, camera, {}, 41));
    REQUIRE(perception.configure({}, camera));
    REQUIRE(store.reserve({16, 500}));
    frame.allocate(camera.intrinsics);
    features.reserve(500);
    for (int k = 0; k < 8; ++k) {
      poses[k] = {home.start.x, home.start.y, wrap_angle(home.start.yaw + k * kPi / 4)};
      view(poses[k]);
      REQUIRE(store.add(static_cast<std::uint32_t>(100 + k), features) ==
              algos::StoreResult::stored);
    }
  }
  void view(const Pose2& pose) {
    REQUIRE(renderer.render(pose, 1.0, frame) == sim::RenderResult::rendered);
    perception.process(frame, features);
  }
  // Saves the store to `path` and loads it back into `loaded`, reserved as the store is.
  void save_and_load(const std::string& path, algos::FeatureStore& loaded) const {
    REQUIRE(algos::save_feature_store(store, path));
    REQUIRE(loaded.reserve({16, 500}));
    REQUIRE(algos::load_feature_store(path, loaded));
  }
};

}  // namespace

TEST_CASE("a saved feature store loads back identically") {
  MapFixture f;
  const std::string path = test::temporary_dir("perception_map_io") + "/map.feat";
  algos::FeatureStore loaded;
  f.save_and_load(path, loaded);
  REQUIRE(loaded.size() == f.store.size());
  for (std::size_t i = 0; i < loaded.size(); ++i) {
    CHECK(loaded.keyframe_id(i) == f.store.keyframe_id(i));
    const algos::KeyframeFeatures& a = f.store.features(i);
    const algos::KeyframeFeatures& b = loaded.features(i);
    REQUIRE(a.size() == b.size());
    for (std::size_t j = 0; j < a.size(); ++j) {
      CHECK(algos::hamming_distance(a.descriptor(j), b.descriptor(j)) == 0);
      CHECK(a.point(j).valid == b.point(j).valid);
      CHECK(a.point(j).x_m == b.point(j).x_m);
      CHECK(a.point(j).disparity_px == b.point(j).disparity_px);
    }
  }
  // Save -> load -> save gives the same bytes.
  const std::string again = test::temporary_dir("perception_map_io_again") + "/map.feat";
  REQUIRE(algos::save_feature_store(loaded, again));
  CHECK(read_all(path) == read_all(again));
}

TEST_CASE("bad map files are refused with the file and the byte offset") {
  MapFixture f;
  const std::string dir = test::temporary_dir("perception_map_bad");
  const std::string good = dir + "/good.feat";
  REQUIRE(algos::save_feature_store(f.store, good));
  const std::vector<unsigned char> bytes = read_all(good);
  algos::FeatureStore store;
  REQUIRE(store.reserve({16, 500}));
  const auto load = [&](const std::vector<unsigned char>& data) {
    const std::string path = dir + "/bad.feat";
    write_all(path, data);
    store.clear();
    return algos::load_feature_store(path, store);
  };
  Status s = algos::load_feature_store(dir + "/missing.feat", store);
  CHECK_FALSE(s);
  CHECK(s.message().find("missing.feat: cannot open") != std::string::npos);

  std::vector<unsigned char> data = bytes;
  data[0] = 'X';
  s = load(data);
  CHECK(s.message().find("bad.feat: byte 0: not a feature store") != std::string::npos);

  data = bytes;
  data[8] = 1;  // version 1 (its records held keypoints)
  s = load(data);
  CHECK(s.message().find("unsupported version 1 (expected 2)") != std::string::npos);

  data.assign(bytes.begin(), bytes.begin() + 12);
  s = load(data);
  CHECK(s.message().find("truncated header") != std::string::npos);

  data.assign(bytes.begin(), bytes.end() - 10);
  s = load(data);
  CHECK_FALSE(s);
  CHECK(s.message().find("keyframe 7, feature") != std::string::npos);
  CHECK(s.message().find("truncated") != std::string::npos);
  CHECK(store.size() == 7);  // the complete keyframes before the bad one were added

  data = bytes;
  data.push_back(0);
  s = load(data);
  CHECK(s.message().find("trailing bytes") != std::string::npos);

  algos::FeatureStore small;
  REQUIRE(small.reserve({4, 500}));
  s = algos::load_feature_store(good, small);
  CHECK(s.message().find("8 keyframes do not fit the store (4 slots free)") != std::string::npos);

  algos::FeatureStore narrow;
  REQUIRE(narrow.reserve({16, 10}));
  s = algos::load_feature_store(good, narrow);
  CHECK(s.message().find("exceed the store's slot size") != std::string::npos);

  // A NaN depth in a valid point of keyframe 0, feature 0 (x_m sits after the descriptor: 24
  // header bytes + 8 keyframe bytes + 32).
  data = bytes;
  const std::size_t x_offset = 24 + 8 + 32;
  const float nan = std::nanf("");
  std::memcpy(&data[x_offset], &nan, 4);
  data[x_offset + 16] = 1;  // valid
  s = load(data);
  CHECK(s.message().find("keyframe 0, feature 0: non-finite") != std::string::npos);
}

TEST_CASE("relocalisation against a loaded map finds the view and the pose") {
  MapFixture f;
  algos::FeatureStore map;
  f.save_and_load(test::temporary_dir("perception_reloc") + "/map.feat", map);
  algos::LoopCandidateOptions window;
  window.max_appearance_checks = 3;  // scan the 8 keyframes in three calls
  window.max_candidates = 1;
  algos::Relocaliser relocaliser;
  REQUIRE(relocaliser.configure(window, {}, 500));
  // A new run, somewhere near the start, looking about the way keyframe 2 looked.
  const Pose2 truth{f.home.start.x - 0.15, f.home.start.y + 0.2,
                    wrap_angle(f.home.start.yaw + 2 * kPi / 4 + 0.1)};
  f.view(truth);
  algos::RelocalisationResult best;
  std::size_t slot = 0;
  int calls = 0;
  do {
    const algos::RelocalisationResult r = relocaliser.relocalise(f.features, map, slot);
    if (r.found && (!best.found || r.matches > best.matches)) best = r;
    slot = r.next_slot;
    ++calls;
  } while (slot != 0);
  CHECK(calls == 3);
  REQUIRE(best.found);
  CHECK((best.slot == 2 || best.slot == 1 || best.slot == 3));
  const Pose2 expected = f.poses[best.slot].between(truth);
  CHECK(std::hypot(best.closure.relative.x - expected.x, best.closure.relative.y - expected.y) <
        0.05);
  CHECK(std::abs(wrap_angle(best.closure.relative.yaw - expected.yaw)) < 2.0 * kPi / 180.0);
  // An empty map or a start beyond it finds nothing.
  algos::FeatureStore empty;
  REQUIRE(empty.reserve({1, 500}));
  CHECK_FALSE(relocaliser.relocalise(f.features, empty, 0).found);
  CHECK_FALSE(relocaliser.relocalise(f.features, map, 99).found);
}
