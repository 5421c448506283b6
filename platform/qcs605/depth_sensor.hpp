#pragma once
// The time-of-flight depth camera: Z16 frames (unsigned 16-bit distance along the optical axis
// in millimetres, 0 where there is no return) from a FrameSource, converted to metres.
#include "hal/depth_sensor.hpp"
#include "platform/qcs605/frame_source.hpp"

namespace sae::qcs605 {

class Qcs605DepthSensor final : public hal::DepthSensor {
 public:
  // `source` delivers Z16 frames of info.intrinsics' size; depth_unit_m is the distance of one
  // count (0.001 for millimetres).
  Qcs605DepthSensor(FrameSource& source, const hal::DepthSensorInfo& info, double depth_unit_m)
      : source_(source), info_(info), depth_unit_m_(depth_unit_m) {}
  hal::DepthSensorInfo info() const override { return info_; }
  hal::ReadResult read(hal::DepthFrame& frame) override;
  // Frames whose size did not match the intrinsics (refused, counted).
  std::uint64_t size_mismatches() const { return size_mismatches_; }

 private:
  FrameSource& source_;
  hal::DepthSensorInfo info_;
  double depth_unit_m_;
  std::uint64_t size_mismatches_ = 0;
};

}  // namespace sae::qcs605
