#pragma once
// Per-tick compute, in work units (deterministic) and host time (measured for reporting only; never
// read by a decision). Samples go into storage reserved at start-up; a run longer than the capacity
// keeps exact min/max/overruns and the first `capacity` samples for the percentiles.
#include <cstddef>
#include <cstdint>

#include "hal/core/fixed_vector.hpp"

namespace sae::engine {

struct TickSummary {
  std::size_t ticks = 0;
  double min = 0.0, median = 0.0, p99 = 0.0, max = 0.0;
};

class TickStatistics {
 public:
  static std::size_t bytes_required(std::size_t capacity) {
    return capacity * (sizeof(float) + sizeof(std::uint32_t));
  }
  void reserve(std::size_t capacity) {
    host_ms_.reserve_capacity(capacity);
    work_units_.reserve_capacity(capacity);
  }
  void record(double host_ms, std::uint64_t work_units, bool overrun);

  std::uint64_t ticks() const { return ticks_; }
  std::uint64_t overruns() const { return overruns_; }
  // Summaries sort a copy: call them after the run, not from the tick loop.
  TickSummary host_ms() const;
  TickSummary work_units() const;

 private:
  FixedVector<float> host_ms_;
  FixedVector<std::uint32_t> work_units_;
  std::uint64_t ticks_ = 0;
  std::uint64_t overruns_ = 0;
  double host_min_ = 0.0, host_max_ = 0.0;
  std::uint64_t work_min_ = 0, work_max_ = 0;
};

}  // namespace sae::engine
