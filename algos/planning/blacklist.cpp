#include "algos/planning/blacklist.hpp"

#include <cmath>

namespace sae::algos {

Status BlacklistOptions::validate() const {
  ValidationReport report("blacklist");
  report.require(max_entries >= 1 && max_entries <= 4096,
                 "max_entries = " + std::to_string(max_entries) + " must lie in [1, 4096]");
  report.require_range("signature_margin_m", signature_margin_m, 0.0, 10.0, "m");
  report.require_range("max_age_s", max_age_s, 0.0, 1e9, "s");
  return report.status();
}

std::size_t Blacklist::bytes_required(const BlacklistOptions& options) {
  return FixedVector<BlacklistEntry>::bytes_for(options.max_entries);
}

Status Blacklist::reserve(const BlacklistOptions& options) {
  const Status valid = options.validate();
  if (!valid) return valid;
  options_ = options;
  entries_.reserve_capacity(options.max_entries);
  return Status::ok();
}

MapSignature Blacklist::signature(const OccupancyGrid& grid, Point2 position,
                                  double radius_m) const {
  MapSignature s;
  const double half = radius_m + options_.signature_margin_m;
  const CellIndex lo = grid.cell_at({position.x - half, position.y - half});
  const CellIndex hi = grid.cell_at({position.x + half, position.y + half});
  std::uint64_t hash = 0xcbf29ce484222325ull;  // FNV-1a over (state) per cell, outside = unknown
  for (int y = lo.y; y <= hi.y; ++y) {
    for (int x = lo.x; x <= hi.x; ++x) {
      const CellState state = grid.state_or_unknown({x, y});
      if (state != CellState::unknown) ++s.known_cells;
      hash ^= static_cast<std::uint64_t>(state);
      hash *= 0x100000001b3ull;
    }
  }
  s.checksum = hash;
  return s;
}

BlacklistAddResult Blacklist::add(const OccupancyGrid& grid, Point2 position, double radius_m,
                                  double time_s) {
  if (!std::isfinite(position.x) || !std::isfinite(position.y) || !std::isfinite(time_s) ||
      !(radius_m > 0.0) || !std::isfinite(radius_m) || radius_m > 10.0)
    return BlacklistAddResult::invalid;
  BlacklistEntry e;
  e.position = position;
  e.radius_m = radius_m;
  e.time_added_s = time_s;
  e.signature = signature(grid, position, radius_m);
  return entries_.push_back(e) ? BlacklistAddResult::added : BlacklistAddResult::full;
}

std::size_t Blacklist::expire(const OccupancyGrid& grid, double now_s) {
  std::size_t kept = 0, dropped = 0;
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    const BlacklistEntry& e = entries_[i];
    const bool too_old = options_.max_age_s > 0.0 && now_s - e.time_added_s > options_.max_age_s;
    const bool changed = signature(grid, e.position, e.radius_m) != e.signature;
    if (too_old || changed) {
      ++dropped;
      continue;
    }
    entries_[kept++] = e;
  }
  entries_.resize(kept);
  return dropped;
}

bool Blacklist::contains(Point2 p) const {
  for (const BlacklistEntry& e : entries_)
    if (distance(p, e.position) <= e.radius_m) return true;
  return false;
}

}  // namespace sae::algos
