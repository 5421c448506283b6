// The simulated depth sensor: its HAL face (SimDepth) and its model, ray casting through the
// world raster with range noise, dropouts and the fault windows (SimBackend::render_depth).
#include <algorithm>
#include <cmath>

#include "platform/sim/sim_backend.hpp"
#include "platform/sim/world_ray.hpp"

namespace sae::sim {

namespace detail {

hal::DepthSensorInfo SimDepth::info() const { return backend_.depth_info_; }
hal::ReadResult SimDepth::read(hal::DepthFrame& frame) {
  SimBackend& b = backend_;
  if (b.read_refused(b.options_.faults.depth_fault, b.faults_.counters().depth_fault_reads))
    return hal::ReadResult::fault;
  if (b.depth_sequence_ == b.depth_read_sequence_) return hal::ReadResult::no_new_data;
  if (frame.depth_m.size() != b.depth_frame_.size()) return hal::ReadResult::fault;
  std::copy(b.depth_frame_.begin(), b.depth_frame_.end(), frame.depth_m.begin());
  frame.width_px = b.depth_info_.intrinsics.width_px;
  frame.height_px = b.depth_info_.intrinsics.height_px;
  frame.stamp_ns = b.depth_stamp_ns_;
  frame.sequence = b.depth_sequence_;
  b.depth_read_sequence_ = b.depth_sequence_;
  return hal::ReadResult::new_data;
}

}  // namespace detail

double SimBackend::cast_ray(const Point2& from, double angle_rad, double max_range_m,
                            double& incidence_rad) const {
  const double dx = std::cos(angle_rad), dy = std::sin(angle_rad);
  WorldRay ray(world_, from, dx, dy);
  incidence_rad = 0.0;
  if (world_.occupied_cell(ray.column(), ray.row())) return 0.0;
  const double max_t = max_range_m / world_.resolution_m;
  while (true) {
    const double t = ray.step();
    if (t > max_t) return -1.0;
    if (world_.occupied_cell(ray.column(), ray.row())) {
      // The face normal is along x for an x crossing, along y otherwise.
      incidence_rad = std::acos(std::min(1.0, ray.crossed_x() ? std::abs(dx) : std::abs(dy)));
      return t * world_.resolution_m;
    }
  }
}

void SimBackend::render_noiseless(const Pose2& sensor_pose, float* depth_z_m) const {
  const DepthSimOptions& d = options_.depth;
  if (!initialised_) return;  // the ray table exists only after init()
  for (int c = 0; c < d.width_px; ++c) {
    const double relative = depth_ray_angle_[c];
    const double cos_relative = std::cos(relative);
    double incidence = 0.0;
    const double range = cast_ray(sensor_pose.position(), sensor_pose.yaw + relative,
                                  d.max_range_m / cos_relative, incidence);
    const double z = range * cos_relative;
    const bool valid = range >= 0.0 && z >= d.min_range_m && z <= d.max_range_m &&
                       incidence <= d.grazing_dropout_angle_rad;
    depth_z_m[c] = valid ? static_cast<float>(z) : 0.0f;
  }
}

void SimBackend::render_depth(hal::TimeNs t_ns) {
  const DepthSimOptions& d = options_.depth;
  const Pose2 sensor = pose_.compose(d.mount);
  render_noiseless(sensor, depth_planar_.data());
  const FaultOptions& f = options_.faults;
  // One draw each per frame, whether the faults are on or not.
  const bool dropped = faults_.drop_depth_frame();
  const bool max_range_drawn = faults_.max_range_depth_frame();
  const bool blackout = f.depth_blackout.contains(t_ns) || dropped;
  const bool max_range = !blackout && (f.depth_max_range.contains(t_ns) || max_range_drawn);
  if (f.depth_blackout.contains(t_ns))
    ++faults_.counters().depth_blackout_frames;
  else if (dropped)
    ++faults_.counters().depth_dropout_frames;
  if (max_range) ++faults_.counters().depth_max_range_frames;
  for (int row = 0; row < d.height_px; ++row) {
    for (int c = 0; c < d.width_px; ++c) {
      // Draws happen for every pixel so that the stream does not depend on the scene.
      const double n = depth_random_.normal();
      const bool dropout = depth_random_.bernoulli(d.random_dropout_probability);
      const double z = depth_planar_[c];
      float value = 0.0f;
      if (max_range) {
        value = static_cast<float>(d.max_range_m);
      } else if (z > 0.0 && !dropout && !blackout) {
        const double noisy = z + n * (d.noise_sigma_base_m + d.noise_sigma_quadratic_per_m * z * z);
        value = noisy > 0.0 ? static_cast<float>(noisy) : 0.0f;
      }
      depth_frame_[static_cast<std::size_t>(row) * d.width_px + c] = value;
    }
  }
  depth_stamp_ns_ = t_ns;
  ++depth_sequence_;
}

}  // namespace sae::sim
