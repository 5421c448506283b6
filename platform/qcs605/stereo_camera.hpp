#pragma once
// The stereo camera: rectified 8-bit grey images, either from two capture nodes whose frames are
// paired by timestamp within a tolerance, or from one node delivering both images side by side
// (left half, right half) in each frame.
#include <cstdint>
#include <vector>

#include "hal/stereo_camera.hpp"
#include "platform/qcs605/frame_source.hpp"

namespace sae::qcs605 {

struct StereoCounters {
  std::uint64_t pairs = 0;          // pairs delivered
  std::uint64_t skew_rejected = 0;  // reads whose newest left and right were too far apart
  std::uint64_t size_mismatches = 0;
  std::uint64_t faults = 0;
  hal::TimeNs worst_skew_ns = 0;  // of the delivered pairs
};

class Qcs605StereoCamera final : public hal::StereoCamera {
 public:
  // Two nodes; each frame is one image of info.intrinsics' size. The pair's stamp is the later
  // of the two.
  Qcs605StereoCamera(FrameSource& left, FrameSource& right, const hal::StereoCameraInfo& info,
                     hal::TimeNs pairing_tolerance_ns);
  // One node; each frame is 2 * width_px wide, the left image in its left half.
  Qcs605StereoCamera(FrameSource& side_by_side, const hal::StereoCameraInfo& info);

  hal::StereoCameraInfo info() const override { return info_; }
  hal::ReadResult read(hal::StereoFrame& frame) override;
  const StereoCounters& counters() const { return counters_; }

 private:
  struct Staged {
    std::vector<std::uint8_t> pixels;
    hal::TimeNs stamp_ns = 0;
    std::uint32_t sequence = 0;
    bool valid = false;
  };
  // Copies the newest frame of one side into its staging image (reserved at construction), so
  // a frame that arrived before its partner is still there when the partner comes.
  hal::ReadResult stage(FrameSource& source, Staged& staged);
  bool copy_image(const FrameView& view, int first_column, std::uint8_t* out) const;

  FrameSource* left_;
  FrameSource* right_;
  hal::StereoCameraInfo info_;
  hal::TimeNs tolerance_ns_ = 0;
  Staged staged_left_, staged_right_;
  hal::TimeNs last_pair_stamp_ns_ = 0;
  bool delivered_any_ = false;
  StereoCounters counters_;
};

}  // namespace sae::qcs605
