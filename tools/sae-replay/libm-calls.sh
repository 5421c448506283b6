#!/usr/bin/env bash
# Lists the C math library functions the engine side calls (undefined symbols of the engine, fsm,
# algos, hal, replay and QCS605 backend libraries) with the object files that call each. Usage:
#   tools/sae-replay/libm-calls.sh [BUILD_DIR]     (default build/release)
#   tools/sae-replay/libm-calls.sh --check [BUILD_DIR]
# --check exits 1 naming every function that is not exact by its definition (engine/libm.md): the
# engine side must call sae's own (hal/support/deterministic_math.hpp) for those.
set -euo pipefail
check=
if [[ "${1:-}" == "--check" ]]; then
  check=1
  shift
fi
build=${1:-build/release}
libs=$(ls "$build"/engine/libsae_engine.a "$build"/fsm/libsae_fsm.a "$build"/algos/*/libsae_algos_*.a \
  "$build"/hal/libsae_hal.a "$build"/platform/replay/libsae_platform_replay.a \
  "$build"/platform/qcs605/libsae_platform_qcs605.a 2>/dev/null || true)
if [[ -z "$libs" ]]; then
  echo "libm-calls.sh: no engine-side libraries under $build (build them first)" >&2
  exit 2
fi
math='^(sin|cos|tan|sincos|asin|acos|atan|atan2|sinh|cosh|tanh|asinh|acosh|atanh|exp|exp2|expm1|log|log2|log10|log1p|pow|sqrt|cbrt|hypot|fmod|remainder|remquo|floor|ceil|round|lround|llround|trunc|nearbyint|rint|lrint|llrint|fabs|erf|erfc|tgamma|lgamma|frexp|ldexp|modf|copysign|fmin|fmax|fdim|fma|scalbn|ilogb|logb|nextafter)[fl]?$'
for lib in $libs; do nm -u -A "$lib" 2>/dev/null; done |
  awk '{n = split($1, p, ":"); print $NF, p[n - 1]}' | grep -E "^[a-z0-9_]+ " |
  awk -v re="$math" '$1 ~ re {calls[$1] = calls[$1] " " $2} END {for (f in calls) print f ":" calls[f]}' |
  sort > "${TMPDIR:-/tmp}/libm-calls.$$"
trap 'rm -f "${TMPDIR:-/tmp}/libm-calls.$$"' EXIT
cat "${TMPDIR:-/tmp}/libm-calls.$$"
if [[ -n "$check" ]]; then
  # IEEE 754 defines these exactly (correctly rounded or exact), so every C library agrees.
  exact='^(sqrt|fmod|remainder|remquo|floor|ceil|round|lround|llround|trunc|nearbyint|rint|lrint|llrint|fabs|frexp|ldexp|modf|copysign|fmin|fmax|fdim|scalbn|ilogb|logb|nextafter)[fl]?$'
  bad=$(cut -d: -f1 "${TMPDIR:-/tmp}/libm-calls.$$" | grep -Ev "$exact" || true)
  if [[ -n "$bad" ]]; then
    echo "libm-calls.sh: the engine side calls C library functions that are not exact:" $bad >&2
    echo "  use sae::sin, sae::cos, sae::cos_sin, sae::atan2, sae::log, sae::log1p, sae::exp" \
      "(hal/support/deterministic_math.hpp); engine/libm.md says why" >&2
    exit 1
  fi
  echo "libm-calls.sh: only exact functions"
fi
