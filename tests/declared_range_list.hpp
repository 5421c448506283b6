#pragma once
// Every key a declaration gives a range, with a value just outside it: for tests that set each
// one through the settings registry and expect validate() to refuse it, naming the key.
#include <cstdint>
#include <string>
#include <vector>

#include "hal/support/number_text.hpp"
#include "hal/support/settings_scope.hpp"

namespace sae::test {

struct OutOfRangeSetting {
  std::string key;
  std::string value;  // as typed: 1 below the range (0 for a positive one), or 1 above it
};

class DeclaredRangeList final : public SettingsVisitor {
 public:
  const std::vector<OutOfRangeSetting>& settings() const { return settings_; }

  void real(const char* prefix, const char* name, double&, const char*,
            const Range& range) override {
    if (!range.checked()) return;
    const double outside = range.is_positive() ? 0.0 : range.min() - 1.0;
    settings_.push_back({std::string(prefix) + name, format_real(outside)});
  }
  void count(const char* prefix, const char* name, std::size_t&, const char*,
             const Range& range) override {
    whole(prefix, name, range);
  }
  void integer(const char* prefix, const char* name, std::int32_t&, const char*,
               const Range& range) override {
    whole(prefix, name, range);
  }
  void flag(const char*, const char*, bool&) override {}
  void choice(const char*, const char*, std::int32_t&, const char* const*, std::size_t) override {}
  void renamed(const char*, const char*, const char*) override {}

 private:
  // A count cannot be set below 0: a range from 0 is left above its end.
  void whole(const char* prefix, const char* name, const Range& range) {
    if (!range.checked()) return;
    const double outside = range.is_positive()   ? 0.0
                           : range.min() >= 1.0  ? range.min() - 1.0
                           : range.is_at_least() ? range.min() - 1.0
                                                 : range.max() + 1.0;
    settings_.push_back(
        {std::string(prefix) + name, std::to_string(static_cast<std::int64_t>(outside))});
  }
  std::vector<OutOfRangeSetting> settings_;
};

}  // namespace sae::test
