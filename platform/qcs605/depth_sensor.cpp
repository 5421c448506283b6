#include "platform/qcs605/depth_sensor.hpp"

#include <cstring>

namespace sae::qcs605 {

hal::ReadResult Qcs605DepthSensor::read(hal::DepthFrame& frame) {
  FrameView view;
  const hal::ReadResult result = source_.latest(view);
  if (result != hal::ReadResult::new_data) return result;
  const int width = info_.intrinsics.width_px, height = info_.intrinsics.height_px;
  if (view.width_px != width || view.height_px != height || frame.width_px != width ||
      frame.height_px != height ||
      frame.depth_m.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height)) {
    ++size_mismatches_;
    return hal::ReadResult::fault;
  }
  const float unit_m = static_cast<float>(depth_unit_m_);
  for (int row = 0; row < height; ++row) {
    const std::uint8_t* line = view.data + static_cast<std::size_t>(row) * view.stride_bytes;
    float* out =
        frame.depth_m.data() + static_cast<std::size_t>(row) * static_cast<std::size_t>(width);
    for (int column = 0; column < width; ++column) {
      // Z16 is little-endian whatever the host (V4L2's definition of the format).
      const std::uint16_t counts = static_cast<std::uint16_t>(
          line[2 * column] | (static_cast<unsigned>(line[2 * column + 1]) << 8));
      out[column] = counts == 0 ? 0.0f : static_cast<float>(counts) * unit_m;
    }
  }
  frame.stamp_ns = view.stamp_ns;
  frame.sequence = view.sequence;
  return hal::ReadResult::new_data;
}

}  // namespace sae::qcs605
