#include "hal/core/declared_ranges.hpp"

#include <cstdio>
#include <string>

namespace sae {

namespace {
std::string whole_text(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.0f", value);
  return buffer;
}
std::string real_text(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g", value);
  return buffer;
}
std::string with_unit(const std::string& value, const char* unit) {
  return *unit == '\0' ? value : value + " " + unit;
}
}  // namespace

void DeclaredRangeCheck::real(const char* prefix, const char* name, double& field, const char* unit,
                              const Range& range) {
  if (range.contains(field)) return;
  const std::string key = std::string(prefix) + name;
  if (range.is_positive())
    report_->require_positive(key.c_str(), field, unit);
  else if (range.is_at_least())
    report_->require(false, key + " = " + with_unit(real_text(field), unit) +
                                " must be >= " + with_unit(real_text(range.min()), unit));
  else
    report_->require_range(key.c_str(), field, range.min(), range.max(), unit);
}

void DeclaredRangeCheck::count(const char* prefix, const char* name, std::size_t& field,
                               const char* unit, const Range& range) {
  whole(prefix, name, static_cast<double>(field), unit, range);
}

void DeclaredRangeCheck::integer(const char* prefix, const char* name, std::int32_t& field,
                                 const char* unit, const Range& range) {
  whole(prefix, name, static_cast<double>(field), unit, range);
}

// Counts up to 2^53 are exact as doubles, and every declared bound is far below.
void DeclaredRangeCheck::whole(const char* prefix, const char* name, double value, const char* unit,
                               const Range& range) {
  if (range.contains(value)) return;
  const std::string said = std::string(prefix) + name + " = " + with_unit(whole_text(value), unit);
  if (range.is_positive())
    report_->require(false, said + " must be > 0");
  else if (range.is_at_least())
    report_->require(false, said + " must be >= " + with_unit(whole_text(range.min()), unit));
  else
    report_->require(false, said + " is outside [" + whole_text(range.min()) + ", " +
                                with_unit(whole_text(range.max()) + "]", unit));
}

}  // namespace sae
