#pragma once
// What each tick cost, for reports and benchmarks: the engine's own compute per stage, in work
// units (deterministic) and thread CPU time (measured for reporting only; never read by a
// decision), the time spent inside HAL reads apart (on the device a frame read is a buffer
// dequeue, in the simulator it is ray casting and rendering: the backend's cost, not the
// engine's), and deadline overruns. Fixed memory whatever the run's length (log histograms).
#include <array>
#include <cstddef>
#include <cstdint>

#include "engine/log_histogram.hpp"

namespace sae::engine {

// The stages of one tick, in the order they run.
enum class TickStage : std::uint8_t {
  perception,   // dead reckoning, scan extraction, grid update, keyframe decision
  visual,       // ORB, stereo points, loop-closure search and verification
  slam,         // pose-graph optimisation, keyframe correction, grid rebuild
  relocaliser,  // matching against a loaded map
  snapshot,     // the world snapshot
  mission,      // the state machine and its planners
  motion,       // the local planner's command
  calibration,  // odometry calibration: scan matching of keyframes, calibration filters
};
constexpr std::size_t kTickStageCount = 8;
const char* to_string(TickStage stage);

// One tick's figures, filled by the engine as the stages run.
struct TickCost {
  std::array<double, kTickStageCount> stage_ms{};
  std::array<std::uint64_t, kTickStageCount> stage_work_units{};
  double hal_read_ms = 0.0;
  double compute_ms = 0.0;  // the engine's own: the whole tick less hal_read_ms
  bool overrun = false;

  std::uint64_t work_units() const;
  double& ms(TickStage stage) { return stage_ms[static_cast<std::size_t>(stage)]; }
  std::uint64_t& work(TickStage stage) { return stage_work_units[static_cast<std::size_t>(stage)]; }
};

class TickStatistics {
 public:
  static std::size_t bytes_required();
  Status reserve();
  // Each stage's work budget per tick (TickStage order); ticks above one are counted per stage.
  void set_budgets(const std::array<std::uint64_t, kTickStageCount>& budgets) {
    budgets_ = budgets;
  }
  void record(const TickCost& cost);

  std::uint64_t ticks() const { return ticks_; }
  std::uint64_t overruns() const { return overruns_; }
  // The largest work units of any one tick, per stage and in all (exact).
  std::uint64_t max_work_units() const { return max_work_units_; }
  std::uint64_t max_stage_work_units(TickStage stage) const {
    return max_stage_work_units_[static_cast<std::size_t>(stage)];
  }
  std::uint64_t budget(TickStage stage) const { return budgets_[static_cast<std::size_t>(stage)]; }
  // Ticks in which the stage did more work than its budget.
  std::uint64_t budget_overruns(TickStage stage) const {
    return budget_overruns_[static_cast<std::size_t>(stage)];
  }
  HistogramSummary compute_ms() const { return compute_ms_.summary(); }
  HistogramSummary hal_read_ms() const { return hal_read_ms_.summary(); }
  HistogramSummary work_units() const { return work_units_.summary(); }
  HistogramSummary stage_ms(TickStage stage) const {
    return stage_ms_[static_cast<std::size_t>(stage)].summary();
  }
  HistogramSummary stage_work_units(TickStage stage) const {
    return stage_work_units_[static_cast<std::size_t>(stage)].summary();
  }

 private:
  static LogHistogramOptions ms_options();
  static LogHistogramOptions work_options();

  LogHistogram compute_ms_, hal_read_ms_, work_units_;
  std::array<LogHistogram, kTickStageCount> stage_ms_, stage_work_units_;
  std::array<std::uint64_t, kTickStageCount> max_stage_work_units_{};
  std::array<std::uint64_t, kTickStageCount> budgets_{};  // 0: no budget
  std::array<std::uint64_t, kTickStageCount> budget_overruns_{};
  std::uint64_t max_work_units_ = 0;
  std::uint64_t ticks_ = 0;
  std::uint64_t overruns_ = 0;
};

}  // namespace sae::engine
