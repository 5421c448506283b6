#pragma once
// The declared memory budget: every module's reservation is listed against one byte budget before
// anything is allocated, and a configuration over budget is refused with the whole list.
#include <cstddef>
#include <string>
#include <vector>

#include "hal/support/status.hpp"

namespace sae::engine {

class MemoryBudget {
 public:
  struct Reservation {
    std::string name;
    std::size_t bytes = 0;
  };

  explicit MemoryBudget(std::size_t budget_bytes) : budget_bytes_(budget_bytes) {}
  void add(std::string name, std::size_t bytes) {
    reservations_.push_back({std::move(name), bytes});
  }
  std::size_t total_bytes() const;
  std::size_t budget_bytes() const { return budget_bytes_; }
  const std::vector<Reservation>& reservations() const { return reservations_; }
  // The reservation table, one "name bytes" line each, then the total against the budget.
  std::string table() const;
  // Error (with the table) when the total exceeds the budget.
  Status check() const;

 private:
  std::size_t budget_bytes_;
  std::vector<Reservation> reservations_;
};

}  // namespace sae::engine
