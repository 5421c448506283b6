#include "hal/core/status.hpp"

#include <cmath>
#include <cstdio>

namespace sae {

namespace {
std::string format_double(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%g", value);
  return buffer;
}
// "2 m", or "0.5" for a number without a unit.
std::string with_unit(const std::string& value, const char* unit) {
  return *unit == '\0' ? value : value + " " + unit;
}
}  // namespace

void ValidationReport::require_range(const char* field, double value, double lo, double hi,
                                     const char* unit) {
  const bool inside = std::isfinite(value) && value >= lo && value <= hi;
  require(inside, std::string(field) + " = " + with_unit(format_double(value), unit) +
                      " is outside [" + format_double(lo) + ", " +
                      with_unit(format_double(hi) + "]", unit));
}

void ValidationReport::require_positive(const char* field, double value, const char* unit) {
  const bool positive = std::isfinite(value) && value > 0.0;
  require(positive,
          std::string(field) + " = " + with_unit(format_double(value), unit) + " must be > 0");
}

}  // namespace sae
