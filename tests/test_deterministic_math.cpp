// sae's own sin, cos, atan2, log, log1p and exp (hal/support/deterministic_math.hpp) against an
// independent oracle: the C library's long double functions (80-bit extended on x86, 128-bit quad
// on aarch64; either has 11 or more bits beyond double, enough to measure the error in ULPs of
// the double result), on seeded random arguments over the ranges the engine uses and far beyond,
// plus the special values of C99 Annex F and exact identities.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "hal/support/deterministic_math.hpp"
#include "hal/support/random.hpp"

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// The bound hal/support/deterministic_math.hpp promises; measured worst cases are 0.77-0.86 ULP.
constexpr double kMaxUlp = 1.0;

std::uint64_t bits(double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

// |got - exact| in units of the last place of the exact value (2^-1074 in the subnormals).
double ulp_error(double got, long double exact) {
  if (std::isinf(exact)) return got == static_cast<double>(exact) ? 0.0 : kInf;
  int exponent = 0;
  std::frexp(exact, &exponent);
  const long double ulp = std::ldexp(1.0L, std::max(exponent - 53, -1074));
  return static_cast<double>(std::fabs(static_cast<long double>(got) - exact) / ulp);
}

struct Range {
  double lo, hi;
  bool log2_scale;  // the argument is +-2^u for u uniform in [lo, hi]
};

double draw(sae::Random& random, const Range& r) {
  const double u = random.uniform(r.lo, r.hi);
  if (!r.log2_scale) return u;
  const double magnitude = std::exp2(u);
  return random.bernoulli(0.5) ? -magnitude : magnitude;
}

template <class Ours, class Oracle>
double worst_ulp(Ours ours, Oracle oracle, const Range& range, int samples, std::uint64_t seed) {
  sae::Random random(seed);
  double worst = 0.0;
  for (int i = 0; i < samples; ++i) {
    const double x = draw(random, range);
    worst = std::max(worst, ulp_error(ours(x), oracle(static_cast<long double>(x))));
  }
  return worst;
}

constexpr int kSamples = 20000;

}  // namespace

TEST_CASE("sin and cos are within 1 ULP of the long double oracle, small to huge arguments") {
  const Range ranges[] = {{-0.8, 0.8, false},  {-7.0, 7.0, false},   {-100.0, 100.0, false},
                          {-2e6, 2e6, false},  {-40.0, 0.0, true},   {20.0, 30.0, true},
                          {30.0, 200.0, true}, {200.0, 1023.0, true}};
  for (const Range& range : ranges) {
    INFO("range [" << range.lo << ", " << range.hi << "]" << (range.log2_scale ? " of log2" : ""));
    CHECK(worst_ulp([](double x) { return sae::sin(x); }, [](long double x) { return std::sin(x); },
                    range, kSamples, 1) <= kMaxUlp);
    CHECK(worst_ulp([](double x) { return sae::cos(x); }, [](long double x) { return std::cos(x); },
                    range, kSamples, 2) <= kMaxUlp);
  }
}

TEST_CASE("cos_sin gives exactly sin and cos") {
  sae::Random random(3);
  for (int i = 0; i < kSamples; ++i) {
    const double x = draw(random, {-20.0, 20.0, false});
    const sae::CosSin cs = sae::cos_sin(x);
    REQUIRE(bits(cs.cos) == bits(sae::cos(x)));
    REQUIRE(bits(cs.sin) == bits(sae::sin(x)));
  }
}

TEST_CASE("atan2 is within 1 ULP of the long double oracle in all four quadrants") {
  const Range ranges[] = {
      {-10.0, 10.0, false}, {-1.0, 1.0, false}, {-30.0, 30.0, true}, {-1070.0, 1020.0, true}};
  for (const Range& range : ranges) {
    INFO("range [" << range.lo << ", " << range.hi << "]" << (range.log2_scale ? " of log2" : ""));
    sae::Random random(4);
    double worst = 0.0;
    for (int i = 0; i < kSamples; ++i) {
      const double y = draw(random, range), x = draw(random, range);
      worst = std::max(worst, ulp_error(sae::atan2(y, x), std::atan2(static_cast<long double>(y),
                                                                     static_cast<long double>(x))));
    }
    CHECK(worst <= kMaxUlp);
  }
}

TEST_CASE("log, log1p and exp are within 1 ULP of the long double oracle") {
  const Range positive[] = {{0.5, 2.0, false}, {0.0, 1e6, false}, {-1074.0, 1023.0, true}};
  for (const Range& range : positive) {
    INFO("range [" << range.lo << ", " << range.hi << "]" << (range.log2_scale ? " of log2" : ""));
    CHECK(worst_ulp([](double x) { return sae::log(std::fabs(x)); },
                    [](long double x) { return std::log(std::fabs(x)); }, range, kSamples,
                    5) <= kMaxUlp);
  }
  const Range above_minus_one[] = {{-1.0, 3.0, false}, {-60.0, -1e-4, true}, {-60.0, 1023.0, true}};
  for (const Range& range : above_minus_one) {
    INFO("range [" << range.lo << ", " << range.hi << "]" << (range.log2_scale ? " of log2" : ""));
    // log2-scaled draws are folded into (-1, inf).
    const auto fold = [](double x) { return x < 0.0 ? std::max(x, -1.0 + 0x1p-53) : x; };
    CHECK(worst_ulp([&](double x) { return sae::log1p(fold(x)); },
                    [&](long double x) {
                      return std::log1p(static_cast<long double>(fold(static_cast<double>(x))));
                    },
                    range, kSamples, 6) <= kMaxUlp);
  }
  const Range exponents[] = {{-2.0, 2.0, false}, {-745.0, 709.7, false}, {-60.0, 9.4, true}};
  for (const Range& range : exponents) {
    INFO("range [" << range.lo << ", " << range.hi << "]" << (range.log2_scale ? " of log2" : ""));
    CHECK(worst_ulp([](double x) { return sae::exp(x); }, [](long double x) { return std::exp(x); },
                    range, kSamples, 7) <= kMaxUlp);
  }
}

TEST_CASE("special values follow C99 Annex F") {
  CHECK(bits(sae::sin(0.0)) == bits(0.0));
  CHECK(bits(sae::sin(-0.0)) == bits(-0.0));
  CHECK(sae::cos(0.0) == 1.0);
  CHECK(sae::cos(-0.0) == 1.0);
  CHECK(std::isnan(sae::sin(kInf)));
  CHECK(std::isnan(sae::cos(-kInf)));
  CHECK(std::isnan(sae::sin(kNaN)));
  CHECK(std::isnan(sae::cos_sin(kNaN).cos));
  CHECK(std::isnan(sae::cos_sin(kInf).sin));

  const double pi = 0x1.921fb54442d18p+1, half_pi = 0x1.921fb54442d18p+0;
  CHECK(sae::atan2(0.0, -1.0) == pi);
  CHECK(sae::atan2(-0.0, -1.0) == -pi);
  CHECK(sae::atan2(0.0, -0.0) == pi);
  CHECK(bits(sae::atan2(0.0, 0.0)) == bits(0.0));
  CHECK(bits(sae::atan2(-0.0, 0.0)) == bits(-0.0));
  CHECK(bits(sae::atan2(-0.0, 2.0)) == bits(-0.0));
  CHECK(sae::atan2(1.0, 0.0) == half_pi);
  CHECK(sae::atan2(-1.0, -0.0) == -half_pi);
  CHECK(sae::atan2(kInf, 5.0) == half_pi);
  CHECK(sae::atan2(5.0, kInf) == 0.0);
  CHECK(sae::atan2(5.0, -kInf) == pi);
  CHECK(sae::atan2(kInf, kInf) == 0x1.921fb54442d18p-1);
  CHECK(sae::atan2(-kInf, -kInf) == -0x1.2d97c7f3321d2p+1);
  CHECK(sae::atan2(1.0, 1.0) == 0x1.921fb54442d18p-1);
  CHECK(sae::atan2(-1.0, -1.0) == -0x1.2d97c7f3321d2p+1);
  CHECK(std::isnan(sae::atan2(kNaN, 1.0)));
  CHECK(std::isnan(sae::atan2(1.0, kNaN)));

  CHECK(sae::log(1.0) == 0.0);
  CHECK(sae::log(2.0) == 0x1.62e42fefa39efp-1);  // ln 2 correctly rounded
  CHECK(sae::log(0.0) == -kInf);
  CHECK(sae::log(-0.0) == -kInf);
  CHECK(std::isnan(sae::log(-1.0)));
  CHECK(sae::log(kInf) == kInf);
  CHECK(std::isnan(sae::log(kNaN)));
  CHECK(bits(sae::log1p(-0.0)) == bits(-0.0));
  CHECK(sae::log1p(-1.0) == -kInf);
  CHECK(std::isnan(sae::log1p(-2.0)));
  CHECK(sae::log1p(kInf) == kInf);
  CHECK(sae::log1p(1e-300) == 1e-300);
  CHECK(sae::exp(0.0) == 1.0);
  CHECK(ulp_error(sae::exp(1.0), std::exp(1.0L)) <= kMaxUlp);
  CHECK(sae::exp(-kInf) == 0.0);
  CHECK(sae::exp(kInf) == kInf);
  CHECK(sae::exp(710.0) == kInf);
  CHECK(sae::exp(-746.0) == 0.0);
  CHECK(std::isnan(sae::exp(kNaN)));
}

TEST_CASE("symmetries hold bit for bit") {
  sae::Random random(8);
  for (int i = 0; i < kSamples; ++i) {
    const double x = draw(random, {-50.0, 50.0, false});
    const double y = draw(random, {-50.0, 50.0, false});
    REQUIRE(bits(sae::sin(-x)) == bits(-sae::sin(x)));
    REQUIRE(bits(sae::cos(-x)) == bits(sae::cos(x)));
    REQUIRE(bits(sae::atan2(-y, x)) == bits(-sae::atan2(y, x)));
    // The quadrant of atan2 follows the signs of y and x.
    const double a = sae::atan2(y, x);
    if (y > 0.0) REQUIRE(a > 0.0);
    if (y < 0.0) REQUIRE(a < 0.0);
    if (x > 0.0) REQUIRE(std::fabs(a) < 0x1.921fb54442d18p+0);
    if (x < 0.0) REQUIRE(std::fabs(a) > 0x1.921fb54442d18p+0);
  }
}

// The cross-platform guarantee: the bits of 6 x 50 000 results on seeded arguments hashed (FNV-1a).
// The constant was computed once with gcc 12 on x86-64; the same test must give it with clang, on
// aarch64 (ctest --preset cross-aarch64 under qemu-aarch64) and under any C library, since these
// functions use only IEEE 754 + - * / and integer operations. If it changes, the functions'
// bits changed: every golden log must be re-blessed (tests/golden/bless.sh) with that change.
TEST_CASE("the bits of many results hash to the blessed constant on every platform") {
  sae::Random random(9);
  std::uint64_t hash = 0xcbf29ce484222325ull;
  const auto mix = [&](double v) {
    const std::uint64_t b = bits(v);
    for (int i = 0; i < 8; ++i) {
      hash ^= (b >> (8 * i)) & 0xff;
      hash *= 0x100000001b3ull;
    }
  };
  for (int i = 0; i < 50000; ++i) {
    const double angle = random.uniform(-40.0, 40.0);
    const sae::CosSin cs = sae::cos_sin(angle);
    mix(cs.cos);
    mix(cs.sin);
    // Drawn one by one: the order of evaluation of function arguments is unspecified.
    const double y = random.uniform(-5.0, 5.0);
    const double x = random.uniform(-5.0, 5.0);
    mix(sae::atan2(y, x));
    const double positive = random.uniform(1e-6, 1e3);
    mix(sae::log(positive));
    mix(sae::log1p(random.uniform(-0.99, 10.0)));
    mix(sae::exp(random.uniform(-30.0, 30.0)));
  }
  CHECK(hash == 0x17ca85af4456f7c8ull);
}
