#include "hal/support/declared_ranges.hpp"

#include <string>

namespace sae {

namespace {

// Reads each declared number and reports it when it is outside its range; counts are exact as
// doubles up to 2^53, far above every declared bound.
class DeclaredRangeCheck final : public SettingsVisitor {
 public:
  explicit DeclaredRangeCheck(ValidationReport& report) : report_(&report) {}

  void real(const char* prefix, const char* name, double& field, const char* unit,
            const Range& range) override {
    check(prefix, name, field, unit, range, ValidationReport::Numbers::real);
  }
  void count(const char* prefix, const char* name, std::size_t& field, const char* unit,
             const Range& range) override {
    check(prefix, name, static_cast<double>(field), unit, range, ValidationReport::Numbers::whole);
  }
  void integer(const char* prefix, const char* name, std::int32_t& field, const char* unit,
               const Range& range) override {
    check(prefix, name, field, unit, range, ValidationReport::Numbers::whole);
  }
  void flag(const char*, const char*, bool&) override {}
  void choice(const char*, const char*, std::int32_t&, const char* const*, std::size_t) override {}
  void renamed(const char*, const char*, const char*) override {}

 private:
  void check(const char* prefix, const char* name, double value, const char* unit,
             const Range& range, ValidationReport::Numbers numbers) {
    if (range.contains(value)) return;
    const std::string key = std::string(prefix) + name;
    if (range.is_positive())
      report_->require_positive(key.c_str(), value, unit, numbers);
    else if (range.is_at_least())
      report_->require_at_least(key.c_str(), value, range.min(), unit, numbers);
    else
      report_->require_range(key.c_str(), value, range.min(), range.max(), unit, numbers);
  }
  ValidationReport* report_;
};

}  // namespace

void check_declared_ranges_of(void* context, void (*declare)(void* context, SettingsScope scope),
                              ValidationReport& report, const char* scope_name) {
  DeclaredRangeCheck check(report);
  const SettingsScope root(check);
  declare(context, *scope_name == '\0' ? root : root.scope(scope_name));
}

}  // namespace sae
