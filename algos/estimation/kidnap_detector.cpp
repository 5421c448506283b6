#include "algos/estimation/kidnap_detector.hpp"

#include "hal/support/declared_ranges.hpp"

namespace sae::algos {

Status KidnapDetectorOptions::validate() const {
  ValidationReport report("kidnap detector");
  check_declared_ranges(*this, report, "");
  report.require_range("agreeing_fraction", agreeing_fraction, 0.0, contradicting_fraction,
                       "fraction");
  return report.status();
}

Status KidnapDetector::configure(const KidnapDetectorOptions& options) {
  const Status valid = options.validate();
  if (!valid) return valid;
  *this = KidnapDetector();
  options_ = options;
  return Status::ok();
}

bool KidnapDetector::update(std::size_t judged, std::size_t contradicting) {
  if (!options_.enabled || judged < options_.min_judged_beams) return false;
  last_fraction_ = static_cast<double>(contradicting) / static_cast<double>(judged);
  if (last_fraction_ <= options_.agreeing_fraction) {
    breaking_in_row_ = 0;
    between_in_row_ = 0;
    if (++agreeing_in_row_ >= options_.agreeing_scans) armed_ = true;
    return false;
  }
  agreeing_in_row_ = 0;
  if (last_fraction_ < options_.contradicting_fraction) {
    // Neither agreeing nor breaking: drift growing past the tolerance passes through here, a
    // kidnap at most for a scan or two (a view half on new ground); a longer spell disarms.
    breaking_in_row_ = 0;
    if (++between_in_row_ > options_.breaking_scans) armed_ = false;
    return false;
  }
  between_in_row_ = 0;
  if (!armed_ || ++breaking_in_row_ < options_.breaking_scans) return false;
  armed_ = false;
  breaking_in_row_ = 0;
  ++detections_;
  return true;
}

void KidnapDetectorOptions::declare_settings(SettingsScope scope) {
  scope.flag("enabled", enabled);
  scope.count("min_judged_beams", min_judged_beams, "beams", Range::at_least(1));
  scope.real("contradicting_fraction", contradicting_fraction, "fraction", {0.01, 1.0});
  scope.real("agreeing_fraction", agreeing_fraction, "fraction");  // [0, contradicting_fraction]
  scope.count("agreeing_scans", agreeing_scans, "scans", {1, 100000});
  scope.count("breaking_scans", breaking_scans, "scans", {1, 100000});
}

}  // namespace sae::algos
