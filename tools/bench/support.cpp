#include "tools/bench/support.hpp"

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numeric>

namespace sae::bench {

Summary summarize(std::vector<double> values) {
  Summary s;
  if (values.empty()) return s;
  std::sort(values.begin(), values.end());
  s.samples = values.size();
  s.min = values.front();
  s.max = values.back();
  s.median = values[values.size() / 2];
  const auto p99_index =
      static_cast<std::size_t>(std::ceil(0.99 * static_cast<double>(values.size()))) - 1;
  s.p99 = values[std::min(p99_index, values.size() - 1)];
  s.mean = std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(values.size());
  return s;
}

void print_row(const std::string& name, const Summary& s, const std::string& unit) {
  std::printf("%-44s n=%-6zu median=%-10.4g p99=%-10.4g max=%-10.4g %s\n", name.c_str(), s.samples,
              s.median, s.p99, s.max, unit.c_str());
}

double host_time_ms() {
  using clock = std::chrono::steady_clock;
  return std::chrono::duration<double, std::milli>(clock::now().time_since_epoch()).count();
}

double thread_cpu_time_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

std::string shared_data_dir() {
  if (const char* env = std::getenv("SAE_SHARED_DATA")) return env;
  return SAE_SHARED_DATA_DIR;
}

void print_histogram(const char* name, const engine::HistogramSummary& s, const char* unit) {
  std::printf("%-44s n=%-6llu median=%-10.4g p99=%-10.4g max=%-10.4g %s\n", name,
              static_cast<unsigned long long>(s.count), s.median, s.p99, s.max, unit);
}

void print_tick_statistics(const engine::TickStatistics& statistics, const char* hal_reads) {
  print_histogram("tick, engine's own work (thread CPU)", statistics.compute_ms(), "ms");
  print_histogram(hal_reads, statistics.hal_read_ms(), "ms");
  print_histogram("tick work", statistics.work_units(), "work units");
  for (std::size_t i = 0; i < engine::kTickStageCount; ++i) {
    const auto stage = static_cast<engine::TickStage>(i);
    const std::string name = std::string("  ") + engine::to_string(stage);
    print_histogram((name + " (thread CPU)").c_str(), statistics.stage_ms(stage), "ms");
    print_histogram((name + " (work)").c_str(), statistics.stage_work_units(stage), "work units");
  }
}

}  // namespace sae::bench
