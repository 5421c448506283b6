#include "platform/qcs605/clock.hpp"

#include <cerrno>

namespace sae::qcs605 {

hal::TimeNs MonotonicClock::now_ns() const {
  timespec now{};
  // CLOCK_MONOTONIC cannot fail with a valid clock id and address.
  kernel_.clock_gettime(CLOCK_MONOTONIC, now);
  return to_ns(now);
}

void MonotonicClock::sleep_until_ns(hal::TimeNs deadline_ns) {
  if (before_sleep_) before_sleep_->before_sleep();
  const timespec deadline = to_timespec(deadline_ns);
  while (kernel_.clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, deadline) == EINTR)
    ++interrupted_sleeps_;
}

}  // namespace sae::qcs605
