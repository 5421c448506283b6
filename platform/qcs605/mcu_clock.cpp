#include "platform/qcs605/mcu_clock.hpp"

#include <algorithm>
#include <cmath>

namespace sae::qcs605 {

Status McuClockOptions::validate() const {
  ValidationReport r("base.mcu_clock");
  r.require_range("base.mcu_clock.max_skew_ppm", max_skew_ppm, 0.0, 100000.0, "ppm");
  r.require_range("base.mcu_clock.late_window_s", late_window_s, 0.001, 60.0, "s");
  r.require_range("base.mcu_clock.jump_threshold_s", jump_threshold_s, 0.001, 60.0, "s");
  r.require_range("base.mcu_clock.reset_after_s", reset_after_s, 0.001, 600.0, "s");
  return r.status();
}

void McuClock::configure(const McuClockOptions& options, hal::TimeNs wire_time_ns) {
  options_ = options;
  skew_ppb_ = std::llround(options.max_skew_ppm * 1000.0);
  wire_time_ns_ = wire_time_ns;
  late_window_ns_ = hal::from_seconds(options.late_window_s);
  jump_threshold_ns_ = hal::from_seconds(options.jump_threshold_s);
  reset_after_ns_ = hal::from_seconds(options.reset_after_s);
  clear();
}

void McuClock::clear() {
  anchored_ = false;
  last_mapped_ns_ = 0;
  high_since_ns_ = -1;
  counters_ = McuClockCounters{};
}

void McuClock::anchor(std::uint32_t mcu_time_us, hal::TimeNs sample_ns) {
  anchored_ = true;
  newest_us_ = mcu_time_us;
  newest_mcu_ns_ = static_cast<std::int64_t>(mcu_time_us) * 1000;
  offset_ns_ = sample_ns - newest_mcu_ns_;
  last_sample_ns_ = sample_ns;
  high_since_ns_ = -1;
}

McuClock::Result McuClock::map(std::uint32_t mcu_time_us, hal::TimeNs read_ns) {
  const hal::TimeNs sample_ns = read_ns - wire_time_ns_;  // the frame's first bit, at the latest
  Outcome outcome = Outcome::mapped;
  if (!anchored_) {
    anchor(mcu_time_us, sample_ns);
  } else {
    // The signed difference of two wrapping u32 stamps: the step since the newest one.
    const std::int64_t step_ns =
        static_cast<std::int64_t>(static_cast<std::int32_t>(mcu_time_us - newest_us_)) * 1000;
    if (step_ns < 0 && -step_ns <= late_window_ns_) {
      ++counters_.out_of_order;
      return {Outcome::out_of_order, 0};
    }
    if (step_ns < 0) {
      ++counters_.reboots;
      outcome = Outcome::rebooted;
      anchor(mcu_time_us, sample_ns);
    } else {
      newest_us_ = mcu_time_us;
      newest_mcu_ns_ += step_ns;
      const hal::TimeNs sample_offset_ns = sample_ns - newest_mcu_ns_;
      // The drift the skew bound allows since the previous sample (elapsed capped at 1000 s, so
      // the product stays in range; by then the allowance exceeds any jitter anyway).
      const hal::TimeNs elapsed_ns =
          std::clamp<hal::TimeNs>(sample_ns - last_sample_ns_, 0, 1'000'000'000'000);
      last_sample_ns_ = sample_ns;
      if (sample_offset_ns <= offset_ns_) {
        offset_ns_ = sample_offset_ns;
        high_since_ns_ = -1;
      } else {
        offset_ns_ =
            std::min(sample_offset_ns, offset_ns_ + elapsed_ns * skew_ppb_ / 1'000'000'000);
        if (sample_offset_ns - offset_ns_ <= jump_threshold_ns_) {
          high_since_ns_ = -1;
        } else if (high_since_ns_ < 0) {
          high_since_ns_ = sample_ns;
        } else if (sample_ns - high_since_ns_ >= reset_after_ns_) {
          ++counters_.reanchors;
          anchor(mcu_time_us, sample_ns);
        }
      }
    }
  }
  ++counters_.samples;
  hal::TimeNs stamp_ns = std::min(newest_mcu_ns_ + offset_ns_, read_ns);
  stamp_ns = std::max(stamp_ns, last_mapped_ns_);
  last_mapped_ns_ = stamp_ns;
  return {outcome, stamp_ns};
}

}  // namespace sae::qcs605
