#pragma once
// The device clock: CLOCK_MONOTONIC in integer nanoseconds (the clock V4L2 and IIO stamp their
// samples with once told to), and absolute-deadline sleeps, so a late tick does not push every
// later one back.
#include "hal/clock.hpp"
#include "platform/qcs605/kernel.hpp"

namespace sae::qcs605 {

// Work the backend does between ticks, at the start of each sleep: the one thread has no other
// moment to keep its devices' queues flowing (an RTOS idle hook, or AP_HAL's timer processes
// without their thread).
class BeforeSleep {
 public:
  virtual ~BeforeSleep() = default;
  virtual void before_sleep() = 0;
};

class MonotonicClock final : public hal::Clock {
 public:
  explicit MonotonicClock(Kernel& kernel) : kernel_(kernel) {}
  // Called at the start of every sleep_until_ns (nullptr: none).
  void set_before_sleep(BeforeSleep* work) { before_sleep_ = work; }
  hal::TimeNs now_ns() const override;
  // Sleeps until the deadline; a signal that interrupts the sleep (EINTR) resumes it to the same
  // absolute deadline.
  void sleep_until_ns(hal::TimeNs deadline_ns) override;
  // Interrupted sleeps resumed since start (a figure for the status line).
  std::uint64_t interrupted_sleeps() const { return interrupted_sleeps_; }

 private:
  Kernel& kernel_;
  BeforeSleep* before_sleep_ = nullptr;
  std::uint64_t interrupted_sleeps_ = 0;
};

inline hal::TimeNs to_ns(const timespec& t) {
  return static_cast<hal::TimeNs>(t.tv_sec) * hal::kNsPerSecond + t.tv_nsec;
}
inline timespec to_timespec(hal::TimeNs ns) {
  timespec t{};
  t.tv_sec = static_cast<time_t>(ns / hal::kNsPerSecond);
  t.tv_nsec = static_cast<long>(ns % hal::kNsPerSecond);
  if (t.tv_nsec < 0) {
    t.tv_nsec += hal::kNsPerSecond;
    --t.tv_sec;
  }
  return t;
}

}  // namespace sae::qcs605
