#include "engine/memory_budget.hpp"

#include <cstdio>

namespace sae::engine {

std::size_t MemoryBudget::total_bytes() const {
  std::size_t total = 0;
  for (const auto& r : reservations_) total += r.bytes;
  return total;
}

std::string MemoryBudget::table() const {
  std::string out;
  char line[160];
  for (const auto& r : reservations_) {
    std::snprintf(line, sizeof line, "  %-32s %12zu bytes\n", r.name.c_str(), r.bytes);
    out += line;
  }
  std::snprintf(line, sizeof line, "  %-32s %12zu bytes of a budget of %zu bytes\n", "total",
                total_bytes(), budget_bytes_);
  out += line;
  return out;
}

Status MemoryBudget::check() const {
  if (total_bytes() <= budget_bytes_) return Status::ok();
  char head[160];
  std::snprintf(head, sizeof head,
                "memory budget exceeded: the configuration reserves %zu bytes, the budget "
                "(engine.memory_budget_bytes) is %zu bytes:\n",
                total_bytes(), budget_bytes_);
  return Status::error(head + table());
}

}  // namespace sae::engine
