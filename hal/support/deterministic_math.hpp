#pragma once
// The transcendental functions the engine side needs, computed from IEEE 754 + - * / only (each
// correctly rounded on every conforming target, and -ffp-contract=off keeps the compiler from
// fusing them), in a fixed evaluation order, with no table that depends on the C library. The C
// library's sin, cos, atan2, log, log1p and exp are not bit-reproducible: glibc picks FMA or
// baseline variants by CPU at load time, and another C library (Yocto's, musl) may round
// otherwise, which would make a replay of a device log diverge on a desk (engine/libm.md).
//
// Accuracy (tests/test_deterministic_math.cpp checks it against a long double oracle): at most
// 1 ULP for sin, cos, atan2, log, log1p and exp on every finite argument, with sin and cos
// reduced exactly for any magnitude (Cody-Waite with pi/2 in four parts below 2^20 * pi/2,
// Payne-Hanek with 1216 bits of 2/pi above). Special values follow C99 Annex F: NaN in gives
// NaN, sin(+-0) = +-0, sin(+-inf) = NaN, atan2 of zeros and infinities by quadrant, log(0) = -inf,
// log(x < 0) = NaN, log1p(-1) = -inf, exp(-inf) = 0.
namespace sae {

struct CosSin {
  double cos = 1.0;
  double sin = 0.0;
};

// Both at once: one range reduction (the engine nearly always wants both, for a rotation).
CosSin cos_sin(double angle_rad);
double sin(double angle_rad);
double cos(double angle_rad);
// The angle of (x, y) in [-pi, pi], as C's atan2(y, x).
double atan2(double y, double x);
double log(double x);
// log(1 + x), accurate for small x.
double log1p(double x);
double exp(double x);

}  // namespace sae
