#include "platform/qcs605/stereo_camera.hpp"

#include <algorithm>
#include <cstring>

namespace sae::qcs605 {

Qcs605StereoCamera::Qcs605StereoCamera(FrameSource& left, FrameSource& right,
                                       const hal::StereoCameraInfo& info,
                                       hal::TimeNs pairing_tolerance_ns)
    : left_(&left), right_(&right), info_(info), tolerance_ns_(pairing_tolerance_ns) {
  staged_left_.pixels.assign(info.intrinsics.pixel_count(), 0);
  staged_right_.pixels.assign(info.intrinsics.pixel_count(), 0);
}

Qcs605StereoCamera::Qcs605StereoCamera(FrameSource& side_by_side, const hal::StereoCameraInfo& info)
    : left_(&side_by_side), right_(nullptr), info_(info) {}

bool Qcs605StereoCamera::copy_image(const FrameView& view, int first_column,
                                    std::uint8_t* out) const {
  const int width = info_.intrinsics.width_px, height = info_.intrinsics.height_px;
  const int needed_width = right_ ? width : 2 * width;
  if (view.width_px != needed_width || view.height_px != height) return false;
  for (int row = 0; row < height; ++row)
    std::memcpy(out + static_cast<std::size_t>(row) * static_cast<std::size_t>(width),
                view.data + static_cast<std::size_t>(row) * view.stride_bytes +
                    static_cast<std::size_t>(first_column),
                static_cast<std::size_t>(width));
  return true;
}

hal::ReadResult Qcs605StereoCamera::stage(FrameSource& source, Staged& staged) {
  FrameView view;
  const hal::ReadResult result = source.latest(view);
  if (result != hal::ReadResult::new_data) return result;
  if (!copy_image(view, 0, staged.pixels.data())) {
    ++counters_.size_mismatches;
    return hal::ReadResult::fault;
  }
  staged.stamp_ns = view.stamp_ns;
  staged.sequence = view.sequence;
  staged.valid = true;
  return hal::ReadResult::new_data;
}

hal::ReadResult Qcs605StereoCamera::read(hal::StereoFrame& frame) {
  const std::size_t pixels = info_.intrinsics.pixel_count();
  if (frame.left.size() != pixels || frame.right.size() != pixels) {
    ++counters_.size_mismatches;
    return hal::ReadResult::fault;
  }
  if (!right_) {
    FrameView view;
    const hal::ReadResult result = left_->latest(view);
    if (result != hal::ReadResult::new_data) {
      counters_.faults += result == hal::ReadResult::fault ? 1 : 0;
      return result;
    }
    if (!copy_image(view, 0, frame.left.data()) ||
        !copy_image(view, info_.intrinsics.width_px, frame.right.data())) {
      ++counters_.size_mismatches;
      return hal::ReadResult::fault;
    }
    frame.stamp_ns = view.stamp_ns;
    frame.sequence = view.sequence;
    ++counters_.pairs;
    return hal::ReadResult::new_data;
  }

  const hal::ReadResult left_result = stage(*left_, staged_left_);
  const hal::ReadResult right_result = stage(*right_, staged_right_);
  if (left_result == hal::ReadResult::fault || right_result == hal::ReadResult::fault) {
    ++counters_.faults;
    return hal::ReadResult::fault;
  }
  if (left_result == hal::ReadResult::no_new_data && right_result == hal::ReadResult::no_new_data)
    return hal::ReadResult::no_new_data;
  if (!staged_left_.valid || !staged_right_.valid) return hal::ReadResult::no_new_data;
  const hal::TimeNs skew_ns = staged_left_.stamp_ns > staged_right_.stamp_ns
                                  ? staged_left_.stamp_ns - staged_right_.stamp_ns
                                  : staged_right_.stamp_ns - staged_left_.stamp_ns;
  if (skew_ns > tolerance_ns_) {
    // The older side's partner has not arrived yet (or was dropped); its newer frame pairs on a
    // later read.
    ++counters_.skew_rejected;
    return hal::ReadResult::no_new_data;
  }
  const hal::TimeNs stamp_ns = std::max(staged_left_.stamp_ns, staged_right_.stamp_ns);
  if (delivered_any_ && stamp_ns <= last_pair_stamp_ns_) return hal::ReadResult::no_new_data;
  std::memcpy(frame.left.data(), staged_left_.pixels.data(), pixels);
  std::memcpy(frame.right.data(), staged_right_.pixels.data(), pixels);
  frame.stamp_ns = stamp_ns;
  frame.sequence = staged_left_.sequence;
  last_pair_stamp_ns_ = stamp_ns;
  delivered_any_ = true;
  counters_.worst_skew_ns = std::max(counters_.worst_skew_ns, skew_ns);
  ++counters_.pairs;
  return hal::ReadResult::new_data;
}

}  // namespace sae::qcs605
