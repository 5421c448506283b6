#pragma once
// The QCS605 backend: opens every device the board file names, refuses the start with what is
// missing or wrong and where, and hands the engine a hal::Hal. Every driver reaches the kernel
// through the one Kernel given here.
#include <memory>
#include <string>
#include <vector>

#include "hal/hal.hpp"
#include "platform/qcs605/base_drive.hpp"
#include "platform/qcs605/board.hpp"
#include "platform/qcs605/clock.hpp"
#include "platform/qcs605/depth_sensor.hpp"
#include "platform/qcs605/iio_imu.hpp"
#include "platform/qcs605/stereo_camera.hpp"
#include "platform/qcs605/v4l2_capture.hpp"

namespace sae::qcs605 {

// One line of a probe: a device of the board, where it was looked for, and what was found.
struct DeviceReport {
  std::string device;  // "depth", "stereo left", "imu", "base"
  std::string where;   // "/dev/video0", "IIO name bmi160", ...
  Status status;
};

class Qcs605Backend final : private BeforeSleep {
 public:
  explicit Qcs605Backend(Kernel& kernel);
  ~Qcs605Backend();
  Qcs605Backend(const Qcs605Backend&) = delete;
  Qcs605Backend& operator=(const Qcs605Backend&) = delete;

  // Opens every device (all of them are tried, so one start lists every problem) and waits for
  // the motor MCU's first message. The error lists each device that failed.
  Status open(const BoardConfig& board);
  // Stops the base (zero command) and closes every device.
  void close();
  bool is_open() const { return open_; }

  hal::Hal hal();
  const std::vector<DeviceReport>& devices() const { return reports_; }

  MonotonicClock& clock() { return clock_; }
  SerialBaseDrive& drive() { return drive_; }
  IioImu& imu() { return imu_; }
  const FrameSourceCounters& depth_counters() const { return depth_capture_.counters(); }
  // The stereo pair's left node (or its one side-by-side node).
  const FrameSourceCounters& stereo_left_counters() const {
    return stereo_left_capture_.counters();
  }
  const StereoCounters& stereo_counters() const;

 private:
  // Between ticks: every camera source is drained to its newest frame (FrameSource::drain), so
  // the stereo pair read on a keyframe is the camera's newest, not one from just after the last
  // keyframe.
  void before_sleep() override;

  Kernel& kernel_;
  BoardConfig board_;
  MonotonicClock clock_;
  V4l2Capture depth_capture_, stereo_left_capture_, stereo_right_capture_;
  IioImu imu_;
  SerialBaseDrive drive_;
  std::unique_ptr<Qcs605DepthSensor> depth_;
  std::unique_ptr<Qcs605StereoCamera> stereo_;
  std::vector<DeviceReport> reports_;
  bool open_ = false;
};

}  // namespace sae::qcs605
