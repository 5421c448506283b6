#include "hal/support/deterministic_math.hpp"

#include <cstdint>
#include <cstring>
#include <limits>

// Every constant below is a correctly rounded double (hex literal) produced by
// tests/deterministic_math_constants.py with mpmath; the polynomials are Taylor series, truncated
// where the first omitted term is below 2^-56 of the result on the reduced range, and evaluated by
// Horner's rule in a fixed order. Double-double steps use Knuth's two-sum and Dekker's product
// (Veltkamp's split), which are exact in IEEE 754 arithmetic without a fused multiply-add.
namespace sae {

namespace {

__extension__ typedef unsigned __int128 Uint128;

constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Adding and subtracting 1.5 * 2^52 rounds a double of magnitude below 2^51 to an integer.
constexpr double kRoundShifter = 0x1.8p52;

constexpr double kPiHi = 0x1.921fb54442d18p+1, kPiLo = 0x1.1a62633145c07p-53;
constexpr double kHalfPiHi = 0x1.921fb54442d18p+0, kHalfPiLo = 0x1.1a62633145c07p-54;
constexpr double kQuarterPi = 0x1.921fb54442d18p-1;
constexpr double kThreeQuarterPi = 0x1.2d97c7f3321d2p+1;
constexpr double kTwoOverPi = 0x1.45f306dc9c883p-1;
// pi/2 in four parts, the first three of 33 significant bits, so that n * part is exact for
// |n| < 2^20; the sum is pi/2 to within 7.4e-49.
constexpr double kHalfPi1 = 0x1.921fb54400000p+0, kHalfPi2 = 0x1.0b4611a600000p-34,
                 kHalfPi3 = 0x1.3198a2e000000p-69, kHalfPi4 = 0x1.b839a252049c1p-104;
// Below this the four-part reduction above is exact enough; above it Payne-Hanek.
constexpr double kCodyWaiteLimit = 0x1p20 * kHalfPiHi;

// The bits of 2/pi after the binary point, preceded by one word of zeros (the window of
// Payne-Hanek starts up to 32 bits before the point for the smallest arguments it takes).
constexpr std::uint64_t kTwoOverPiBits[20] = {
    0x0000000000000000ull, 0xa2f9836e4e441529ull, 0xfc2757d1f534ddc0ull, 0xdb6295993c439041ull,
    0xfe5163abdebbc561ull, 0xb7246e3a424dd2e0ull, 0x06492eea09d1921cull, 0xfe1deb1cb129a73eull,
    0xe88235f52ebb4484ull, 0xe99c7026b45f7e41ull, 0x3991d639835339f4ull, 0x9c845f8bbdf9283bull,
    0x1ff897ffde05980full, 0xef2f118b5a0a6d1full, 0x6d367ecf27cb09b7ull, 0x4f463f669e5fea2dull,
    0x7527bac7ebe5f17bull, 0x3d0739f78a5292eaull, 0x6bfb5fb11f8d5d08ull, 0x56033046fc7b6babull};

// (-1)^k / (2k+1)!, k = 1..9, and (-1)^k / (2k)!, k = 2..9 (|r| <= pi/4).
constexpr double kSinTaylor[9] = {
    -0x1.5555555555555p-3,  0x1.1111111111111p-7,   -0x1.a01a01a01a01ap-13,
    0x1.71de3a556c734p-19,  -0x1.ae64567f544e4p-26, 0x1.6124613a86d09p-33,
    -0x1.ae7f3e733b81fp-41, 0x1.952c77030ad4ap-49,  -0x1.2f49b46814157p-57};
constexpr double kCosTaylor[8] = {
    0x1.5555555555555p-5,  -0x1.6c16c16c16c17p-10, 0x1.a01a01a01a01ap-16, -0x1.27e4fb7789f5cp-22,
    0x1.1eed8eff8d898p-29, -0x1.93974a8c07c9dp-37, 0x1.ae7f3e733b81fp-45, -0x1.6827863b97d97p-53};
// (-1)^k / (2k+1), k = 1..8 (|u| <= 3/32).
constexpr double kAtanTaylor[8] = {
    -0x1.5555555555555p-2, 0x1.999999999999ap-3, -0x1.2492492492492p-3, 0x1.c71c71c71c71cp-4,
    -0x1.745d1745d1746p-4, 0x1.3b13b13b13b14p-4, -0x1.1111111111111p-4, 0x1.e1e1e1e1e1e1ep-5};
// atan(k/8), k = 1..8, as high and low parts.
constexpr double kAtanEighthsHi[8] = {
    0x1.fd5ba9aac2f6ep-4, 0x1.f5b75f92c80ddp-3, 0x1.6f61941e4def1p-2, 0x1.dac670561bb4fp-2,
    0x1.1e00babdefeb4p-1, 0x1.4978fa3269ee1p-1, 0x1.700a7c5784634p-1, 0x1.921fb54442d18p-1};
constexpr double kAtanEighthsLo[8] = {
    -0x1.cd37686760c17p-59, 0x1.8ab6e3cf7afbdp-57, -0x1.c63aae6f6e918p-56, 0x1.a2b7f222f65e2p-56,
    -0x1.928df287a668fp-58, 0x1.2419a87f2a458p-56, -0x1.8c34d25aadef6p-56, 0x1.1a62633145c07p-55};
// 2 / (2k+1), k = 1..10 (log(1+f) = 2 atanh(s), |s| <= 0.1716).
constexpr double kLogTaylor[10] = {0x1.5555555555555p-1, 0x1.999999999999ap-2, 0x1.2492492492492p-2,
                                   0x1.c71c71c71c71cp-3, 0x1.745d1745d1746p-3, 0x1.3b13b13b13b14p-3,
                                   0x1.1111111111111p-3, 0x1.e1e1e1e1e1e1ep-4, 0x1.af286bca1af28p-4,
                                   0x1.8618618618618p-4};
// 1 / k!, k = 2..13 (|r| <= ln(2)/2).
constexpr double kExpTaylor[12] = {
    0x1.0000000000000p-1,  0x1.5555555555555p-3,  0x1.5555555555555p-5,  0x1.1111111111111p-7,
    0x1.6c16c16c16c17p-10, 0x1.a01a01a01a01ap-13, 0x1.a01a01a01a01ap-16, 0x1.71de3a556c734p-19,
    0x1.27e4fb7789f5cp-22, 0x1.ae64567f544e4p-26, 0x1.1eed8eff8d898p-29, 0x1.6124613a86d09p-33};
// ln 2 with 42 significant bits in the high part, so that k * high is exact for |k| < 2^11.
constexpr double kLn2Hi = 0x1.62e42fefa3800p-1, kLn2Lo = 0x1.ef35793c76730p-45;
constexpr double kInverseLn2 = 0x1.71547652b82fep+0;
constexpr double kSqrt2 = 0x1.6a09e667f3bcdp+0;
constexpr double kExpOverflow = 0x1.62e42fefa39efp+9;    // ln(largest double)
constexpr double kExpUnderflow = -0x1.74910d52d3052p+9;  // ln(2^-1075)

std::uint64_t bits_of(double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}
double from_bits(std::uint64_t b) {
  double x;
  std::memcpy(&x, &b, sizeof x);
  return x;
}
double absolute(double x) { return from_bits(bits_of(x) & ~(1ull << 63)); }
bool sign_bit(double x) { return (bits_of(x) >> 63) != 0; }
bool is_nan(double x) { return x != x; }
// 2^k for k in [-1022, 1023].
double power_of_two(int k) { return from_bits(static_cast<std::uint64_t>(k + 1023) << 52); }

template <std::size_t N>
double horner(const double (&c)[N], double z) {
  double p = c[N - 1];
  for (std::size_t i = N - 1; i-- > 0;) p = c[i] + z * p;
  return p;
}

// s + e == a + b exactly.
void two_sum(double a, double b, double& s, double& e) {
  s = a + b;
  const double bb = s - a;
  e = (a - (s - bb)) + (b - bb);
}
// The same for |a| >= |b|.
void fast_two_sum(double a, double b, double& s, double& e) {
  s = a + b;
  e = b - (s - a);
}
// p + e == a * b exactly (no overflow: |a|, |b| < 2^995; no underflow: |e| normal).
void two_product(double a, double b, double& p, double& e) {
  p = a * b;
  const double split_a = 134217729.0 * a, split_b = 134217729.0 * b;
  const double a_hi = split_a - (split_a - a), a_lo = a - a_hi;
  const double b_hi = split_b - (split_b - b), b_lo = b - b_hi;
  e = (((a_hi * b_hi - p) + a_hi * b_lo) + a_lo * b_hi) + a_lo * b_lo;
}

// x = n * pi/2 + (hi + lo), |hi + lo| <= about pi/4, quadrant = n mod 4.
struct Reduced {
  unsigned quadrant;
  double hi, lo;
};

Reduced reduce_cody_waite(double x) {
  const double n = (x * kTwoOverPi + kRoundShifter) - kRoundShifter;
  double hi, lo, e;
  two_sum(x, -(n * kHalfPi1), hi, lo);
  two_sum(hi, -(n * kHalfPi2), hi, e);
  lo += e;
  two_sum(hi, -(n * kHalfPi3), hi, e);
  lo += e;
  lo -= n * kHalfPi4;
  Reduced r;
  fast_two_sum(hi, lo, r.hi, r.lo);
  r.quadrant = static_cast<unsigned>(static_cast<std::int64_t>(n)) & 3u;
  return r;
}

// Payne-Hanek: |x| * 2/pi mod 4 from the 192 bits of 2/pi that matter for |x|'s exponent, in
// integer arithmetic.
Reduced reduce_payne_hanek(double x) {
  const std::uint64_t b = bits_of(x);
  const int exponent = static_cast<int>((b >> 52) & 0x7ff) - 1075;  // |x| = mantissa * 2^exponent
  const std::uint64_t mantissa = (b & ((1ull << 52) - 1)) | (1ull << 52);
  // Bits of 2/pi before index exponent - 1 contribute multiples of 4.
  const int first_bit = exponent + 62;
  const int word = first_bit / 64, shift = first_bit % 64;
  std::uint64_t w[3];
  for (int i = 0; i < 3; ++i)
    w[i] = shift == 0 ? kTwoOverPiBits[word + i]
                      : (kTwoOverPiBits[word + i] << shift) |
                            (kTwoOverPiBits[word + i + 1] >> (64 - shift));
  // mantissa * (w[0] w[1] w[2]) mod 2^192; |x| * 2/pi mod 4 is that times 2^-190.
  const Uint128 p0 = static_cast<Uint128>(mantissa) * w[2];
  const Uint128 p1 = static_cast<Uint128>(mantissa) * w[1] + static_cast<std::uint64_t>(p0 >> 64);
  const Uint128 p2 = static_cast<Uint128>(mantissa) * w[0] + static_cast<std::uint64_t>(p1 >> 64);
  const auto q0 = static_cast<std::uint64_t>(p0), q1 = static_cast<std::uint64_t>(p1),
             q2 = static_cast<std::uint64_t>(p2);
  unsigned quadrant = static_cast<unsigned>(q2 >> 62);
  Uint128 fraction =
      (static_cast<Uint128>((q2 << 2) | (q1 >> 62)) << 64) | ((q1 << 2) | (q0 >> 62));
  bool negative = false;
  if ((fraction >> 127) != 0) {  // fraction >= 1/2: the nearest multiple is the next one
    quadrant += 1;
    fraction = -fraction;
    negative = true;
  }
  Reduced r{quadrant & 3u, 0.0, 0.0};
  if (fraction != 0) {
    const auto top_word = static_cast<std::uint64_t>(fraction >> 64);
    const int leading = top_word != 0 ? __builtin_clzll(top_word)
                                      : 64 + __builtin_clzll(static_cast<std::uint64_t>(fraction));
    fraction <<= leading;
    const auto top = static_cast<std::uint64_t>(fraction >> 64);
    const auto bottom = static_cast<std::uint64_t>(fraction);
    // fraction * 2^-128 = a * 2^(-53 - leading) + c * 2^(-117 - leading) (+ below 2^-180).
    const double a = static_cast<double>(top >> 11) * power_of_two(-53 - leading);
    const double c =
        static_cast<double>(((top & 0x7ff) << 53) | (bottom >> 11)) * power_of_two(-117 - leading);
    double hi, lo;
    two_product(a, kHalfPiHi, hi, lo);
    lo += a * kHalfPiLo + c * kHalfPiHi;
    fast_two_sum(hi, lo, r.hi, r.lo);
  }
  if (negative) {
    r.hi = -r.hi;
    r.lo = -r.lo;
  }
  if (sign_bit(x)) {
    r.hi = -r.hi;
    r.lo = -r.lo;
    r.quadrant = (4u - r.quadrant) & 3u;
  }
  return r;
}

Reduced reduce(double x) {
  return absolute(x) < kCodyWaiteLimit ? reduce_cody_waite(x) : reduce_payne_hanek(x);
}

// sin(r + tail) and cos(r + tail) for |r| <= pi/4 (a little more after rounding), |tail| <= ulp(r).
double sin_kernel(double r, double tail) {
  const double z = r * r;
  return r + (r * z * horner(kSinTaylor, z) + tail * (1.0 - 0.5 * z));
}
double cos_kernel(double r, double tail) {
  const double z = r * r;
  const double half_z = 0.5 * z;
  const double w = 1.0 - half_z;
  // (1 - w) - half_z recovers the rounding of 1 - z/2 exactly.
  return w + (((1.0 - w) - half_z) + (z * z * horner(kCosTaylor, z) - r * tail));
}

// atan(t + tail) for t in [0, 1], as hi + lo.
void atan_unit(double t, double tail, double& hi, double& lo) {
  // Around c = k/8, atan(t) = atan(c) + atan(u), u = (t - c) / (1 + t c), |u| <= 1/16; for
  // t < 3/32 the series directly (that keeps u's rounding small against the result).
  const int k = t < 0.09375 ? 0 : static_cast<int>(t * 8.0 + 0.5);
  double u = t;
  if (k > 0) {
    const double c = static_cast<double>(k) * 0.125;
    u = (t - c) / (1.0 + t * c);
  }
  const double z = u * u;
  const double small = u * z * horner(kAtanTaylor, z) + tail / (1.0 + t * t);
  if (k == 0) {
    fast_two_sum(u, small, hi, lo);
    return;
  }
  double s, e;
  two_sum(kAtanEighthsHi[k - 1], u, s, e);
  fast_two_sum(s, e + (kAtanEighthsLo[k - 1] + small), hi, lo);
}

// (c_hi + c_lo) - (hi + lo), in place.
void subtract_from(double c_hi, double c_lo, double& hi, double& lo) {
  double s, e;
  two_sum(c_hi, -hi, s, e);
  fast_two_sum(s, e + (c_lo - lo), hi, lo);
}

// log(x) + tail for finite x > 0, |tail| small against the result's ulp or a term of it.
double log_positive(double x, double tail) {
  std::uint64_t b = bits_of(x);
  int k = 0;
  if (b < (1ull << 52)) {  // subnormal
    b = bits_of(x * 0x1p54);
    k = -54;
  }
  k += static_cast<int>(b >> 52) - 1023;
  std::uint64_t m_bits = (b & ((1ull << 52) - 1)) | (1023ull << 52);  // m in [1, 2)
  if (from_bits(m_bits) > kSqrt2) {
    m_bits -= 1ull << 52;  // m / 2 in [0.707, 1)
    k += 1;
  }
  const double f = from_bits(m_bits) - 1.0;  // exact, in [-0.293, 0.415]
  // log(1+f) = 2 atanh(s) = 2s + s R(s^2), s = f / (2+f), and 2s = f - (f^2/2 - s f^2/2).
  const double s = f / (2.0 + f);
  const double z = s * s;
  const double r = z * horner(kLogTaylor, z);
  const double half_f_squared = 0.5 * f * f;
  const double dk = static_cast<double>(k);
  return dk * kLn2Hi + (f - (half_f_squared - (s * (half_f_squared + r) + (dk * kLn2Lo + tail))));
}

// sin(r + quadrant * pi / 2), r = r.hi + r.lo within [-pi / 4, pi / 4].
double sin_in_quadrant(const Reduced& r, unsigned quadrant) {
  switch (quadrant % 4) {
    case 0:
      return sin_kernel(r.hi, r.lo);
    case 1:
      return cos_kernel(r.hi, r.lo);
    case 2:
      return -sin_kernel(r.hi, r.lo);
    default:
      return -cos_kernel(r.hi, r.lo);
  }
}

}  // namespace

CosSin cos_sin(double angle_rad) {
  const double a = absolute(angle_rad);
  if (!(a < kInfinity)) return {kNaN, kNaN};
  if (a < 0x1p-27) return {1.0, angle_rad};
  if (a <= kQuarterPi) return {cos_kernel(angle_rad, 0.0), sin_kernel(angle_rad, 0.0)};
  const Reduced r = reduce(angle_rad);
  const double s = sin_kernel(r.hi, r.lo), c = cos_kernel(r.hi, r.lo);
  switch (r.quadrant) {
    case 0:
      return {c, s};
    case 1:
      return {-s, c};
    case 2:
      return {-c, -s};
    default:
      return {s, -c};
  }
}

double sin(double angle_rad) {
  const double a = absolute(angle_rad);
  if (!(a < kInfinity)) return kNaN;
  if (a < 0x1p-27) return angle_rad;
  if (a <= kQuarterPi) return sin_kernel(angle_rad, 0.0);
  const Reduced r = reduce(angle_rad);
  return sin_in_quadrant(r, r.quadrant);
}

double cos(double angle_rad) {
  const double a = absolute(angle_rad);
  if (!(a < kInfinity)) return kNaN;
  if (a < 0x1p-27) return 1.0;
  if (a <= kQuarterPi) return cos_kernel(angle_rad, 0.0);
  // cos(x) = sin(x + pi / 2): one quadrant on.
  const Reduced r = reduce(angle_rad);
  return sin_in_quadrant(r, r.quadrant + 1);
}

double atan2(double y, double x) {
  if (is_nan(x) || is_nan(y)) return x + y;
  const bool y_negative = sign_bit(y), x_negative = sign_bit(x);
  double ay = absolute(y), ax = absolute(x);
  double angle;  // in [0, pi], the sign of y applied at the end
  if (ay == 0.0) {
    angle = x_negative ? kPiHi : 0.0;
  } else if (ax == kInfinity) {
    if (ay == kInfinity)
      angle = x_negative ? kThreeQuarterPi : kQuarterPi;
    else
      angle = x_negative ? kPiHi : 0.0;
  } else if (ax == 0.0 || ay == kInfinity) {
    angle = kHalfPiHi;
  } else {
    const bool swapped = ay > ax;
    double numerator = swapped ? ax : ay, denominator = swapped ? ay : ax;
    // atan2 is scale-free; keep the exact-remainder step below away from overflow and underflow.
    if (denominator >= 0x1p900) {
      numerator *= 0x1p-600;
      denominator *= 0x1p-600;
    } else if (numerator <= 0x1p-900) {
      numerator *= 0x1p600;
      denominator *= 0x1p600;
    }
    const double t = numerator / denominator;  // in [0, 1]
    double tail = 0.0;                         // t + tail = numerator / denominator to 2^-106
    if (numerator > 0x1p-900 && denominator < 0x1p900) {
      double p, e;
      two_product(t, denominator, p, e);
      tail = ((numerator - p) - e) / denominator;
    }
    double hi, lo;
    atan_unit(t, tail, hi, lo);
    if (swapped) subtract_from(kHalfPiHi, kHalfPiLo, hi, lo);
    if (x_negative) subtract_from(kPiHi, kPiLo, hi, lo);
    angle = hi + lo;
  }
  return y_negative ? -angle : angle;
}

double log(double x) {
  if (is_nan(x)) return x;
  if (x < 0.0) return kNaN;
  if (x == 0.0) return -kInfinity;
  if (x == kInfinity) return x;
  return log_positive(x, 0.0);
}

double log1p(double x) {
  if (is_nan(x)) return x;
  if (x < -1.0) return kNaN;
  if (x == -1.0) return -kInfinity;
  if (x == kInfinity) return x;
  if (absolute(x) < 0x1p-54) return x;  // also keeps the sign of -0
  const double u = 1.0 + x;
  // (1 + x) - u exactly (Sterbenz in each branch), carried as log's tail c / u.
  const double c = x >= 1.0 ? 1.0 - (u - x) : x - (u - 1.0);
  return log_positive(u, c / u);
}

double exp(double x) {
  if (is_nan(x)) return x;
  if (x > kExpOverflow) return kInfinity;
  if (x < kExpUnderflow) return 0.0;
  if (absolute(x) < 0x1p-54) return 1.0 + x;
  const double n = (x * kInverseLn2 + kRoundShifter) - kRoundShifter;
  const double hi = x - n * kLn2Hi;  // exact: n * kLn2Hi is, and the two are close
  const double lo = n * kLn2Lo;
  const double r = hi - lo;
  const double c = (hi - r) - lo;  // r + c = hi - lo to 2^-106
  const double y = 1.0 + (r + (r * r * horner(kExpTaylor, r) + c));
  const int k = static_cast<int>(n);
  if (k >= -1021 && k <= 1023) return y * power_of_two(k);
  if (k > 1023) return y * power_of_two(k - 1) * 2.0;
  return y * power_of_two(k + 1000) * 0x1p-1000;  // one rounding into the subnormals
}

}  // namespace sae
