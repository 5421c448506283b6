#include "algos/estimation/kidnap_detector.hpp"

namespace sae::algos {

Status KidnapDetectorOptions::validate() const {
  ValidationReport report("kidnap detector");
  report.require(min_judged_beams >= 1, "min_judged_beams must be >= 1");
  report.require_range("contradicting_fraction", contradicting_fraction, 0.01, 1.0, "");
  report.require_range("agreeing_fraction", agreeing_fraction, 0.0, contradicting_fraction, "");
  report.require(agreeing_scans >= 1 && agreeing_scans <= 100000,
                 "agreeing_scans must be within [1, 100000]");
  report.require(breaking_scans >= 1 && breaking_scans <= 100000,
                 "breaking_scans must be within [1, 100000]");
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
  scope.count("min_judged_beams", min_judged_beams, "beams");
  scope.real("contradicting_fraction", contradicting_fraction, "fraction");
  scope.real("agreeing_fraction", agreeing_fraction, "fraction");
  scope.count("agreeing_scans", agreeing_scans, "scans");
  scope.count("breaking_scans", breaking_scans, "scans");
}

}  // namespace sae::algos
