#include "engine/log_histogram.hpp"

#include <algorithm>
#include <cmath>

#include "hal/support/deterministic_math.hpp"

namespace sae::engine {

namespace {
std::size_t bin_count(const LogHistogramOptions& options) {
  const double steps = sae::log(options.largest_value / options.smallest_value) /
                       sae::log1p(options.relative_resolution);
  return static_cast<std::size_t>(std::ceil(steps)) + 3;
}
}  // namespace

Status LogHistogramOptions::validate() const {
  ValidationReport report("histogram");
  report.require(smallest_value > 0.0 && largest_value > smallest_value,
                 "histogram range must satisfy 0 < smallest_value < largest_value");
  report.require_range("histogram.relative_resolution", relative_resolution, 1e-4, 1.0, "");
  Status s = report.status();
  if (!s) return s;
  if (bin_count(*this) > 1000000)
    return Status::error("histogram: more than a million bins; widen relative_resolution");
  return Status::ok();
}

std::size_t LogHistogram::bytes_required(const LogHistogramOptions& options) {
  return bin_count(options) * sizeof(std::uint32_t);
}

Status LogHistogram::reserve(const LogHistogramOptions& options) {
  if (Status s = options.validate(); !s) return s;
  options_ = options;
  log_smallest_ = sae::log(options.smallest_value);
  log_step_ = sae::log1p(options.relative_resolution);
  const std::size_t bins = bin_count(options);
  bins_.reserve_capacity(bins);
  bins_.resize(bins, 0);
  clear();
  return Status::ok();
}

void LogHistogram::clear() {
  std::fill(bins_.begin(), bins_.end(), 0u);
  count_ = 0;
  min_ = max_ = 0.0;
}

void LogHistogram::record(double value) {
  if (bins_.empty() || !std::isfinite(value)) return;
  if (count_ == 0) min_ = max_ = value;
  min_ = std::min(min_, value);
  max_ = std::max(max_, value);
  ++count_;
  std::size_t bin = 0;
  if (value > 0.0) {
    const double steps = (sae::log(value) - log_smallest_) / log_step_;
    bin = steps <= 0.0 ? 1
                       : std::min(bins_.size() - 1, static_cast<std::size_t>(std::ceil(steps)) + 1);
  }
  if (bins_[bin] != UINT32_MAX) ++bins_[bin];
}

double LogHistogram::upper_edge(std::size_t bin) const {
  if (bin == 0) return 0.0;
  if (bin + 1 >= bins_.size()) return max_;
  return sae::exp(log_smallest_ + static_cast<double>(bin - 1) * log_step_);
}

double LogHistogram::quantile(double fraction) const {
  if (count_ == 0) return 0.0;
  const double wanted = std::ceil(std::clamp(fraction, 0.0, 1.0) * static_cast<double>(count_));
  const auto rank = static_cast<std::uint64_t>(std::max(1.0, wanted));
  std::uint64_t seen = 0;
  for (std::size_t bin = 0; bin < bins_.size(); ++bin) {
    seen += bins_[bin];
    if (seen >= rank) return std::clamp(upper_edge(bin), min_, max_);
  }
  return max_;
}

HistogramSummary LogHistogram::summary() const {
  HistogramSummary s;
  s.count = count_;
  s.min = min_;
  s.max = max_;
  s.median = quantile(0.5);
  s.p99 = quantile(0.99);
  return s;
}

}  // namespace sae::engine
