#pragma once
// The differential-drive base behind the motor MCU on a serial line (protocol: mcu_protocol.hpp
// and README.md). Each command goes out with the next sequence number and a time to live after
// which the MCU stops the wheels by itself, so a host that hangs or dies stops the robot. The
// MCU's odometry, bumper and heartbeat come back; a silence longer than the timeout is a fault.
#include <cstdint>
#include <string>

#include "hal/base_drive.hpp"
#include "platform/qcs605/mcu_clock.hpp"
#include "platform/qcs605/mcu_protocol.hpp"
#include "platform/qcs605/serial_port.hpp"

namespace sae::qcs605 {

struct SerialBaseOptions {
  std::string device;  // e.g. /dev/ttyHS1
  int baud = 115200;
  double left_wheel_m_per_tick = 0.0;  // metres rolled per encoder count
  double right_wheel_m_per_tick = 0.0;
  double command_time_to_live_s = 0.3;  // the MCU stops this long after the last command
  double silence_timeout_s = 0.25;      // no valid frame from the MCU for this long: fault
  hal::BaseLimits limits;
  McuClockOptions mcu_clock;  // odometry stamps mapped from the MCU's clock (mcu_clock.hpp)

  Status validate() const;
};

struct SerialBaseCounters {
  std::uint64_t commands_sent = 0;
  std::uint64_t commands_short = 0;  // a write that did not take the whole frame
  std::uint64_t odometry_messages = 0;
  std::uint64_t status_messages = 0;
  std::uint64_t unknown_messages = 0;
  std::uint64_t bad_payloads = 0;  // a known type with the wrong length
  std::uint64_t read_errors = 0;
  std::uint64_t silences = 0;               // times the MCU went silent past the timeout
  std::uint64_t watchdog_stops = 0;         // status messages reporting the MCU's time-to-live stop
  std::uint64_t odometry_out_of_order = 0;  // older MCU stamp than one already used: dropped
  std::uint64_t mcu_reboots = 0;            // the MCU clock restarted: encoder counts re-origined
};

class SerialBaseDrive final : public hal::BaseDrive {
 public:
  SerialBaseDrive(Kernel& kernel, const hal::Clock& clock) : port_(kernel), clock_(clock) {}
  ~SerialBaseDrive() override;

  Status open(const SerialBaseOptions& options);
  // Sends a zero command (and closes the line). Called on exit and from the destructor.
  void stop_and_close();

  hal::BaseLimits limits() const override { return options_.limits; }
  void command(const hal::VelocityCommand& command) override;
  hal::ReadResult read_odometry(hal::WheelOdometry& odometry) override;
  hal::BumperState bumper() const override { return {bumper_}; }

  // Reads and handles what the MCU sent; read_odometry() and command() call it.
  void poll();
  bool mcu_silent() const;  // no valid frame within the silence timeout (or none yet)
  bool motor_fault() const { return motor_fault_; }
  std::uint16_t last_sequence_sent() const { return sequence_; }
  const SerialBaseCounters& counters() const { return counters_; }
  const mcu::ParserCounters& link_counters() const { return parser_.counters(); }
  const McuClock& mcu_clock() const { return mcu_clock_; }

 private:
  void send(double linear_m_s, double angular_rad_s, std::uint16_t time_to_live_ms);
  void handle(const mcu::FrameParser::Frame& frame);
  void update_ticks(const mcu::OdometryMessage& m, hal::TimeNs stamp_ns);

  SerialPort port_;
  const hal::Clock& clock_;
  SerialBaseOptions options_;
  mcu::FrameParser parser_;
  McuClock mcu_clock_;
  std::uint16_t sequence_ = 0;
  bool open_ = false;
  bool heard_ = false;
  bool silent_reported_ = false;
  hal::TimeNs last_heard_ns_ = 0;
  bool have_ticks_ = false;
  std::int32_t last_left_ticks_ = 0, last_right_ticks_ = 0;
  std::int64_t left_ticks_ = 0, right_ticks_ = 0;  // unwrapped since the first message
  hal::WheelOdometry odometry_;
  bool odometry_new_ = false;
  bool bumper_ = false;
  bool motor_fault_ = false;
  SerialBaseCounters counters_;
};

}  // namespace sae::qcs605
