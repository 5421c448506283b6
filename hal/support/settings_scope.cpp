#include "hal/support/settings_scope.hpp"

#include <cmath>
#include <cstdlib>
#include <cstring>

namespace sae {

bool Range::contains(double value) const {
  switch (kind_) {
    case Kind::any:
      return true;
    case Kind::within:
      return std::isfinite(value) && value >= min_ && value <= max_;
    case Kind::at_least:
      return std::isfinite(value) && value >= min_;
    case Kind::positive:
      return std::isfinite(value) && value > 0.0;
  }
  return false;
}

SettingsScope SettingsScope::scope(const char* name) const {
  SettingsScope inner(*visitor_);
  const std::size_t length = std::strlen(prefix_);
  const std::size_t name_length = std::strlen(name);
  if (length + name_length + 1 > kMaxPrefixLength) std::abort();
  std::memcpy(inner.prefix_, prefix_, length);
  std::memcpy(inner.prefix_ + length, name, name_length);
  inner.prefix_[length + name_length] = '.';
  inner.prefix_[length + name_length + 1] = '\0';
  return inner;
}

}  // namespace sae
