#pragma once
// The range half of validate(): runs an options struct's own `declare_settings` against a visitor
// that only reads, and reports every number outside the range declared with its key, named as
// "key = value unit is outside [min, max] unit" (ValidationReport's wording). The key is named
// under the scope the caller gives ("slam" reports "slam.max_edges"; "" the bare name). What a
// range cannot say (relations between fields, choices, sub-structs) stays written out in
// validate(). Allocates only to word a problem: nothing while every value is inside its range.
#include "hal/support/settings_scope.hpp"
#include "hal/support/status.hpp"

namespace sae {

// Runs `declare(options, scope)` against the range check, `context` being what it declares.
void check_declared_ranges_of(void* context, void (*declare)(void* context, SettingsScope scope),
                              ValidationReport& report, const char* scope_name);

// `declare(options, scope)` declares some of `options`' keys (a struct's declare_settings, or the
// part of one that is the struct's own); their declared ranges are checked into `report`, named
// under `scope_name` ("" for the bare names, "sim.faults" for nested scopes).
template <class Options, class Declare>
void check_declared_ranges(const Options& options, Declare declare, ValidationReport& report,
                           const char* scope_name) {
  struct Call {
    Options* options;
    Declare* declare;
  };
  // A declaration binds its fields by reference so that a registry can write them; the range
  // check only reads them, so validate() stays a const member function.
  Call call{&const_cast<Options&>(options), &declare};
  check_declared_ranges_of(
      &call,
      [](void* context, SettingsScope scope) {
        Call& c = *static_cast<Call*>(context);
        (*c.declare)(*c.options, scope);
      },
      report, scope_name);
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
