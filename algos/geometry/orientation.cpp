#include "algos/geometry/orientation.hpp"

#include <cmath>
#include <cstddef>

namespace sae::algos {

namespace {

constexpr double kEpsilon = 0x1.0p-53;     // half an ulp of 1: the unit roundoff
constexpr double kSplitter = 134217729.0;  // 2^27 + 1, Dekker's splitter for doubles
// Shewchuk's ccwerrboundA: a computed orientation larger than this times the sum of magnitudes
// of its two products has the right sign.
constexpr double kOrientationErrorBound = (3.0 + 16.0 * kEpsilon) * kEpsilon;
// Bound on |computed - exact| of one orientation relative to its product magnitudes, with a
// factor 2 of slack over the ~4 eps of three roundings per product and one per difference.
constexpr double kDistanceCompareBound = 8.0 * kEpsilon;

// Error-free transformations; correct only without fused multiply-add (the build pins
// -ffp-contract=off) and without overflow/underflow.
void two_sum(double a, double b, double& sum, double& error) {
  sum = a + b;
  const double b_virtual = sum - a;
  const double a_virtual = sum - b_virtual;
  const double b_roundoff = b - b_virtual;
  const double a_roundoff = a - a_virtual;
  error = a_roundoff + b_roundoff;
}

void split(double a, double& high, double& low) {
  const double c = kSplitter * a;
  const double a_big = c - a;
  high = c - a_big;
  low = a - high;
}

void two_product(double a, double b, double& product, double& error) {
  product = a * b;
  double a_high, a_low, b_high, b_low;
  split(a, a_high, a_low);
  split(b, b_high, b_low);
  const double error1 = product - (a_high * b_high);
  const double error2 = error1 - (a_low * b_high);
  const double error3 = error2 - (a_high * b_low);
  error = (a_low * b_low) - error3;
}

// A nonoverlapping expansion in increasing magnitude (Shewchuk's grow-expansion with zero
// elimination); its sign is the sign of its largest component.
template <std::size_t Capacity>
class Expansion {
 public:
  void add(double value) {
    double q = value;
    std::size_t kept = 0;
    for (std::size_t i = 0; i < size_; ++i) {
      double h;
      two_sum(q, components_[i], q, h);
      if (h != 0.0) components_[kept++] = h;
    }
    if (q != 0.0 || kept == 0) components_[kept++] = q;
    size_ = kept;
  }
  void add_product(double a, double b) {
    double product, error;
    two_product(a, b, product, error);
    add(error);
    add(product);
  }
  int sign() const {
    const double top = components_[size_ - 1];
    return (top > 0.0) - (top < 0.0);
  }

 private:
  // Each add grows the expansion by at most one component.
  double components_[Capacity] = {};
  std::size_t size_ = 0;
};

int exact_orientation_sign(const Point2& a, const Point2& b, const Point2& c) {
  // (b - a) x (c - a) expanded into products of raw coordinates, so nothing is rounded first.
  Expansion<13> sum;
  sum.add_product(a.x, b.y);
  sum.add_product(-a.x, c.y);
  sum.add_product(-a.y, b.x);
  sum.add_product(a.y, c.x);
  sum.add_product(b.x, c.y);
  sum.add_product(-b.y, c.x);
  return sum.sign();
}

int exact_compare_left_distance(const Point2& a, const Point2& b, const Point2& x1,
                                const Point2& x2) {
  // orientation(a, b, x1) - orientation(a, b, x2); the a x b terms cancel.
  Expansion<17> sum;
  sum.add_product(-a.x, x1.y);
  sum.add_product(a.x, x2.y);
  sum.add_product(a.y, x1.x);
  sum.add_product(-a.y, x2.x);
  sum.add_product(b.x, x1.y);
  sum.add_product(-b.x, x2.y);
  sum.add_product(-b.y, x1.x);
  sum.add_product(b.y, x2.x);
  return sum.sign();
}

}  // namespace

bool in_exact_range(double value) {
  if (!std::isfinite(value)) return false;
  const double magnitude = std::fabs(value);
  return magnitude == 0.0 || (magnitude >= kMinExactMagnitude && magnitude <= kMaxExactMagnitude);
}

int orientation_sign(const Point2& a, const Point2& b, const Point2& c) {
  // Shewchuk's orient2d filter with c as the origin: same determinant as (b - a) x (c - a).
  const double left = (a.x - c.x) * (b.y - c.y);
  const double right = (a.y - c.y) * (b.x - c.x);
  const double determinant = left - right;
  double magnitude_sum;
  if (left > 0.0) {
    if (right <= 0.0) return determinant > 0.0 ? 1 : (determinant < 0.0 ? -1 : 0);
    magnitude_sum = left + right;
  } else if (left < 0.0) {
    if (right >= 0.0) return determinant > 0.0 ? 1 : (determinant < 0.0 ? -1 : 0);
    magnitude_sum = -left - right;
  } else {
    return determinant > 0.0 ? 1 : (determinant < 0.0 ? -1 : 0);
  }
  const double bound = kOrientationErrorBound * magnitude_sum;
  if (determinant >= bound) return 1;
  if (-determinant >= bound) return -1;
  return exact_orientation_sign(a, b, c);
}

int compare_left_distance(const Point2& a, const Point2& b, const Point2& x1, const Point2& x2) {
  const double dx = b.x - a.x, dy = b.y - a.y;
  const double left1 = dx * (x1.y - a.y), right1 = dy * (x1.x - a.x);
  const double left2 = dx * (x2.y - a.y), right2 = dy * (x2.x - a.x);
  const double distance1 = left1 - right1, distance2 = left2 - right2;
  const double margin = kDistanceCompareBound * (std::fabs(left1) + std::fabs(right1) +
                                                 std::fabs(left2) + std::fabs(right2));
  const double difference = distance1 - distance2;
  if (difference > margin) return 1;
  if (-difference > margin) return -1;
  return exact_compare_left_distance(a, b, x1, x2);
}

}  // namespace sae::algos
