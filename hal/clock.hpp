#pragma once
// The only source of time for the engine. On the device it is a monotonic clock and sleep_until
// sleeps to an absolute deadline; in simulation the simulator owns time and sleep_until advances
// the simulated world to the deadline.
#include <cstdint>

namespace sae::hal {

using TimeNs = std::int64_t;
constexpr TimeNs kNsPerSecond = 1'000'000'000;

inline double to_seconds(TimeNs t) { return static_cast<double>(t) * 1e-9; }
inline TimeNs from_seconds(double s) {
  return static_cast<TimeNs>(s * 1e9 + (s >= 0 ? 0.5 : -0.5));
}

class Clock {
 public:
  virtual ~Clock() = default;
  virtual TimeNs now_ns() const = 0;
  // Blocks (or, in simulation, advances the world) until now_ns() >= deadline_ns.
  virtual void sleep_until_ns(TimeNs deadline_ns) = 0;
};

}  // namespace sae::hal
