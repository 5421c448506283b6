#pragma once
// A kidnap (the base picked up and set down, or pushed, with neither the encoders nor the gyro
// seeing it) is a sudden break of the agreement between the depth scans and the map around the
// predicted pose (algos/mapping/scan_agreement.hpp): scan after scan agreed, then scans in a row
// contradict it. Drift breaks it slowly (through scans neither agreeing nor contradicting, which
// disarm the detector when more than breaking_scans come in a row) and the tolerance absorbs
// most of it; new ground is not judged. A detection re-arms only after agreeing scans again, so
// one kidnap counts once.
#include <cstddef>

#include "hal/support/settings_registry.hpp"
#include "hal/support/status.hpp"

namespace sae::algos {

struct KidnapDetectorOptions {
  bool enabled = true;
  std::size_t min_judged_beams = 20;    // a scan judging fewer beams says nothing
  double contradicting_fraction = 0.5;  // a scan at least this contradicting is a break
  double agreeing_fraction = 0.1;       // a scan at most this contradicting agrees
  std::size_t agreeing_scans = 10;      // agreeing scans in a row that arm the detector
  // Breaking scans in a row that detect (once armed). One: the break is sharpest on the first
  // scan after the jump, since the scans integrated at the wrong pose put occupied cells beside
  // the next ones' ends within a scan or two (default world, a 0.5 m kidnap at 110 s: 24 of 24
  // judged beams contradicting, then 9 of 29, 13 of 39).
  std::size_t breaking_scans = 1;

  Status validate() const;
  // Its keys, under the scope its owner gives (hal/support/settings_registry.hpp).
  void declare_settings(SettingsScope scope);
};

class KidnapDetector {
 public:
  Status configure(const KidnapDetectorOptions& options);
  // One scan's judged and contradicting beam counts; true on the scan that detects a kidnap.
  bool update(std::size_t judged, std::size_t contradicting);
  std::size_t detections() const { return detections_; }
  // The last judged scan's contradicting fraction (0 before any).
  double last_fraction() const { return last_fraction_; }

 private:
  KidnapDetectorOptions options_;
  std::size_t agreeing_in_row_ = 0;
  std::size_t breaking_in_row_ = 0;
  std::size_t between_in_row_ = 0;
  bool armed_ = false;
  std::size_t detections_ = 0;
  double last_fraction_ = 0.0;
};

}  // namespace sae::algos
