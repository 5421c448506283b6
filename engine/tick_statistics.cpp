#include "engine/tick_statistics.hpp"

#include <algorithm>

#include "hal/support/enum_name.hpp"

namespace sae::engine {

const char* to_string(TickStage stage) {
  return enum_name(stage, {"perception", "visual", "slam", "relocaliser", "snapshot", "mission",
                           "motion", "calibration"});
}

std::uint64_t TickCost::work_units() const {
  std::uint64_t sum = 0;
  for (std::uint64_t w : stage_work_units) sum += w;
  return sum;
}

// Milliseconds from 1 us to 100 s; work units from 1 to 1e12, both at 1 %.
LogHistogramOptions TickStatistics::ms_options() {
  LogHistogramOptions o;
  o.smallest_value = 1e-3;
  o.largest_value = 1e5;
  return o;
}
LogHistogramOptions TickStatistics::work_options() {
  LogHistogramOptions o;
  o.smallest_value = 1.0;
  o.largest_value = 1e12;
  return o;
}

std::size_t TickStatistics::bytes_required() {
  return (2 + kTickStageCount) * LogHistogram::bytes_required(ms_options()) +
         (1 + kTickStageCount) * LogHistogram::bytes_required(work_options());
}

Status TickStatistics::reserve() {
  for (LogHistogram* h : {&compute_ms_, &hal_read_ms_})
    if (Status s = h->reserve(ms_options()); !s) return s;
  if (Status s = work_units_.reserve(work_options()); !s) return s;
  for (std::size_t i = 0; i < kTickStageCount; ++i) {
    if (Status s = stage_ms_[i].reserve(ms_options()); !s) return s;
    if (Status s = stage_work_units_[i].reserve(work_options()); !s) return s;
  }
  max_stage_work_units_.fill(0);
  budget_overruns_.fill(0);
  max_work_units_ = 0;
  ticks_ = overruns_ = 0;
  return Status::ok();
}

void TickStatistics::record(const TickCost& cost) {
  ++ticks_;
  if (cost.overrun) ++overruns_;
  compute_ms_.record(cost.compute_ms);
  hal_read_ms_.record(cost.hal_read_ms);
  const std::uint64_t work = cost.work_units();
  work_units_.record(static_cast<double>(work));
  max_work_units_ = std::max(max_work_units_, work);
  for (std::size_t i = 0; i < kTickStageCount; ++i) {
    stage_ms_[i].record(cost.stage_ms[i]);
    stage_work_units_[i].record(static_cast<double>(cost.stage_work_units[i]));
    max_stage_work_units_[i] = std::max(max_stage_work_units_[i], cost.stage_work_units[i]);
    if (budgets_[i] > 0 && cost.stage_work_units[i] > budgets_[i]) ++budget_overruns_[i];
  }
}

}  // namespace sae::engine
