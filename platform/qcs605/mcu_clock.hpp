#pragma once
// Maps the motor MCU's clock (the u32 microsecond stamp of its odometry messages) onto the host's
// CLOCK_MONOTONIC, so odometry carries the time the MCU sampled the encoders instead of the time
// the host happened to read the serial line (once per tick: up to a tick period later).
//
// Model: host time = MCU time + offset, where the offset drifts by at most max_skew_ppm of the
// elapsed time (the two crystals' rate difference). Each message gives one sample
//   sample offset = (host read time - the frame's time on the wire) - MCU stamp
//                 = true offset + transport delay,  and the delay is never negative,
// so the smallest samples are the best ones. The estimate follows the minimum: a lower sample
// replaces it at once; otherwise it may rise toward the sample by at most max_skew_ppm of the host
// time since the previous sample (so it tracks an MCU clock slower than the host's, and one
// delayed sample moves it by no more than the drift could have). Hence, while the skew bound
// holds, for every sample k after a reset and every earlier sample j since it:
//   true offset(k) <= estimate(k) <= true offset(k) + delay(j) + (max_skew - skew) * (t_k - t_j)
// (to the microsecond of the stamps): a mapped stamp is never earlier than the true sampling time
// and is later by no more than the least delayed recent sample's delay plus the drift allowance.
// Comparable designs: ArduPilot's JitterCorrection (the minimum of a window of offsets, re-seeded
// every N samples, reset when a sample lags by more than max_lag) and PX4's Timesync (a filtered
// round-trip offset, reset after a run of samples far from the estimate). Here the rise is bounded
// by a rate instead of a window, so the estimate never jumps up by a whole window's jitter.
//
// Resets: an MCU stamp more than late_window_s older than the newest one is an MCU reboot (its
// clock restarted, or jumped back): the mapping starts again from that sample. Samples above the
// estimate by more than jump_threshold_s for reset_after_s of host time (the MCU clock running
// slower than the skew bound allows, or jumped back by less than the window) re-anchor it; one
// fresh sample in that time ends the run, so a host that read late (a long tick) does not. A
// sample below the estimate is taken whatever its distance (the minimum rule: a forward jump of
// the MCU clock, or the first fresh sample after stale ones). A stamp older than the newest by at
// most late_window_s is an out-of-order message: it is not mapped (the caller drops it).
// Integer nanoseconds throughout, the host times from the HAL clock: deterministic.
#include <cstdint>

#include "hal/clock.hpp"
#include "hal/support/status.hpp"

namespace sae::qcs605 {

struct McuClockOptions {
  double max_skew_ppm = 500.0;     // |MCU clock rate - host clock rate| bound, parts per million
  double late_window_s = 0.5;      // an older stamp by at most this: out of order; more: reboot
  double jump_threshold_s = 0.25;  // samples this far above the estimate ...
  double reset_after_s = 1.0;      // ... for this long of host time: re-anchor

  Status validate() const;  // keys under "base.mcu_clock."
};

struct McuClockCounters {
  std::uint64_t samples = 0;       // stamps mapped
  std::uint64_t out_of_order = 0;  // older than the newest stamp, not mapped
  std::uint64_t reboots = 0;       // the MCU clock restarted (or jumped back)
  std::uint64_t reanchors = 0;     // re-anchored after a run of samples far above the estimate
};

class McuClock {
 public:
  enum class Outcome {
    mapped,        // host_stamp_ns is the MCU stamp on the host's clock
    rebooted,      // mapped, after a reset caused by the MCU clock restarting
    out_of_order,  // an older stamp than one already mapped: not mapped
  };
  struct Result {
    Outcome outcome = Outcome::out_of_order;
    hal::TimeNs host_stamp_ns = 0;
  };

  // `wire_time_ns`: the time one odometry frame takes on the line (bits / baud), the transport
  // delay every sample has at least. Clears the mapping.
  void configure(const McuClockOptions& options, hal::TimeNs wire_time_ns);
  void clear();
  // One message's stamp, read at host time `read_ns`. Mapped stamps never decrease and are never
  // later than read_ns.
  Result map(std::uint32_t mcu_time_us, hal::TimeNs read_ns);

  bool anchored() const { return anchored_; }
  hal::TimeNs offset_ns() const { return offset_ns_; }  // host = MCU + offset (the estimate)
  const McuClockCounters& counters() const { return counters_; }

 private:
  void anchor(std::uint32_t mcu_time_us, hal::TimeNs sample_ns);

  McuClockOptions options_;
  std::int64_t skew_ppb_ = 500'000;
  hal::TimeNs wire_time_ns_ = 0;
  hal::TimeNs late_window_ns_ = 0, jump_threshold_ns_ = 0, reset_after_ns_ = 0;
  bool anchored_ = false;
  std::uint32_t newest_us_ = 0;     // the newest MCU stamp, as sent (wrapping)
  std::int64_t newest_mcu_ns_ = 0;  // the same, unwrapped since the last reset
  hal::TimeNs offset_ns_ = 0;
  hal::TimeNs last_sample_ns_ = 0;  // host time of the previous sample
  hal::TimeNs high_since_ns_ = -1;  // first of the current run of high samples (-1: none)
  hal::TimeNs last_mapped_ns_ = 0;
  McuClockCounters counters_;
};

}  // namespace sae::qcs605
