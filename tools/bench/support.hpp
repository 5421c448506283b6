#pragma once
// Shared by the benchmark programs: sample statistics, allocation counts, and one printed row per
// measurement (the process's memory: tools/common/process_memory.hpp). Benchmarks print figures;
// they never assert on time.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "engine/tick_statistics.hpp"

namespace sae::bench {

struct Summary {
  std::size_t samples = 0;
  double min = 0.0, median = 0.0, p99 = 0.0, max = 0.0, mean = 0.0;
};
Summary summarize(std::vector<double> values);

// Prints "name: n=.. median=.. p99=.. max=.. unit" in one line.
void print_row(const std::string& name, const Summary& s, const std::string& unit);

// Monotonic host time in milliseconds (benchmarks only: never in engine decisions).
double host_time_ms();
// CPU time of the calling thread in milliseconds: unlike wall time it does not count the time the
// thread was preempted, so figures stay comparable on a loaded machine.
double thread_cpu_time_ms();

std::string shared_data_dir();

// Prints "name n=.. median=.. p99=.. max=.. unit" for one of the engine's histograms.
void print_histogram(const char* name, const engine::HistogramSummary& s, const char* unit);
// Prints what a run's ticks cost: the engine's own work, the HAL reads (`hal_reads` says what
// they were in this run), the work units, then each stage's thread CPU time and work units.
void print_tick_statistics(const engine::TickStatistics& statistics, const char* hal_reads);

}  // namespace sae::bench
