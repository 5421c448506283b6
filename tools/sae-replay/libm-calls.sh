#!/usr/bin/env bash
# Lists the C math library functions the engine side calls (undefined symbols of the engine, fsm,
# algos, hal and replay libraries) with the object files that call each. Usage:
#   tools/sae-replay/libm-calls.sh [BUILD_DIR]     (default build/release)
set -euo pipefail
build=${1:-build/release}
libs=$(ls "$build"/engine/libsae_engine.a "$build"/fsm/libsae_fsm.a "$build"/algos/*/libsae_algos_*.a \
  "$build"/hal/libsae_hal.a "$build"/platform/replay/libsae_platform_replay.a 2>/dev/null)
math='^(sin|cos|tan|sincos|asin|acos|atan|atan2|sinh|cosh|tanh|asinh|acosh|atanh|exp|exp2|expm1|log|log2|log10|log1p|pow|sqrt|cbrt|hypot|fmod|remainder|remquo|floor|ceil|round|lround|llround|trunc|nearbyint|rint|lrint|llrint|fabs|erf|erfc|tgamma|lgamma|frexp|ldexp|modf|copysign|fmin|fmax|fdim|fma|scalbn|ilogb|logb|nextafter)[fl]?$'
for lib in $libs; do nm -u -A "$lib" 2>/dev/null; done |
  awk '{n = split($1, p, ":"); print $NF, p[n - 1]}' | grep -E "^[a-z0-9_]+ " |
  awk -v re="$math" '$1 ~ re {calls[$1] = calls[$1] " " $2} END {for (f in calls) print f ":" calls[f]}' |
  sort
