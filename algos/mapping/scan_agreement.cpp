#include "algos/mapping/scan_agreement.hpp"

#include "hal/support/declared_ranges.hpp"
#include "hal/support/deterministic_math.hpp"

namespace sae::algos {

Status ScanAgreementOptions::validate() const {
  ValidationReport report("scan agreement");
  check_declared_ranges(*this, report, "");
  return report.status();
}

std::size_t scan_agreement_work_bound(const ScanGeometry& geometry,
                                      const ScanAgreementOptions& options) {
  const std::size_t side = 2 * options.tolerance_cells + 1;
  return geometry.beam_count() * (side * side + 1);
}

ScanAgreement scan_agreement(const OccupancyGrid& grid, const ScanGeometry& geometry,
                             const Pose2& base_pose, const float* ranges_m,
                             const ScanAgreementOptions& options) {
  ScanAgreement out;
  const Pose2 sensor = base_pose.compose(geometry.mount());
  const float occupied = static_cast<float>(grid.options().occupied_threshold);
  const float confident_free = static_cast<float>(options.confident_free_log_odds);
  const int r = static_cast<int>(options.tolerance_cells);
  for (std::size_t b = 0; b < geometry.beam_count(); ++b) {
    const double range = ranges_m[b];
    if (!(range > 0.0)) continue;
    const CosSin direction = cos_sin(sensor.yaw + geometry.bearing_rad(b));
    const CellIndex end =
        grid.cell_at({sensor.x + range * direction.cos, sensor.y + range * direction.sin});
    ++out.work_units;
    if (!grid.contains(end)) continue;
    const float at_end = grid.log_odds(end);
    bool near_occupied = false;
    bool sure = at_end <= confident_free;
    for (int dy = -r; dy <= r && !near_occupied; ++dy)
      for (int dx = -r; dx <= r && !near_occupied; ++dx) {
        const CellIndex c{end.x + dx, end.y + dy};
        if (!grid.contains(c)) continue;
        ++out.work_units;
        near_occupied = grid.log_odds(c) > occupied;
      }
    if (near_occupied) sure = true;
    if (!sure) continue;
    ++out.judged;
    if (!near_occupied) ++out.contradicting;
  }
  return out;
}

void ScanAgreementOptions::declare_settings(SettingsScope scope) {
  scope.count("tolerance_cells", tolerance_cells, "cells", {0, 10});
  scope.real("confident_free_log_odds", confident_free_log_odds, "log-odds", {-100.0, 0.0});
}

}  // namespace sae::algos
