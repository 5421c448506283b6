#pragma once
// Places the explorer gave up on. Only a real failure adds an entry (the caller decides: a goal
// preempted by a replan or cancelled is not a failure, m-explore-ros2 #51). An entry expires when
// the map around it changes (FUEL's dormant frontiers), because a changed map may have opened the
// way; optionally also after max_age_s. The change test compares a signature of the cell states
// in a square around the entry (count of known cells and an FNV-1a checksum of the states) with
// the one taken when the entry was added. Log-odds changes that leave every state unchanged keep
// the entry.
#include <cstddef>
#include <cstdint>

#include "algos/mapping/occupancy_grid.hpp"
#include "hal/support/fixed_vector.hpp"
#include "hal/support/pose2.hpp"
#include "hal/support/status.hpp"

namespace sae::algos {

struct BlacklistOptions {
  std::size_t max_entries = 32;
  double signature_margin_m = 0.5;  // the signature square has half-size radius + margin
  double max_age_s = 0.0;           // 0 = entries expire only by map change

  Status validate() const;
};

struct MapSignature {
  std::uint32_t known_cells = 0;
  std::uint64_t checksum = 0;
  bool operator==(const MapSignature& o) const {
    return known_cells == o.known_cells && checksum == o.checksum;
  }
  bool operator!=(const MapSignature& o) const { return !(*this == o); }
};

struct BlacklistEntry {
  Point2 position;
  double radius_m = 0.0;
  double time_added_s = 0.0;
  MapSignature signature;
};

enum class BlacklistAddResult : std::uint8_t { added, full, invalid };

class Blacklist {
 public:
  static std::size_t bytes_required(const BlacklistOptions& options);
  Status reserve(const BlacklistOptions& options);

  // Records a failure at `position` (radius_m > 0, finite values) at caller time `time_s`.
  BlacklistAddResult add(const OccupancyGrid& grid, Point2 position, double radius_m,
                         double time_s);
  // Drops entries whose neighbourhood changed (or that are older than max_age_s). Returns how
  // many were dropped. Work: the cells of every entry's square.
  std::size_t expire(const OccupancyGrid& grid, double now_s);
  // True when `p` lies within an entry's radius.
  bool contains(Point2 p) const;
  void clear() { entries_.clear(); }

  std::size_t size() const { return entries_.size(); }
  const BlacklistEntry& entry(std::size_t i) const { return entries_[i]; }

  MapSignature signature(const OccupancyGrid& grid, Point2 position, double radius_m) const;

 private:
  BlacklistOptions options_;
  FixedVector<BlacklistEntry> entries_;
};

}  // namespace sae::algos
