#pragma once
// The IMU through the Linux IIO buffered interface: the device found by its `name`, the gyro,
// accelerometer and timestamp scan elements enabled and laid out from their `_type` / `_index`,
// the timestamp clock set to CLOCK_MONOTONIC before the buffer is enabled, and each sample
// converted with the channel's scale and offset, the kernel's mount matrix and the board's.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "hal/imu.hpp"
#include "hal/support/status.hpp"
#include "platform/qcs605/iio_scan.hpp"
#include "platform/qcs605/kernel_node.hpp"

namespace sae::qcs605 {

using Matrix3 = std::array<double, 9>;  // row-major
constexpr Matrix3 kIdentity3 = {1, 0, 0, 0, 1, 0, 0, 0, 1};

// Parses an IIO mount matrix ("1, 0, 0; 0, 1, 0; 0, 0, 1", rows separated by ';').
Status parse_iio_mount_matrix(const std::string& text, Matrix3& matrix);

struct IioImuOptions {
  std::string device_name;                  // the IIO device's `name` attribute, e.g. "bmi160"
  std::string dev_dir = "/dev";             // where its iio:deviceN character device is
  double sample_rate_hz = 200.0;            // written to sampling_frequency when the device has it
  std::size_t kernel_buffer_samples = 256;  // buffer/length
  std::size_t queue_capacity = 256;         // samples kept between reads; the oldest dropped beyond
  // The device frame (after the kernel's mount matrix) into the body frame (x forward, y left,
  // z up), row-major.
  Matrix3 mount = kIdentity3;

  Status validate() const;
};

struct ImuCounters {
  std::uint64_t samples = 0;           // decoded
  std::uint64_t dropped_overflow = 0;  // oldest samples dropped because the queue was full
  std::uint64_t rejected_stamp = 0;    // stamps not after the previous one
  std::uint64_t read_errors = 0;
};

class IioImu final : public hal::Imu, KernelNode {
 public:
  using KernelNode::KernelNode;
  ~IioImu() override;

  Status open(const IioImuOptions& options);
  void close();

  hal::ImuInfo info() const override { return {options_.sample_rate_hz}; }
  std::size_t read(hal::ImuSample* out, std::size_t capacity) override;

  const ImuCounters& counters() const { return counters_; }
  const std::string& device_folder() const { return device_folder_; }  // relative to sysfs
  std::size_t scan_bytes() const { return scan_bytes_; }

 private:
  enum Axis { gyro_x, gyro_y, gyro_z, accel_x, accel_y, accel_z, timestamp, kChannels };
  Status fail(const std::string& what);
  Status find_device();
  Status read_attribute(const std::string& name, std::string& text);
  Status read_number(const std::string& name, double& value);
  void drain();
  void decode(const std::uint8_t* scan);

  IioImuOptions options_;
  std::string device_folder_;  // "bus/iio/devices/iio:device0"
  std::string node_;           // "/dev/iio:device0"
  bool enabled_ = false;
  std::array<IioScanChannel, kChannels> channels_{};
  std::size_t scan_bytes_ = 0;
  double gyro_scale_ = 1.0, gyro_offset_ = 0.0, accel_scale_ = 1.0, accel_offset_ = 0.0;
  Matrix3 gyro_matrix_ = kIdentity3, accel_matrix_ = kIdentity3;  // board * kernel
  std::vector<std::uint8_t> pending_;  // bytes read but not yet a whole scan
  std::size_t pending_bytes_ = 0;
  std::vector<hal::ImuSample> queue_;  // ring
  std::size_t queue_head_ = 0, queue_size_ = 0;
  hal::TimeNs last_stamp_ns_ = 0;
  bool have_stamp_ = false;
  ImuCounters counters_;
};

}  // namespace sae::qcs605
