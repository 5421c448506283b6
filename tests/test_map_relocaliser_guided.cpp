// The guided relocalisation of algos/perception/map_relocaliser.hpp (issue 15) without a match:
// which saved keyframes a query looks at (counted in windows of saved_keyframes_per_tick = 8 per
// step), the lost state after lost_after_failed_queries guided failures, and a lost query's sweep
// of lost_sweep_slots more saved keyframes that goes on from where the previous one stopped. Saved
// keyframe i stands at (0.5 i, 0); 0..19 face +x, 20..39 face -x. The query's descriptors are the
// complement of the saved ones, so no window has a match and every query fails.
#include <catch2/catch.hpp>

#include "algos/perception/map_relocaliser.hpp"

using namespace sae;

namespace {
constexpr std::size_t kSaved = 40;

algos::KeyframeFeatures features(std::uint8_t byte) {
  algos::KeyframeFeatures f;
  f.reserve(64);
  algos::Descriptor d;
  for (auto& b : d.bytes) b = byte;
  for (int i = 0; i < 40; ++i) {
    algos::Keypoint k;
    k.u_px = static_cast<float>(10 * i);
    k.v_px = 20.0f;
    REQUIRE(f.add(k, d));
  }
  return f;
}

struct Fixture {
  algos::FeatureStore store;
  Pose2 poses[kSaved];
  algos::MapRelocaliser relocaliser;
  algos::KeyframeFeatures query = features(0xFF);
  explicit Fixture(algos::RelocalisationOptions o) {
    algos::FeatureStoreOptions so;
    so.capacity_keyframes = kSaved;
    so.max_features = 64;
    REQUIRE(store.reserve(so));
    const algos::KeyframeFeatures saved = features(0x00);
    for (std::size_t i = 0; i < kSaved; ++i) {
      REQUIRE(store.add(static_cast<std::uint32_t>(i), saved) == algos::StoreResult::stored);
      poses[i] = {0.5 * static_cast<double>(i), 0.0, i < 20 ? 0.0 : kPi};
    }
    REQUIRE(relocaliser.reserve(o, algos::LoopClosureOptions{}, 64, Pose2{}));
  }
  // Runs one query to its end; returns the steps it took.
  int query_at(const Pose2& predicted, std::uint32_t keyframe = 0) {
    REQUIRE(relocaliser.begin(keyframe, query, predicted, store, poses));
    int steps = 0;
    while (relocaliser.busy() && steps < 1000) {
      relocaliser.step(store, poses);
      ++steps;
    }
    return steps;
  }
};

algos::RelocalisationOptions guided() {
  algos::RelocalisationOptions o;
  o.guided_search = true;
  return o;
}
}  // namespace

TEST_CASE("a guided query looks at the saved keyframes near the prediction, facing its way") {
  Fixture f(guided());
  // Within 2.5 m of (5, 0) facing +x: keyframes 5..15, 11 of them: 2 windows.
  CHECK(f.query_at({5.0, 0.0, 0.0}) == 2);
  // Near (12, 0): keyframes 19..29 are within 2.5 m, only 19 faces +x: 1 window.
  CHECK(f.query_at({12.0, 0.0, 0.0}) == 1);
  // The same place facing -x: 20..29, 10 of them: 2 windows.
  CHECK(f.query_at({12.0, 0.0, kPi}) == 2);
  // Nothing near: the query ends in its first step.
  CHECK(f.query_at({100.0, 0.0, 0.0}) == 1);
  CHECK(f.relocaliser.counters().guided_queries == 4);
  CHECK(f.relocaliser.counters().failed == 4);
  CHECK_FALSE(f.relocaliser.lost());
}

TEST_CASE("the candidate list keeps the nearest prior_candidates") {
  algos::RelocalisationOptions o = guided();
  o.prior_radius_m = 50.0;
  o.prior_max_yaw_rad = 3.2;  // every keyframe qualifies
  o.prior_candidates = 20;
  Fixture f(o);
  CHECK(f.query_at({5.0, 0.0, 0.0}) == 3);  // 20 of the 40: 3 windows (8 + 8 + 4)
}

TEST_CASE("after lost_after_failed_queries guided failures a query also sweeps the map") {
  Fixture f(guided());
  for (int i = 0; i < 5; ++i) f.query_at({5.0, 0.0, 0.0});
  CHECK_FALSE(f.relocaliser.lost());
  f.query_at({5.0, 0.0, 0.0});  // the 6th failure in a row
  CHECK(f.relocaliser.lost());
  CHECK(f.relocaliser.counters().lost_episodes == 1);
  // Lost: the 2 windows near the prediction, then 96 saved keyframes (12 windows; the 40-keyframe
  // map wraps round) from the sweep's start.
  CHECK(f.query_at({5.0, 0.0, 0.0}) == 2 + 12);
  CHECK(f.relocaliser.counters().lost_queries == 1);
  // Nothing near the prediction: the sweep alone, 12 windows.
  CHECK(f.query_at({100.0, 0.0, 0.0}) == 12);
  CHECK(f.relocaliser.counters().lost_queries == 2);
  CHECK(f.relocaliser.counters().lost_episodes == 1);  // still the same episode
  CHECK(f.relocaliser.counters().queries == 8);
  CHECK(f.relocaliser.counters().failed == 8);
}

TEST_CASE("without guided_search the prior is ignored: the full search of every saved keyframe") {
  Fixture f(algos::RelocalisationOptions{});
  CHECK(f.query_at({100.0, 0.0, 0.0}) == 5);  // 40 keyframes, 5 windows
  CHECK(f.relocaliser.counters().full_queries == 1);
  CHECK(f.relocaliser.counters().guided_queries == 0);
  for (int i = 0; i < 10; ++i) f.query_at({100.0, 0.0, 0.0});
  CHECK_FALSE(f.relocaliser.lost());
}

TEST_CASE("the guided options are validated by name") {
  algos::RelocalisationOptions o;
  o.prior_candidates = 0;
  const Status s = o.validate();
  REQUIRE(!s);
  CHECK(s.message().find("relocalisation.prior_candidates") != std::string::npos);
  o = algos::RelocalisationOptions{};
  o.prior_radius_m = 0.0;
  CHECK(o.validate().message().find("relocalisation.prior_radius_m") != std::string::npos);
}
