// Tick statistics: the log histogram's percentiles against a sorted copy of the same samples (the
// textbook definition: the smallest value with at least a fraction q of the samples at or below
// it), and the stage accounting of TickStatistics.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "engine/log_histogram.hpp"
#include "engine/tick_statistics.hpp"
#include "hal/support/random.hpp"

using namespace sae;

namespace {
double sorted_quantile(std::vector<double> values, double q) {
  std::sort(values.begin(), values.end());
  const auto rank =
      static_cast<std::size_t>(std::max(1.0, std::ceil(q * static_cast<double>(values.size()))));
  return values[rank - 1];
}
}  // namespace

TEST_CASE("log histogram percentiles lie within one bin above the exact sample percentile") {
  engine::LogHistogramOptions options;
  options.smallest_value = 1e-3;
  options.largest_value = 1e6;
  options.relative_resolution = 0.01;
  engine::LogHistogram histogram;
  REQUIRE(histogram.reserve(options));
  Random random(42);
  for (int trial = 0; trial < 20; ++trial) {
    histogram.clear();
    std::vector<double> values;
    const int n = 1 + static_cast<int>(random.next_u64() % 5000);
    for (int i = 0; i < n; ++i) {
      // Log-uniform over six decades, with some exact zeros and repeats.
      const double u = random.uniform();
      double v = std::pow(10.0, -2.0 + 7.0 * u);
      if (random.next_u64() % 17 == 0) v = 0.0;
      if (random.next_u64() % 13 == 0 && !values.empty()) v = values.back();
      values.push_back(v);
      histogram.record(v);
    }
    REQUIRE(histogram.count() == values.size());
    CHECK(histogram.min() == *std::min_element(values.begin(), values.end()));
    CHECK(histogram.max() == *std::max_element(values.begin(), values.end()));
    for (double q : {0.0, 0.01, 0.5, 0.9, 0.99, 1.0}) {
      const double exact = sorted_quantile(values, q);
      const double estimate = histogram.quantile(q);
      INFO("n=" << n << " q=" << q << " exact=" << exact << " estimate=" << estimate);
      CHECK(estimate >= exact);
      // Below smallest_value every value shares one bin, whose edge is smallest_value.
      CHECK(estimate <= std::max(exact * (1.0 + 1e-9) * 1.01, options.smallest_value));
    }
  }
}

TEST_CASE("log histogram: empty, zeros, overflow and non-finite values") {
  engine::LogHistogramOptions options;
  options.smallest_value = 1.0;
  options.largest_value = 100.0;
  engine::LogHistogram histogram;
  REQUIRE(histogram.reserve(options));
  CHECK(histogram.summary().count == 0);
  CHECK(histogram.quantile(0.5) == 0.0);
  histogram.record(0.0);
  histogram.record(0.0);
  histogram.record(1e9);  // beyond the range: the top bin, reported as the exact max
  histogram.record(std::nan(""));
  CHECK(histogram.count() == 3);
  CHECK(histogram.quantile(0.5) == 0.0);
  CHECK(histogram.quantile(1.0) == 1e9);
  CHECK(histogram.summary().max == 1e9);
  engine::LogHistogramOptions bad = options;
  bad.largest_value = 0.5;
  CHECK_FALSE(bad.validate());
}

TEST_CASE("tick statistics keep each stage apart and sum the work units") {
  engine::TickStatistics statistics;
  REQUIRE(statistics.reserve());
  for (int tick = 1; tick <= 100; ++tick) {
    engine::TickCost cost;
    cost.work(engine::TickStage::visual) = tick == 50 ? 1000000 : 0;
    cost.work(engine::TickStage::motion) = 100;
    cost.ms(engine::TickStage::mission) = 0.01 * tick;
    cost.compute_ms = 0.01 * tick + 1.0;
    cost.hal_read_ms = 2.0;
    cost.overrun = tick % 25 == 0;
    statistics.record(cost);
  }
  CHECK(statistics.ticks() == 100);
  CHECK(statistics.overruns() == 4);
  CHECK(statistics.max_stage_work_units(engine::TickStage::visual) == 1000000);
  CHECK(statistics.max_stage_work_units(engine::TickStage::motion) == 100);
  CHECK(statistics.max_work_units() == 1000100);
  CHECK(statistics.stage_work_units(engine::TickStage::visual).median == 0.0);
  CHECK(statistics.stage_work_units(engine::TickStage::motion).median ==
        Approx(100).epsilon(0.011));
  // Mission times 0.01 .. 1.00 ms: median 0.50 (rank 50), p99 0.99 (rank 99), within 1 %.
  const engine::HistogramSummary mission = statistics.stage_ms(engine::TickStage::mission);
  CHECK(mission.median >= 0.50 - 1e-12);
  CHECK(mission.median <= 0.50 * 1.0101);
  CHECK(mission.p99 >= 0.99 - 1e-12);
  CHECK(mission.p99 <= 0.99 * 1.0101);
  CHECK(mission.max == Approx(1.0));
  CHECK(statistics.hal_read_ms().median == Approx(2.0).epsilon(0.011));
}

TEST_CASE(
    "a tick above a stage's budget is counted for that stage only, one at the budget is not") {
  engine::TickStatistics statistics;
  REQUIRE(statistics.reserve());
  std::array<std::uint64_t, engine::kTickStageCount> budgets{};
  budgets[static_cast<std::size_t>(engine::TickStage::visual)] = 1000;
  budgets[static_cast<std::size_t>(engine::TickStage::motion)] = 100;
  statistics.set_budgets(budgets);  // the other stages: no budget (0)
  for (int tick = 1; tick <= 10; ++tick) {
    engine::TickCost cost;
    cost.work(engine::TickStage::visual) =
        999 + static_cast<std::uint64_t>(tick % 3);  // 1000 1001 999
    cost.work(engine::TickStage::motion) = 100;      // at the budget: never over
    cost.work(engine::TickStage::slam) = 1000000;    // no budget: never counted
    statistics.record(cost);
  }
  // Ticks 1..10 give tick % 3 = 1, 2, 0, 1, 2, 0, 1, 2, 0, 1: visual 1001 on ticks 2, 5 and 8.
  CHECK(statistics.budget_overruns(engine::TickStage::visual) == 3);
  CHECK(statistics.budget_overruns(engine::TickStage::motion) == 0);
  CHECK(statistics.budget_overruns(engine::TickStage::slam) == 0);
  CHECK(statistics.budget(engine::TickStage::visual) == 1000);
  REQUIRE(statistics.reserve());  // a new run starts with no overruns
  CHECK(statistics.budget_overruns(engine::TickStage::visual) == 0);
}
