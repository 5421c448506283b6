#pragma once
// The board file: which device node or IIO device each HAL device is, how it is mounted, its
// calibration and the base's limits. `key = value` lines, '#' starts a comment; every key, its
// unit and default is listed by board_keys() (and in README.md). Errors name the file, the line
// and the key.
#include <string>

#include "hal/depth_sensor.hpp"
#include "hal/stereo_camera.hpp"
#include "platform/qcs605/base_drive.hpp"
#include "platform/qcs605/iio_imu.hpp"
#include "platform/qcs605/realtime.hpp"

namespace sae::qcs605 {

enum class StereoMode { two_nodes, side_by_side };

struct DepthBoard {
  std::string device;
  hal::DepthSensorInfo info;
  double depth_unit_m = 0.001;  // Z16 counts are millimetres
  std::uint32_t buffers = 4;
};

struct StereoBoard {
  StereoMode mode = StereoMode::two_nodes;
  std::string left_device, right_device;  // two_nodes
  std::string device;                     // side_by_side
  hal::StereoCameraInfo info;
  double pairing_tolerance_s = 0.005;
  std::uint32_t buffers = 4;
};

struct BoardConfig {
  std::string name;
  std::string sysfs_root = "/sys";
  RealtimeOptions realtime;
  DepthBoard depth;
  StereoBoard stereo;
  IioImuOptions imu;
  SerialBaseOptions base;
  double base_startup_timeout_s = 1.0;  // the MCU must be heard within this after opening

  // Every problem at once (missing devices, calibration out of range), each naming its key.
  Status validate() const;
};

Status load_board_file(const std::string& path, BoardConfig& board);
// One `key = value` line; `where` ("board.txt:12") prefixes the error.
Status apply_board_value(const std::string& key, const std::string& value, BoardConfig& board,
                         const std::string& where);
// Every key with its current value and unit, one per line.
std::string board_keys(const BoardConfig& board);

}  // namespace sae::qcs605
