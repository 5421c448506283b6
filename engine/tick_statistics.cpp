#include "engine/tick_statistics.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace sae::engine {

void TickStatistics::record(double host_ms, std::uint64_t work_units, bool overrun) {
  if (ticks_ == 0) {
    host_min_ = host_max_ = host_ms;
    work_min_ = work_max_ = work_units;
  }
  host_min_ = std::min(host_min_, host_ms);
  host_max_ = std::max(host_max_, host_ms);
  work_min_ = std::min(work_min_, work_units);
  work_max_ = std::max(work_max_, work_units);
  ++ticks_;
  if (overrun) ++overruns_;
  host_ms_.push_back(static_cast<float>(host_ms));
  work_units_.push_back(
      static_cast<std::uint32_t>(std::min<std::uint64_t>(work_units, UINT32_MAX)));
}

namespace {
template <typename T>
TickSummary summarize(const FixedVector<T>& samples, std::uint64_t ticks, double lo, double hi) {
  TickSummary s;
  s.ticks = static_cast<std::size_t>(ticks);
  s.min = lo;
  s.max = hi;
  if (samples.empty()) return s;
  std::vector<double> sorted(samples.begin(), samples.end());
  std::sort(sorted.begin(), sorted.end());
  s.median = sorted[sorted.size() / 2];
  const auto p99 = static_cast<std::size_t>(std::ceil(0.99 * static_cast<double>(sorted.size())));
  s.p99 = sorted[std::min(sorted.size() - 1, p99 == 0 ? 0 : p99 - 1)];
  return s;
}
}  // namespace

TickSummary TickStatistics::host_ms() const {
  return summarize(host_ms_, ticks_, host_min_, host_max_);
}
TickSummary TickStatistics::work_units() const {
  return summarize(work_units_, ticks_, static_cast<double>(work_min_),
                   static_cast<double>(work_max_));
}

}  // namespace sae::engine
