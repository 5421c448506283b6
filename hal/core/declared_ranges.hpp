#pragma once
// The range half of validate(): runs an options struct's own `declare_settings` against a visitor
// that only reads, and reports every number outside the range declared with its key, named as
// "key = value unit is outside [min, max] unit" (or "... must be > 0"). The key is named under the
// scope the caller gives ("slam" reports "slam.max_edges"; "" the bare name). What a range cannot
// say (relations between fields, choices, sub-structs) stays written out in validate(). Allocates
// only to word a problem: nothing while every value is inside its range.
#include "hal/core/settings_scope.hpp"
#include "hal/core/status.hpp"

namespace sae {

class DeclaredRangeCheck final : public SettingsVisitor {
 public:
  explicit DeclaredRangeCheck(ValidationReport& report) : report_(&report) {}

  void real(const char* prefix, const char* name, double& field, const char* unit,
            const Range& range) override;
  void count(const char* prefix, const char* name, std::size_t& field, const char* unit,
             const Range& range) override;
  void integer(const char* prefix, const char* name, std::int32_t& field, const char* unit,
               const Range& range) override;
  void flag(const char*, const char*, bool&) override {}
  void choice(const char*, const char*, std::int32_t&, const char* const*, std::size_t) override {}
  void renamed(const char*, const char*, const char*) override {}

 private:
  void whole(const char* prefix, const char* name, double value, const char* unit,
             const Range& range);
  ValidationReport* report_;
};

// `declare(options, scope)` declares some of `options`' keys (a struct's declare_settings, or the
// part of one that is the struct's own); their declared ranges are checked into `report`, named
// under `scope_name` ("" for the bare names, "sim.faults" for nested scopes).
template <class Options, class Declare>
void check_declared_ranges(const Options& options, Declare declare, ValidationReport& report,
                           const char* scope_name) {
  DeclaredRangeCheck check(report);
  SettingsScope root(check);
  // A declaration binds its fields by reference so that a registry can write them; this visitor
  // only reads them, so validate() stays a const member function.
  Options& fields = const_cast<Options&>(options);
  declare(fields, *scope_name == '\0' ? root : root.scope(scope_name));
}

// The common case: the whole of `options.declare_settings`.
template <class Options>
void check_declared_ranges(const Options& options, ValidationReport& report,
                           const char* scope_name) {
  check_declared_ranges(
      options, [](Options& fields, SettingsScope scope) { fields.declare_settings(scope); }, report,
      scope_name);
}

}  // namespace sae
