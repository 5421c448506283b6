#pragma once
// How far a depth scan agrees with the occupancy grid around the pose it is predicted from (before
// it is integrated): the evidence of a kidnap, a pose that has jumped without the odometry seeing
// it. Only where the map is sure is a beam judged: a return whose end cell the map holds
// confidently free (seen clear again and again) with no occupied cell within tolerance_cells
// contradicts the map (the scan sees a wall where the map has seen through); a return with an
// occupied cell within tolerance agrees. Ends in unknown or weakly known space, and beams without
// a return, say nothing: new ground, and a pose error under the tolerance (drift), are no
// contradiction.
#include <cstddef>

#include "algos/mapping/occupancy_grid.hpp"
#include "algos/mapping/scan.hpp"
#include "hal/support/pose2.hpp"
#include "hal/support/settings_registry.hpp"
#include "hal/support/status.hpp"

namespace sae::algos {

struct ScanAgreementOptions {
  std::size_t tolerance_cells = 2;        // occupied within this many cells of an end agrees
  double confident_free_log_odds = -2.0;  // at or below: confidently free (5 clear passes)

  Status validate() const;
  // Its keys, under the scope its owner gives (hal/support/settings_registry.hpp).
  void declare_settings(SettingsScope scope);
};

struct ScanAgreement {
  std::size_t judged = 0;         // returns whose end the map is sure about
  std::size_t contradicting = 0;  // of those, ending in confidently free space
  std::size_t work_units = 0;     // cells read
};

ScanAgreement scan_agreement(const OccupancyGrid& grid, const ScanGeometry& geometry,
                             const Pose2& base_pose, const float* ranges_m,
                             const ScanAgreementOptions& options);
// The most cells scan_agreement() reads for one scan of this geometry (its work-unit bound).
std::size_t scan_agreement_work_bound(const ScanGeometry& geometry,
                                      const ScanAgreementOptions& options);

}  // namespace sae::algos
