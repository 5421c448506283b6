#pragma once
// A fixed-size histogram with geometric bins, for tick figures whose percentiles are reported
// (PX4's perf counters keep min/max/mean; we also want the median and p99). Fixed memory whatever
// the run's length, no sort and no allocation when read: a run of any length keeps exact count,
// min and max, and percentiles within the bin resolution (1 % by default). Statistics only: no
// decision reads them, so the libm log in record() cannot make the engine's output differ.
#include <cstddef>
#include <cstdint>

#include "hal/support/fixed_vector.hpp"
#include "hal/support/status.hpp"

namespace sae::engine {

struct LogHistogramOptions {
  double smallest_value = 1e-4;       // values below this share the lowest bin (0 has its own)
  double largest_value = 1e10;        // values above this share the highest bin
  double relative_resolution = 0.01;  // bin width as a fraction of its lower edge

  Status validate() const;
};

struct HistogramSummary {
  std::uint64_t count = 0;
  double min = 0.0, median = 0.0, p99 = 0.0, max = 0.0;
};

class LogHistogram {
 public:
  static std::size_t bytes_required(const LogHistogramOptions& options);
  Status reserve(const LogHistogramOptions& options);
  void record(double value);
  void clear();
  std::uint64_t count() const { return count_; }
  double min() const { return min_; }
  double max() const { return max_; }
  // The smallest bin edge v such that at least a `fraction` of the values are <= v, clamped to
  // [min, max], so the figure is exact at the ends and within one bin width inside.
  double quantile(double fraction) const;
  HistogramSummary summary() const;

 private:
  double upper_edge(std::size_t bin) const;

  LogHistogramOptions options_;
  double log_smallest_ = 0.0;
  double log_step_ = 1.0;
  FixedVector<std::uint32_t> bins_;  // [0]: values <= 0; [1]: (0, smallest]; ...; last: overflow
  std::uint64_t count_ = 0;
  double min_ = 0.0, max_ = 0.0;
};

}  // namespace sae::engine
