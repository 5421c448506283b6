#include "platform/qcs605/backend.hpp"

#include <cstdio>

namespace sae::qcs605 {

Qcs605Backend::Qcs605Backend(Kernel& kernel)
    : kernel_(kernel),
      clock_(kernel),
      depth_capture_(kernel),
      stereo_left_capture_(kernel),
      stereo_right_capture_(kernel),
      imu_(kernel),
      drive_(kernel, clock_) {}

Qcs605Backend::~Qcs605Backend() { close(); }

const StereoCounters& Qcs605Backend::stereo_counters() const {
  static const StereoCounters kNone;
  return stereo_ ? stereo_->counters() : kNone;
}

Status Qcs605Backend::open(const BoardConfig& board) {
  close();
  reports_.clear();
  Status s = board.validate();
  if (!s) return s;
  board_ = board;

  V4l2CaptureOptions depth_options;
  depth_options.device = board.depth.device;
  depth_options.width_px = board.depth.info.intrinsics.width_px;
  depth_options.height_px = board.depth.info.intrinsics.height_px;
  depth_options.pixel_format = V4L2_PIX_FMT_Z16;
  depth_options.buffers = board.depth.buffers;
  reports_.push_back({"depth", board.depth.device + " (Z16)", depth_capture_.open(depth_options)});

  V4l2CaptureOptions stereo_options;
  stereo_options.width_px = board.stereo.info.intrinsics.width_px;
  stereo_options.height_px = board.stereo.info.intrinsics.height_px;
  stereo_options.pixel_format = V4L2_PIX_FMT_GREY;
  stereo_options.buffers = board.stereo.buffers;
  if (board.stereo.mode == StereoMode::two_nodes) {
    stereo_options.device = board.stereo.left_device;
    reports_.push_back({"stereo left", board.stereo.left_device + " (GREY)",
                        stereo_left_capture_.open(stereo_options)});
    stereo_options.device = board.stereo.right_device;
    reports_.push_back({"stereo right", board.stereo.right_device + " (GREY)",
                        stereo_right_capture_.open(stereo_options)});
  } else {
    stereo_options.device = board.stereo.device;
    stereo_options.width_px *= 2;
    reports_.push_back({"stereo", board.stereo.device + " (GREY, side by side)",
                        stereo_left_capture_.open(stereo_options)});
  }

  reports_.push_back({"imu",
                      "IIO device named '" + board.imu.device_name + "' under " +
                          kernel_.sysfs_root() + "/bus/iio/devices",
                      imu_.open(board.imu)});

  Status base = drive_.open(board.base);
  if (base) {
    // The MCU sends its status at least every 50 ms; one message proves the line, the baud rate
    // and the firmware's protocol before the engine starts.
    const hal::TimeNs deadline = clock_.now_ns() + hal::from_seconds(board.base_startup_timeout_s);
    while (drive_.mcu_silent() && clock_.now_ns() < deadline) {
      drive_.poll();
      clock_.sleep_until_ns(clock_.now_ns() + 5'000'000);
    }
    drive_.poll();
    if (drive_.mcu_silent()) {
      char text[160];
      std::snprintf(text, sizeof text,
                    "%s: no valid frame from the motor MCU within %.2f s (%llu bytes skipped, "
                    "%llu CRC errors)",
                    board.base.device.c_str(), board.base_startup_timeout_s,
                    static_cast<unsigned long long>(drive_.link_counters().discarded_bytes),
                    static_cast<unsigned long long>(drive_.link_counters().crc_errors));
      base = Status::error(text);
    }
  }
  reports_.push_back(
      {"base", board.base.device + " at " + std::to_string(board.base.baud) + " baud", base});

  std::string failed;
  for (const DeviceReport& r : reports_)
    if (!r.status) failed += "\n  " + r.device + ": " + r.status.message();
  if (!failed.empty()) {
    close();
    return Status::error("board '" + board.name + "': devices missing or wrong:" + failed);
  }
  depth_ = std::make_unique<Qcs605DepthSensor>(depth_capture_, board.depth.info,
                                               board.depth.depth_unit_m);
  if (board.stereo.mode == StereoMode::two_nodes)
    stereo_ = std::make_unique<Qcs605StereoCamera>(
        stereo_left_capture_, stereo_right_capture_, board.stereo.info,
        hal::from_seconds(board.stereo.pairing_tolerance_s));
  else
    stereo_ = std::make_unique<Qcs605StereoCamera>(stereo_left_capture_, board.stereo.info);
  open_ = true;
  clock_.set_before_sleep(this);
  return Status::ok();
}

void Qcs605Backend::before_sleep() {
  depth_capture_.drain();
  stereo_left_capture_.drain();
  stereo_right_capture_.drain();
}

void Qcs605Backend::close() {
  clock_.set_before_sleep(nullptr);
  drive_.stop_and_close();
  imu_.close();
  depth_capture_.close();
  stereo_left_capture_.close();
  stereo_right_capture_.close();
  // The depth and stereo drivers stay (without their sources open) so their counters can be
  // reported after the run; open() makes new ones.
  open_ = false;
}

hal::Hal Qcs605Backend::hal() { return hal::Hal{clock_, *depth_, imu_, drive_, *stereo_}; }

}  // namespace sae::qcs605
