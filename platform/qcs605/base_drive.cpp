#include "platform/qcs605/base_drive.hpp"

#include <algorithm>
#include <cmath>

namespace sae::qcs605 {

Status SerialBaseOptions::validate() const {
  ValidationReport r("base");
  r.require(!device.empty(), "base.device is empty");
  r.require(baud_constant(baud) != 0,
            "base.baud = " + std::to_string(baud) + " is not a standard rate (9600 ... 1000000)");
  r.require_positive("base.left_wheel_m_per_tick", left_wheel_m_per_tick, "m");
  r.require_positive("base.right_wheel_m_per_tick", right_wheel_m_per_tick, "m");
  r.require_range("base.command_time_to_live_s", command_time_to_live_s, 0.01, 60.0, "s");
  r.require_range("base.silence_timeout_s", silence_timeout_s, 0.01, 60.0, "s");
  // The commands travel as int16 mm/s and mrad/s.
  r.require_range("base.max_linear_m_s", limits.max_linear_m_s, 0.0, 32.0, "m/s");
  r.require_range("base.max_angular_rad_s", limits.max_angular_rad_s, 0.0, 32.0, "rad/s");
  r.require_positive("base.max_linear_m_s", limits.max_linear_m_s, "m/s");
  r.require_positive("base.max_angular_rad_s", limits.max_angular_rad_s, "rad/s");
  r.require_positive("base.max_linear_accel_m_s2", limits.max_linear_accel_m_s2, "m/s2");
  r.require_positive("base.max_angular_accel_rad_s2", limits.max_angular_accel_rad_s2, "rad/s2");
  r.require_positive("base.wheel_base_m", limits.wheel_base_m, "m");
  r.require_positive("base.footprint_radius_m", limits.footprint_radius_m, "m");
  const Status s = r.status();
  if (!s) return s;
  return mcu_clock.validate();
}

SerialBaseDrive::~SerialBaseDrive() { stop_and_close(); }

Status SerialBaseDrive::open(const SerialBaseOptions& options) {
  stop_and_close();
  Status s = options.validate();
  if (!s) return s;
  options_ = options;
  s = port_.open(options.device, options.baud);
  if (!s) return s;
  open_ = true;
  heard_ = false;
  silent_reported_ = false;
  have_ticks_ = false;
  left_ticks_ = right_ticks_ = 0;
  // An odometry frame (header, 12-byte payload, CRC) on the line, 10 bits a byte (8N1): the least
  // delay between the MCU's stamp and the host's read.
  const std::int64_t frame_bits = 10 * (mcu::kHeaderBytes + mcu::kOdometryBytes + mcu::kCrcBytes);
  mcu_clock_.configure(options.mcu_clock, frame_bits * 1'000'000'000 / options.baud);
  odometry_ = hal::WheelOdometry{};
  odometry_new_ = false;
  return Status::ok();
}

void SerialBaseDrive::stop_and_close() {
  if (!open_) return;
  // Time to live 0: the MCU stops at once and stays stopped.
  send(0.0, 0.0, 0);
  port_.close();
  open_ = false;
}

void SerialBaseDrive::send(double linear_m_s, double angular_rad_s, std::uint16_t time_to_live_ms) {
  mcu::VelocityCommandMessage m;
  m.sequence = ++sequence_;
  m.linear_mm_s = static_cast<std::int16_t>(std::lround(linear_m_s * 1000.0));
  m.angular_mrad_s = static_cast<std::int16_t>(std::lround(angular_rad_s * 1000.0));
  m.time_to_live_ms = time_to_live_ms;
  std::uint8_t frame[mcu::kMaxFrameBytes];
  const std::size_t bytes = mcu::encode_velocity(m, frame);
  const long put = port_.write(frame, bytes);
  ++counters_.commands_sent;
  // A partial frame is resynchronised away by the MCU; the next tick's command replaces it.
  if (put != static_cast<long>(bytes)) ++counters_.commands_short;
}

void SerialBaseDrive::command(const hal::VelocityCommand& command) {
  if (!open_) return;
  poll();
  const hal::BaseLimits& l = options_.limits;
  // A non-finite command is a stop (as in the simulator); acceleration ramps are the MCU's.
  const double v = std::isfinite(command.linear_m_s) ? command.linear_m_s : 0.0;
  const double w = std::isfinite(command.angular_rad_s) ? command.angular_rad_s : 0.0;
  const double ttl_ms = std::min(65535.0, std::round(options_.command_time_to_live_s * 1000.0));
  send(std::clamp(v, -l.max_linear_m_s, l.max_linear_m_s),
       std::clamp(w, -l.max_angular_rad_s, l.max_angular_rad_s),
       static_cast<std::uint16_t>(ttl_ms));
}

void SerialBaseDrive::update_ticks(const mcu::OdometryMessage& m, hal::TimeNs stamp_ns) {
  if (have_ticks_) {
    // Differences of wrapping 32-bit counters, taken in unsigned arithmetic.
    left_ticks_ += static_cast<std::int32_t>(static_cast<std::uint32_t>(m.left_ticks) -
                                             static_cast<std::uint32_t>(last_left_ticks_));
    right_ticks_ += static_cast<std::int32_t>(static_cast<std::uint32_t>(m.right_ticks) -
                                              static_cast<std::uint32_t>(last_right_ticks_));
  }
  last_left_ticks_ = m.left_ticks;
  last_right_ticks_ = m.right_ticks;
  have_ticks_ = true;
  odometry_.stamp_ns = stamp_ns;
  odometry_.left_wheel_m = static_cast<double>(left_ticks_) * options_.left_wheel_m_per_tick;
  odometry_.right_wheel_m = static_cast<double>(right_ticks_) * options_.right_wheel_m_per_tick;
  odometry_new_ = true;
}

void SerialBaseDrive::handle(const mcu::FrameParser::Frame& frame) {
  if (frame.type == mcu::kOdometry) {
    mcu::OdometryMessage m;
    if (!mcu::decode_odometry(frame.payload, frame.length, m)) {
      ++counters_.bad_payloads;
      return;
    }
    ++counters_.odometry_messages;
    const McuClock::Result stamp = mcu_clock_.map(m.mcu_time_us, clock_.now_ns());
    if (stamp.outcome == McuClock::Outcome::out_of_order) {
      // Older counts than those already used would run the wheels backwards: dropped (the link
      // is alive all the same).
      ++counters_.odometry_out_of_order;
    } else {
      // The counts restart with the MCU: the first after a reboot is a new origin, so the
      // distance stays continuous (the few counts before that first message are lost).
      if (stamp.outcome == McuClock::Outcome::rebooted) {
        ++counters_.mcu_reboots;
        have_ticks_ = false;
      }
      update_ticks(m, stamp.host_stamp_ns);
    }
  } else if (frame.type == mcu::kStatus) {
    mcu::StatusMessage m;
    if (!mcu::decode_status(frame.payload, frame.length, m)) {
      ++counters_.bad_payloads;
      return;
    }
    ++counters_.status_messages;
    bumper_ = m.flags & mcu::kBumperPressed;
    motor_fault_ = m.flags & mcu::kMotorFault;
    if (m.flags & mcu::kWatchdogStopped) ++counters_.watchdog_stops;
  } else {
    ++counters_.unknown_messages;
    return;
  }
  heard_ = true;
  silent_reported_ = false;
  last_heard_ns_ = clock_.now_ns();
}

void SerialBaseDrive::poll() {
  if (!open_) return;
  std::uint8_t chunk[64];
  for (;;) {
    const long got = port_.read(chunk, sizeof chunk);
    if (got < 0) {
      ++counters_.read_errors;
      break;
    }
    if (got == 0) break;
    std::size_t offset = 0;
    while (offset < static_cast<std::size_t>(got)) {
      offset += parser_.feed(chunk + offset, static_cast<std::size_t>(got) - offset);
      mcu::FrameParser::Frame frame;
      while (parser_.next(frame)) handle(frame);
    }
  }
  if (mcu_silent() && heard_ && !silent_reported_) {
    ++counters_.silences;
    silent_reported_ = true;
  }
}

bool SerialBaseDrive::mcu_silent() const {
  return !heard_ ||
         clock_.now_ns() - last_heard_ns_ > hal::from_seconds(options_.silence_timeout_s);
}

hal::ReadResult SerialBaseDrive::read_odometry(hal::WheelOdometry& odometry) {
  if (!open_) return hal::ReadResult::fault;
  poll();
  if (mcu_silent() || motor_fault_) return hal::ReadResult::fault;
  if (!odometry_new_) return hal::ReadResult::no_new_data;
  odometry = odometry_;
  odometry_new_ = false;
  return hal::ReadResult::new_data;
}

}  // namespace sae::qcs605
