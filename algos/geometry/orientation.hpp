#pragma once
// Exact orientation predicates on double coordinates (Shewchuk, "Adaptive precision
// floating-point arithmetic and fast robust geometric predicates", 1997): a floating-point filter
// answers almost every call; the rest are decided exactly with error-free products and expansion
// sums. Exact as long as no product overflows or underflows, which holds for coordinates that are
// 0 or have magnitude in [kMinExactMagnitude, kMaxExactMagnitude].
//
// Why exact: hull and visibility code that decides "left of / on / right of" with rounded cross
// products can disagree with itself on near-collinear input (keyframes along a corridor) and
// produce non-convex or non-enclosing output.
#include "hal/support/pose2.hpp"

namespace sae::algos {

constexpr double kMinExactMagnitude = 1e-100;
constexpr double kMaxExactMagnitude = 1e100;

// True when `value` is finite and either 0 or within the exact range above.
bool in_exact_range(double value);

// Sign of (b - a) x (c - a): +1 when a, b, c turn counter-clockwise (c left of a->b), -1 when
// clockwise, 0 when collinear. Exact for coordinates in the exact range.
int orientation_sign(const Point2& a, const Point2& b, const Point2& c);

// Sign of orientation(a, b, x1) - orientation(a, b, x2): which of x1, x2 lies farther to the left
// of a->b (negative: x2 farther left). Exact for coordinates in the exact range.
int compare_left_distance(const Point2& a, const Point2& b, const Point2& x1, const Point2& x2);

}  // namespace sae::algos
