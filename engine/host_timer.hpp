#pragma once
// Compute time of the calling thread (POSIX thread CPU clock), for tick statistics only: it is
// never read by a decision. CPU time rather than wall time, so that a loaded host reports what the
// tick itself cost; deadline overruns are judged on the HAL clock instead.
#include <time.h>

namespace sae::engine {

inline double thread_cpu_time_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

}  // namespace sae::engine
