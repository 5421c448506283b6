#include "hal/support/status.hpp"

#include <cmath>
#include <cstdio>

namespace sae {

namespace {
std::string number_text(double value, ValidationReport::Numbers numbers) {
  char buffer[64];
  if (numbers == ValidationReport::Numbers::whole)
    std::snprintf(buffer, sizeof buffer, "%.0f", value);
  else
    std::snprintf(buffer, sizeof buffer, "%g", value);
  return buffer;
}
// "2 m", or "0.5" for a number without a unit.
std::string with_unit(const std::string& value, const char* unit) {
  return *unit == '\0' ? value : value + " " + unit;
}
}  // namespace

void ValidationReport::require_range(const char* field, double value, double lo, double hi,
                                     const char* unit, Numbers numbers) {
  const bool inside = std::isfinite(value) && value >= lo && value <= hi;
  if (inside) return;
  require(false, std::string(field) + " = " + with_unit(number_text(value, numbers), unit) +
                     " is outside [" + number_text(lo, numbers) + ", " +
                     with_unit(number_text(hi, numbers) + "]", unit));
}

void ValidationReport::require_at_least(const char* field, double value, double lo,
                                        const char* unit, Numbers numbers) {
  const bool inside = std::isfinite(value) && value >= lo;
  if (inside) return;
  require(false, std::string(field) + " = " + with_unit(number_text(value, numbers), unit) +
                     " must be >= " + with_unit(number_text(lo, numbers), unit));
}

void ValidationReport::require_positive(const char* field, double value, const char* unit,
                                        Numbers numbers) {
  const bool positive = std::isfinite(value) && value > 0.0;
  if (positive) return;
  require(false, std::string(field) + " = " + with_unit(number_text(value, numbers), unit) +
                     " must be > 0");
}

}  // namespace sae
