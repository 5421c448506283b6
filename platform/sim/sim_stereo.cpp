// The simulated stereo camera's HAL face (SimStereo): capture times on the frame grid, lost
// captures, auto-exposure, and the images from the renderer (stereo_renderer.cpp).
#include <algorithm>

#include "platform/sim/sim_backend.hpp"

namespace sae::sim {

namespace detail {

hal::StereoCameraInfo SimStereo::info() const { return backend_.stereo_info_; }
hal::ReadResult SimStereo::read(hal::StereoFrame& frame) {
  SimBackend& b = backend_;
  if (!b.initialised_ || !b.options_.stereo.enabled) return hal::ReadResult::no_new_data;
  if (b.read_fails(b.options_.faults.stereo_fault, b.faults_.counters().stereo_fault_reads))
    return hal::ReadResult::fault;
  if (b.now_ns_ < b.stereo_times_.next_ns) return hal::ReadResult::no_new_data;
  if (b.faults_.drop_stereo_frame()) {
    // The capture is lost; the next one is a frame period later.
    ++b.faults_.counters().stereo_frames_dropped;
    b.stereo_times_.move_past(b.now_ns_);
    return hal::ReadResult::no_new_data;
  }
  const StereoSimOptions& s = b.options_.stereo;
  b.exposure_ = std::clamp(b.exposure_ + s.exposure_step_sigma * b.exposure_random_.normal(),
                           s.exposure_min, s.exposure_max);
  const Pose2 camera_pose = b.pose_.compose(s.mount);
  if (b.stereo_renderer_.render(camera_pose, b.exposure_, frame) != RenderResult::rendered)
    return hal::ReadResult::fault;  // frame not allocated to the camera size
  frame.stamp_ns = b.now_ns_;
  // The next capture is the first frame-grid time after now.
  b.stereo_times_.move_past(b.now_ns_);
  return hal::ReadResult::new_data;
}

}  // namespace detail

}  // namespace sae::sim
