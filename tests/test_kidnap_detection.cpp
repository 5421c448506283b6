// Kidnap detection (issue 18): a depth scan judged against the map around the predicted pose
// (algos/mapping/scan_agreement) and the sudden break of agreement (algos/estimation/
// kidnap_detector), on hand-built maps and scan streams.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "algos/estimation/kidnap_detector.hpp"
#include "algos/mapping/scan.hpp"
#include "algos/mapping/scan_agreement.hpp"
#include "tests/test_planning_grids.hpp"

using namespace sae;
using namespace sae::algos;

namespace {

// 31 beams over about +-27 degrees, the sensor at the base centre.
struct Fan {
  hal::DepthSensorInfo info;
  ScanGeometry geometry;
  Fan() {
    info.intrinsics = {31, 1, 30.0, 30.0, 15.5, 0.0};
    info.min_range_m = 0.1;
    info.max_range_m = 4.0;
    REQUIRE(geometry.configure(info, test::one_row_scan(info)));
    REQUIRE(geometry.beam_count() == 31);
  }
  // Ranges to a wall across the view at x = wall_x_m, seen from (x_m, 0) facing +x.
  std::vector<float> wall_ranges(double wall_x_m, double x_m) const {
    std::vector<float> ranges(geometry.beam_count());
    for (std::size_t b = 0; b < ranges.size(); ++b)
      ranges[b] = static_cast<float>((wall_x_m - x_m) / std::cos(geometry.bearing_rad(b)));
    return ranges;
  }
};

// A 5 cm grid whose wall at x = 2 m was seen six times from the origin: the cells before it are
// confidently free (6 x -0.4 = -2.4), the wall occupied.
OccupancyGrid mapped_wall(const Fan& fan) {
  OccupancyGrid grid = test::centred_grid(0.05, 8.0, 8.0);
  const std::vector<float> ranges = fan.wall_ranges(2.0, 0.0);
  for (int k = 0; k < 6; ++k)
    integrate_scan(grid, fan.geometry, Pose2{0.0, 0.0, 0.0}, ranges.data());
  return grid;
}

}  // namespace

TEST_CASE("scan agreement: a scan from where the pose says agrees; one from 0.5 m off does not") {
  const Fan fan;
  const OccupancyGrid grid = mapped_wall(fan);
  const ScanAgreementOptions options;  // 2 cells (0.1 m) of tolerance, confident at -2
  const Pose2 predicted{0.0, 0.0, 0.0};

  // The base is where its pose says: every beam ends on the mapped wall.
  std::vector<float> ranges = fan.wall_ranges(2.0, 0.0);
  ScanAgreement a = scan_agreement(grid, fan.geometry, predicted, ranges.data(), options);
  CHECK(a.judged == 31);
  CHECK(a.contradicting == 0);
  CHECK(a.work_units > 0);
  CHECK(a.work_units <= scan_agreement_work_bound(fan.geometry, options));

  // Drift under the tolerance (the base 4 cm further than its pose): still agrees.
  ranges = fan.wall_ranges(2.0, 0.04);
  a = scan_agreement(grid, fan.geometry, predicted, ranges.data(), options);
  CHECK(a.judged == 31);
  CHECK(a.contradicting == 0);

  // Pushed 0.5 m ahead unseen: the wall is 1.5 m away, where the map has seen clear six times.
  // Every end the map is sure of contradicts it (22 of the 31 here); the rest fall between the
  // mapping beams' cells, which 1.5 m out are about a cell apart, never seen: unknown.
  ranges = fan.wall_ranges(2.0, 0.5);
  a = scan_agreement(grid, fan.geometry, predicted, ranges.data(), options);
  CHECK(a.judged >= 20);
  CHECK(a.contradicting == a.judged);

  // Pulled 0.5 m back: the ends lie behind the wall, where the map knows nothing: not judged.
  ranges = fan.wall_ranges(2.0, -0.5);
  a = scan_agreement(grid, fan.geometry, predicted, ranges.data(), options);
  CHECK(a.judged == 0);
  CHECK(a.contradicting == 0);

  // Beams without a return say nothing either.
  std::vector<float> none(31, 0.0f);
  a = scan_agreement(grid, fan.geometry, predicted, none.data(), options);
  CHECK(a.judged == 0);

  // Weak evidence is not sure: a map that saw the space clear only once judges nothing there.
  OccupancyOptions o = grid.options();
  OccupancyGrid once;
  REQUIRE(once.reserve(o));
  const std::vector<float> far = fan.wall_ranges(3.0, 0.0);
  integrate_scan(once, fan.geometry, predicted, far.data());  // free to 3 m once (-0.4)
  ranges = fan.wall_ranges(2.0, 0.0);
  a = scan_agreement(once, fan.geometry, predicted, ranges.data(), options);
  CHECK(a.judged == 0);

  ScanAgreementOptions bad;
  bad.tolerance_cells = 11;
  CHECK_FALSE(bad.validate());
}

TEST_CASE(
    "kidnap detector: a sudden break after agreement counts once; clean and drifting do not") {
  KidnapDetector d;
  REQUIRE(d.configure(KidnapDetectorOptions{}));  // 20 beams, 0.1 / 0.5, 10 agreeing, 1 breaking

  // Clean: a long stream of agreeing scans (up to the 10 % of beams noise and edges give).
  for (int k = 0; k < 1000; ++k) CHECK_FALSE(d.update(100, k % 11));
  CHECK(d.detections() == 0);
  // Scans between agreeing and breaking (a view partly on ground the map got wrong) are none.
  CHECK_FALSE(d.update(100, 30));
  CHECK_FALSE(d.update(100, 49));
  for (int k = 0; k < 20; ++k) CHECK_FALSE(d.update(100, 2));
  CHECK(d.detections() == 0);

  // The kidnap: a breaking scan once armed; detected on it, once.
  CHECK(d.update(100, 90));
  CHECK(d.detections() == 1);
  for (int k = 0; k < 5; ++k) CHECK_FALSE(d.update(100, 90));
  CHECK(d.detections() == 1);
  CHECK(d.last_fraction() == Approx(0.9));
  // Re-armed after ten agreeing scans, a second break counts again (the same kidnap seen again
  // where the map is older: nothing corrects the pose yet).
  for (int k = 0; k < 9; ++k) CHECK_FALSE(d.update(100, 0));
  CHECK_FALSE(d.update(100, 60));  // nine agreeing scans do not arm
  for (int k = 0; k < 10; ++k) CHECK_FALSE(d.update(100, 0));
  CHECK(d.update(100, 60));
  CHECK(d.detections() == 2);

  // With breaking_scans 2, one breaking scan alone is no kidnap; two in a row are.
  KidnapDetectorOptions two;
  two.breaking_scans = 2;
  KidnapDetector d2;
  REQUIRE(d2.configure(two));
  for (int k = 0; k < 10; ++k) CHECK_FALSE(d2.update(100, 0));
  CHECK_FALSE(d2.update(100, 80));
  CHECK_FALSE(d2.update(100, 0));
  CHECK_FALSE(d2.update(100, 80));
  CHECK(d2.update(100, 80));
  CHECK(d2.detections() == 1);

  // Scans judging fewer than 20 beams (new ground) neither break nor arm.
  KidnapDetector fresh;
  REQUIRE(fresh.configure(KidnapDetectorOptions{}));
  for (int k = 0; k < 100; ++k) CHECK_FALSE(fresh.update(19, 19));
  // Not armed at start-up: the first scans have nothing to agree with.
  CHECK_FALSE(fresh.update(100, 100));
  CHECK(fresh.detections() == 0);

  // Drift: the contradicting share grows a little a scan from 0 to 1; it passes through the band
  // between agreeing and breaking for more than two scans, which disarms.
  KidnapDetector drift;
  REQUIRE(drift.configure(KidnapDetectorOptions{}));
  for (int k = 0; k < 20; ++k) CHECK_FALSE(drift.update(100, 0));
  for (int k = 0; k <= 100; k += 5) CHECK_FALSE(drift.update(100, static_cast<std::size_t>(k)));
  CHECK(drift.detections() == 0);

  // Disabled: never.
  KidnapDetectorOptions off;
  off.enabled = false;
  KidnapDetector none;
  REQUIRE(none.configure(off));
  for (int k = 0; k < 20; ++k) none.update(100, 0);
  CHECK_FALSE(none.update(100, 100));
  CHECK_FALSE(none.update(100, 100));
  CHECK(none.detections() == 0);

  KidnapDetectorOptions bad;
  bad.agreeing_fraction = 0.6;  // above the contradicting fraction
  CHECK_FALSE(bad.validate());
}
