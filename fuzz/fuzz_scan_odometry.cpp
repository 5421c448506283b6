// Fuzzes what turns raw sensor data into the map and the pose: scan extraction from a depth
// image and the occupancy-grid update, and dead reckoning on arbitrary IMU and encoder streams.
// First byte: bit 0 selects the part. Scan: depth sensor geometry, scan options, the grid and
// the pose, then depth values (any float now and then). Dead reckoning: options, then per update
// the encoder reading and up to 8 IMU samples (stamps, rates, any double now and then).
// abort() on any violated invariant:
//  - scan: every range is 0 (no return) or finite within [min_range_m, max_range_m], the count
//    returned is the number of returns; the grid update touches a bounded number of cells, keeps
//    every cell finite within the log-odds clamps and marks only cells of the grid dirty;
//  - dead reckoning: the pose, raw pose, distances, rotation and velocities stay finite
//    whatever the streams hold (a fault is reported, never integrated).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "algos/estimation/dead_reckoning.hpp"
#include "algos/mapping/occupancy_grid.hpp"
#include "algos/mapping/scan.hpp"
#include "fuzz/fuzz_input.hpp"

using namespace sae;
using namespace sae::algos;
using sae::fuzz::require;

namespace {

bool finite(const Pose2& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.yaw);
}

void fuzz_scan(fuzz::FuzzInput& in) {
  hal::DepthSensorInfo info;
  info.intrinsics.width_px = in.between(1, 96);
  info.intrinsics.height_px = in.between(1, 16);
  info.intrinsics.fx_px = in.real_or_raw(1.0, 200.0);
  info.intrinsics.fy_px = info.intrinsics.fx_px;
  info.intrinsics.cx_px = in.real_or_raw(0.0, info.intrinsics.width_px);
  info.intrinsics.cy_px = in.real_or_raw(0.0, info.intrinsics.height_px);
  info.min_range_m = in.real(0.0, 0.5);
  info.max_range_m = in.real(0.5, 8.0);
  info.mount = {in.real(-0.2, 0.2), in.real(-0.2, 0.2), in.real_or_raw(-kPi, kPi)};
  info.frame_rate_hz = 10.0;
  ScanOptions so;
  so.band_rows = in.between(1, 9);
  so.min_range_m = in.real(0.0, 0.5);
  so.max_range_m = in.real(0.5, 8.0);
  so.no_return_free_m = in.real(0.0, 4.0);
  so.no_return_neighbours = in.between(0, 6);
  ScanGeometry geometry;
  if (!geometry.configure(info, so)) return;  // refused with a reason: nothing to extract
  require(geometry.beam_count() == static_cast<std::size_t>(info.intrinsics.width_px));
  ScanExtractor extractor;
  require(static_cast<bool>(extractor.reserve(geometry)));

  OccupancyOptions go;
  go.resolution_m = in.real(0.02, 0.2);
  const int w = in.between(1, 80), h = in.between(1, 80);
  OccupancyGrid grid;
  require(static_cast<bool>(grid.reserve(go, w, h, Point2{0.0, 0.0})));
  const Pose2 pose{in.real_or_raw(-1.0, w * go.resolution_m + 1.0),
                   in.real_or_raw(-1.0, h * go.resolution_m + 1.0), in.real_or_raw(-4.0, 4.0)};

  hal::DepthFrame frame;
  frame.allocate(info.intrinsics);
  for (float& d : frame.depth_m) d = static_cast<float>(in.real_or_raw(-0.5, 9.0));
  std::vector<float> ranges(geometry.beam_count(), -1.0f);
  for (int scan = 0; scan < 3; ++scan) {
    const std::size_t valid = extractor.extract(geometry, frame, ranges.data());
    std::size_t returns = 0;
    for (float r : ranges) {
      require(r == 0.0f ||
              (std::isfinite(r) && r >= so.min_range_m - 1e-6 && r <= so.max_range_m + 1e-6));
      returns += r > 0.0f;
    }
    require(valid == returns);
    grid.clear_dirty();
    const std::size_t cells = integrate_scan(grid, geometry, pose, ranges.data());
    // Each beam walks at most its range (or no_return_free_m) in cells, with a few extra at the
    // ends; nothing is counted twice within a beam.
    const double reach_m = std::max(so.max_range_m, so.no_return_free_m) + 1.0;
    const double per_beam = 2.0 * reach_m / go.resolution_m + 4.0;
    require(static_cast<double>(cells) <= ranges.size() * per_beam);
    for (float v : grid.cells())
      require(std::isfinite(v) && v >= go.log_odds_min - 1e-6 && v <= go.log_odds_max + 1e-6);
    const CellBox& dirty = grid.dirty();
    if (!dirty.empty())
      require(dirty.min_x >= 0 && dirty.min_y >= 0 && dirty.max_x < w && dirty.max_y < h);
    for (float& d : frame.depth_m)
      if (in.remaining() > 0) d = static_cast<float>(in.real_or_raw(-0.5, 9.0));
  }
}

void fuzz_dead_reckoning(fuzz::FuzzInput& in) {
  DeadReckoningOptions o;
  o.wheel_base_m = in.real(0.1, 0.5);
  o.gyro_calibration_s = in.real(0.0, 1.0);
  o.max_wheel_step_m = in.real(0.01, 1.0);
  o.max_gyro_rate_rad_s = in.real(0.5, 20.0);
  DeadReckoning dr;
  if (!dr.configure(o)) return;
  hal::TimeNs t = 0;
  hal::WheelOdometry odometry;
  double left_m = 0.0, right_m = 0.0;
  hal::ImuSample samples[8];
  while (in.remaining() > 0) {
    const std::uint8_t e = in.u8();
    t += static_cast<hal::TimeNs>(in.u16()) * 100000;  // up to 6.5 s between updates
    if ((e & 0x80u) != 0) t -= static_cast<hal::TimeNs>(in.u16()) * 100000;  // back in time
    const std::size_t count = (e >> 1) % 9;
    for (std::size_t i = 0; i < count; ++i) {
      samples[i].stamp_ns = t - static_cast<hal::TimeNs>(count - i) * 10000000 +
                            static_cast<hal::TimeNs>(static_cast<std::int8_t>(in.u8())) * 1000000;
      for (int k = 0; k < 3; ++k) {
        samples[i].gyro_rad_s[k] = in.real_or_raw(-2.0, 2.0);
        samples[i].accel_m_s2[k] = in.real_or_raw(-20.0, 20.0);
      }
    }
    odometry.stamp_ns = (e & 0x40u) != 0 ? static_cast<hal::TimeNs>(in.u32()) * 1000 : t;
    // Cumulative wheel distances; a non-finite reading is passed on once, then the encoder
    // restarts at 0 (as a reset MCU would).
    odometry.left_wheel_m = (e & 0x20u) != 0 ? 0.0 : left_m + in.real_or_raw(-0.05, 0.1);
    odometry.right_wheel_m = right_m + in.real_or_raw(-0.05, 0.1);
    left_m = std::isfinite(odometry.left_wheel_m) ? odometry.left_wheel_m : 0.0;
    right_m = std::isfinite(odometry.right_wheel_m) ? odometry.right_wheel_m : 0.0;
    if (!dr.calibrated() && (e & 1u) != 0) {
      dr.calibrate(samples, count);
    } else {
      dr.update(odometry, (e & 0x10u) == 0, samples, count);
    }
    require(finite(dr.pose()) && finite(dr.raw_pose()));
    require(std::isfinite(dr.distance_m()) && std::isfinite(dr.raw_distance_m()));
    require(std::isfinite(dr.rotation_rad()) && std::isfinite(dr.gyro_bias_rad_s()));
    require(std::isfinite(dr.linear_velocity_m_s()) && std::isfinite(dr.angular_velocity_rad_s()));
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  fuzz::FuzzInput in(data + 1, size - 1);
  if ((data[0] & 1u) == 0)
    fuzz_scan(in);
  else
    fuzz_dead_reckoning(in);
  return 0;
}
