#include "algos/perception/loop_closure.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "hal/support/declared_ranges.hpp"
#include "hal/support/deterministic_math.hpp"
#include "hal/support/enum_name.hpp"
#include "hal/support/random.hpp"

namespace sae::algos {

namespace {

bool usable(const CameraPoint& p, double max_range_m) {
  return p.valid && std::isfinite(p.x_m) && std::isfinite(p.y_m) && p.x_m > 0.0f &&
         p.x_m <= max_range_m;
}

}  // namespace

const char* to_string(LoopClosureOutcome outcome) {
  return enum_name(
      outcome,
      {"accepted", "too_few_points", "too_few_matches", "too_few_inliers", "not_configured"},
      "unknown");
}

Status LoopClosureOptions::validate() const {
  ValidationReport report("LoopClosure");
  constexpr auto whole = ValidationReport::Numbers::whole;  // counts
  report.require_range("ratio_test", ratio_test, 0.1, 1.0, "");
  report.require_range("max_hamming_distance", max_hamming_distance, 0, 256, "bits", whole);
  report.require_range("ransac_iterations", ransac_iterations, 1, 100000, "", whole);
  report.require_positive("inlier_threshold_m", inlier_threshold_m, "m");
  report.require_range("min_inliers", min_inliers, 3, 10000, "", whole);
  report.require_positive("max_point_range_m", max_point_range_m, "m");
  report.require_range("min_pair_separation_m", min_pair_separation_m, 0.0, 100.0, "m");
  report.require_positive("min_sigma_xy_m", min_sigma_xy_m, "m");
  report.require_positive("sigma_disparity_px", sigma_disparity_px, "px");
  report.require_positive("sigma_bearing_rad", sigma_bearing_rad, "rad");
  report.require_positive("min_point_sigma_m", min_point_sigma_m, "m");
  report.require_positive("inlier_chi2", inlier_chi2, "");
  report.require_range("refinement_iterations", refinement_iterations, 0, 100, "", whole);
  report.require_positive("min_sigma_yaw_rad", min_sigma_yaw_rad, "rad");
  return report.status();
}

std::size_t LoopClosureVerifier::bytes_required(const LoopClosureOptions&,
                                                std::size_t max_features) {
  return FixedVector<FeatureMatch>::bytes_for(max_features) +
         FixedVector<MatchGeometry>::bytes_for(max_features) +
         2 * FixedVector<std::int32_t>::bytes_for(max_features) +
         2 * FixedVector<std::uint8_t>::bytes_for(max_features);
}

Status LoopClosureVerifier::configure(const LoopClosureOptions& options, std::size_t max_features) {
  configured_ = false;
  if (Status s = options.validate(); !s) return s;
  if (max_features < 1 || max_features > 65535)
    return Status::error("LoopClosureVerifier: max_features must be in [1, 65535]");
  options_ = options;
  matches_.reserve_capacity(max_features);
  best_a_of_b_.reserve_capacity(max_features);
  best_distance_of_b_.reserve_capacity(max_features);
  inlier_.reserve_capacity(max_features);
  usable_b_.reserve_capacity(max_features);
  geometry_.reserve_capacity(max_features);
  configured_ = true;
  return Status::ok();
}

std::size_t LoopClosureVerifier::match(const KeyframeFeatures& a, const KeyframeFeatures& b) {
  matches_.clear();
  if (!configured_) return 0;
  const std::size_t na = std::min(a.size(), matches_.capacity());
  const std::size_t nb = std::min(b.size(), best_a_of_b_.capacity());
  const double range = options_.max_point_range_m;
  best_a_of_b_.resize(nb, -1);
  best_distance_of_b_.resize(nb, std::numeric_limits<std::int32_t>::max());
  usable_b_.resize(nb, 0);
  for (std::size_t j = 0; j < nb; ++j) {
    best_a_of_b_[j] = -1;
    best_distance_of_b_[j] = std::numeric_limits<std::int32_t>::max();
  }
  // One pass over all pairs gives each a its best and second-best b, and each b its best a.
  struct Best {
    int first = std::numeric_limits<int>::max(), second = std::numeric_limits<int>::max();
    std::int32_t index = -1;
  };
  // b's usable points once, not once per pair.
  for (std::size_t j = 0; j < nb; ++j) usable_b_[j] = usable(b.point(j), range) ? 1 : 0;
  for (std::size_t i = 0; i < na; ++i) {
    if (!usable(a.point(i), range)) continue;
    Best best;
    for (std::size_t j = 0; j < nb; ++j) {
      if (!usable_b_[j]) continue;
      const int d = hamming_distance(a.descriptor(i), b.descriptor(j));
      if (d < best.first) {
        best.second = best.first;
        best.first = d;
        best.index = static_cast<std::int32_t>(j);
      } else if (d < best.second) {
        best.second = d;
      }
      if (d < best_distance_of_b_[j]) {
        best_distance_of_b_[j] = d;
        best_a_of_b_[j] = static_cast<std::int32_t>(i);
      }
    }
    if (best.index < 0 || best.first > options_.max_hamming_distance) continue;
    if (best.second != std::numeric_limits<int>::max() &&
        !(best.first < options_.ratio_test * best.second))
      continue;
    FeatureMatch m;
    m.a = static_cast<std::uint16_t>(i);
    m.b = static_cast<std::uint16_t>(best.index);
    m.distance = static_cast<std::uint16_t>(best.first);
    matches_.push_back(m);
  }
  if (options_.mutual_check) {
    std::size_t kept = 0;
    for (std::size_t k = 0; k < matches_.size(); ++k)
      if (best_a_of_b_[matches_[k].b] == static_cast<std::int32_t>(matches_[k].a))
        matches_[kept++] = matches_[k];
    matches_.resize(kept);
  }
  return matches_.size();
}

LoopClosureResult LoopClosureVerifier::verify(const KeyframeFeatures& a,
                                              const KeyframeFeatures& b) {
  if (!begin(a, b)) return staged_;
  ransac(static_cast<std::size_t>(options_.ransac_iterations));
  return finish();
}

bool LoopClosureVerifier::begin(const KeyframeFeatures& a, const KeyframeFeatures& b) {
  staged_ = LoopClosureResult{};
  staged_n_ = 0;
  iteration_ = options_.ransac_iterations;
  if (!configured_) return false;
  const std::size_t min_inliers = static_cast<std::size_t>(options_.min_inliers);
  std::size_t points_a = 0, points_b = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    points_a += usable(a.point(i), options_.max_point_range_m);
  for (std::size_t j = 0; j < b.size(); ++j)
    points_b += usable(b.point(j), options_.max_point_range_m);
  if (points_a < min_inliers || points_b < min_inliers) {
    staged_.outcome = LoopClosureOutcome::too_few_points;
    return false;
  }
  const std::size_t n = match(a, b);
  staged_.matches = n;
  if (n < min_inliers) {
    staged_.outcome = LoopClosureOutcome::too_few_matches;
    return false;
  }
  // Ground-plane points and their stereo covariances.
  const auto point_covariance = [&](const CameraPoint& p, double& xx, double& xy, double& yy) {
    const double z = p.x_m, y = p.y_m, d = std::max(1e-3, double(p.disparity_px));
    const double sd = options_.sigma_disparity_px, sb = options_.sigma_bearing_rad;
    const double jx = z / d, jy = y / d;  // d(x, y)/d(disparity), up to sign
    const double lateral = z * (1.0 + (y / z) * (y / z));
    const double floor2 = options_.min_point_sigma_m * options_.min_point_sigma_m;
    xx = sd * sd * jx * jx + floor2;
    xy = sd * sd * jx * jy;
    yy = sd * sd * jy * jy + sb * sb * lateral * lateral + floor2;
  };
  geometry_.clear();
  for (std::size_t k = 0; k < n; ++k) {
    const CameraPoint& p = a.point(matches_[k].a);
    const CameraPoint& q = b.point(matches_[k].b);
    MatchGeometry g;
    g.ax = p.x_m;
    g.ay = p.y_m;
    g.bx = q.x_m;
    g.by = q.y_m;
    point_covariance(p, g.a_xx, g.a_xy, g.a_yy);
    point_covariance(q, g.b_xx, g.b_xy, g.b_yy);
    geometry_.push_back(g);
  }
  inlier_.resize(n, 0);
  staged_n_ = n;
  random_.reseed(options_.seed);
  best_ = Rigid2{};
  best_count_ = 0;
  iteration_ = 0;
  return true;
}

// Squared Mahalanobis residual of match k under t (b's covariance rotated into a's frame).
double LoopClosureVerifier::mahalanobis(const Rigid2& t, std::size_t k, double& rx, double& ry,
                                        double& wxx, double& wxy, double& wyy) const {
  const MatchGeometry& g = geometry_[k];
  double tx, ty;
  t.apply(g.bx, g.by, tx, ty);
  rx = tx - g.ax;
  ry = ty - g.ay;
  // R S R^T for S = [[b_xx, b_xy], [b_xy, b_yy]].
  const double c = t.c, s = t.s;
  const double sxx = c * c * g.b_xx - 2 * c * s * g.b_xy + s * s * g.b_yy;
  const double syy = s * s * g.b_xx + 2 * c * s * g.b_xy + c * c * g.b_yy;
  const double sxy = c * s * (g.b_xx - g.b_yy) + (c * c - s * s) * g.b_xy;
  const double cxx = sxx + g.a_xx, cxy = sxy + g.a_xy, cyy = syy + g.a_yy;
  const double det = cxx * cyy - cxy * cxy;
  wxx = cyy / det;
  wxy = -cxy / det;
  wyy = cxx / det;
  return rx * rx * wxx + 2 * rx * ry * wxy + ry * ry * wyy;
}

std::size_t LoopClosureVerifier::count_hypothesis(const Rigid2& t) const {
  const double threshold2 = options_.inlier_threshold_m * options_.inlier_threshold_m;
  std::size_t count = 0;
  for (std::size_t k = 0; k < staged_n_; ++k) {
    const MatchGeometry& g = geometry_[k];
    double tx, ty;
    t.apply(g.bx, g.by, tx, ty);
    count += (tx - g.ax) * (tx - g.ax) + (ty - g.ay) * (ty - g.ay) <= threshold2 ? 1 : 0;
  }
  return count;
}

std::size_t LoopClosureVerifier::mark_inliers(const Rigid2& t) {
  std::size_t count = 0;
  double rx, ry, wxx, wxy, wyy;
  for (std::size_t k = 0; k < staged_n_; ++k) {
    const bool in = mahalanobis(t, k, rx, ry, wxx, wxy, wyy) <= options_.inlier_chi2;
    inlier_[k] = in ? 1 : 0;
    count += in ? 1 : 0;
  }
  return count;
}

bool LoopClosureVerifier::ransac(std::size_t max_iterations) {
  const std::size_t n = staged_n_;
  if (n < 2) return true;
  const double separation2 = options_.min_pair_separation_m * options_.min_pair_separation_m;
  for (std::size_t tried = 0; tried < max_iterations && iteration_ < options_.ransac_iterations;
       ++tried, ++iteration_) {
    const std::size_t i = static_cast<std::size_t>(random_.below(n));
    std::size_t j = static_cast<std::size_t>(random_.below(n - 1));
    if (j >= i) ++j;
    const MatchGeometry& gi = geometry_[i];
    const MatchGeometry& gj = geometry_[j];
    const double dax = gj.ax - gi.ax, day = gj.ay - gi.ay, dbx = gj.bx - gi.bx, dby = gj.by - gi.by;
    const double la2 = dax * dax + day * day, lb2 = dbx * dbx + dby * dby;
    if (la2 < separation2 || lb2 < separation2) continue;
    // A rigid motion keeps the distance between the two points.
    if (std::abs(std::sqrt(la2) - std::sqrt(lb2)) > 2.0 * options_.inlier_threshold_m) continue;
    const double theta = sae::atan2(dbx * day - dby * dax, dbx * dax + dby * day);
    Rigid2 t;
    t.c = sae::cos(theta);
    t.s = sae::sin(theta);
    const double mx = 0.5 * (gi.ax + gj.ax), my = 0.5 * (gi.ay + gj.ay);
    const double bx = 0.5 * (gi.bx + gj.bx), by = 0.5 * (gi.by + gj.by);
    t.tx = mx - (t.c * bx - t.s * by);
    t.ty = my - (t.s * bx + t.c * by);
    const std::size_t count = count_hypothesis(t);
    if (count > best_count_) {
      best_count_ = count;
      best_ = t;
    }
  }
  return iteration_ >= options_.ransac_iterations;
}

LoopClosureResult LoopClosureVerifier::finish() {
  LoopClosureResult result = staged_;
  if (staged_n_ == 0) return result;
  const std::size_t n = staged_n_;
  const std::size_t min_inliers = static_cast<std::size_t>(options_.min_inliers);
  staged_n_ = 0;
  if (best_count_ < min_inliers) {
    result.inliers = best_count_;
    result.outcome = LoopClosureOutcome::too_few_inliers;
    return result;
  }
  // Weighted Gauss-Newton on the Mahalanobis inliers; the inlier set is re-selected each step.
  double theta = sae::atan2(best_.s, best_.c);
  Rigid2 refined = best_;
  Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
  double chi2 = 0.0;
  std::size_t m = 0;
  staged_n_ = n;  // mark_inliers and mahalanobis read the staged matches
  for (int iteration = 0; iteration <= options_.refinement_iterations; ++iteration) {
    m = mark_inliers(refined);
    if (m < min_inliers) break;
    information.setZero();
    Eigen::Vector3d gradient = Eigen::Vector3d::Zero();
    chi2 = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      if (!inlier_[k]) continue;
      double rx, ry, wxx, wxy, wyy;
      chi2 += mahalanobis(refined, k, rx, ry, wxx, wxy, wyy);
      const MatchGeometry& g = geometry_[k];
      // d(R b + t)/d(tx, ty, theta).
      Eigen::Matrix<double, 2, 3> jacobian;
      jacobian << 1.0, 0.0, -(refined.s * g.bx + refined.c * g.by), 0.0, 1.0,
          refined.c * g.bx - refined.s * g.by;
      Eigen::Matrix2d weight;
      weight << wxx, wxy, wxy, wyy;
      information += jacobian.transpose() * weight * jacobian;
      gradient += jacobian.transpose() * weight * Eigen::Vector2d(rx, ry);
    }
    if (iteration == options_.refinement_iterations) break;  // last pass: information only
    const Eigen::Vector3d step = information.ldlt().solve(-gradient);
    if (!step.allFinite()) break;
    refined.tx += step(0);
    refined.ty += step(1);
    theta += step(2);
    refined.c = sae::cos(theta);
    refined.s = sae::sin(theta);
  }
  staged_n_ = 0;
  result.inliers = m;
  if (m < min_inliers) {
    result.outcome = LoopClosureOutcome::too_few_inliers;
    return result;
  }
  double sum2 = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    if (!inlier_[k]) continue;
    const MatchGeometry& g = geometry_[k];
    double tx, ty;
    refined.apply(g.bx, g.by, tx, ty);
    sum2 += (tx - g.ax) * (tx - g.ax) + (ty - g.ay) * (ty - g.ay);
  }
  result.rms_m = std::sqrt(sum2 / static_cast<double>(m));
  const double dof = std::max(1.0, 2.0 * static_cast<double>(m) - 3.0);
  Eigen::Matrix3d covariance = std::max(1.0, chi2 / dof) * information.inverse();
  if (!covariance.allFinite()) {
    result.outcome = LoopClosureOutcome::too_few_inliers;
    return result;
  }
  covariance(0, 0) += options_.min_sigma_xy_m * options_.min_sigma_xy_m;
  covariance(1, 1) += options_.min_sigma_xy_m * options_.min_sigma_xy_m;
  covariance(2, 2) += options_.min_sigma_yaw_rad * options_.min_sigma_yaw_rad;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      result.covariance[r][c] = 0.5 * (covariance(r, c) + covariance(c, r));
  result.relative = Pose2{refined.tx, refined.ty, wrap_angle(theta)};
  result.outcome = LoopClosureOutcome::accepted;
  return result;
}

// ------------------------------------------------------------------------------------------------

Status LoopCandidateOptions::validate() const {
  ValidationReport report("LoopCandidates");
  check_declared_ranges(*this, report, "");
  report.require_range("view_radius_m", view_radius_m, 0.0, 100.0, "m");
  report.require_range("view_angle_rad", view_angle_rad, 0.0, 10.0, "rad");
  report.require(max_candidates >= 1 && max_candidates <= max_appearance_checks,
                 "max_candidates must be in [1, max_appearance_checks]");
  return report.status();
}

Status LoopCandidateSelector::configure(const LoopCandidateOptions& candidates,
                                        const LoopClosureOptions& matching,
                                        std::size_t max_features) {
  configured_ = false;
  if (Status s = candidates.validate(); !s) return s;
  if (Status s = verifier_.configure(matching, max_features); !s) return s;
  options_ = candidates;
  gated_.reserve_capacity(candidates.max_appearance_checks);
  configured_ = true;
  return Status::ok();
}

double LoopCandidateSelector::mahalanobis2(const Pose2& current_pose, const double covariance[3][3],
                                           const Pose2& other) const {
  Eigen::Matrix3d sigma;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) sigma(r, c) = covariance[r][c];
  if (!sigma.allFinite() || (sigma - sigma.transpose()).cwiseAbs().maxCoeff() > 1e-9) return -1.0;
  sigma(0, 0) += options_.view_radius_m * options_.view_radius_m;
  sigma(1, 1) += options_.view_radius_m * options_.view_radius_m;
  sigma(2, 2) += options_.view_angle_rad * options_.view_angle_rad;
  const Eigen::LLT<Eigen::Matrix3d> llt(sigma);
  if (llt.info() != Eigen::Success) return -1.0;
  const Eigen::Vector3d e(other.x - current_pose.x, other.y - current_pose.y,
                          wrap_angle(other.yaw - current_pose.yaw));
  return e.dot(llt.solve(e));
}

LoopCandidateOutcome LoopCandidateSelector::select(const Pose2& current_pose,
                                                   const double covariance[3][3],
                                                   const KeyframeFeatures& current,
                                                   const FeatureStore& store,
                                                   const Pose2* slot_poses, std::size_t slot_count,
                                                   FixedVector<LoopCandidate>& out) {
  const LoopCandidateOutcome gated =
      gate(current_pose, covariance, store, slot_poses, slot_count, out);
  if (gated != LoopCandidateOutcome::found) return gated;
  for (std::size_t k = 0; k < gated_.size(); ++k) check_appearance(k, current, store, out);
  return outcome(out);
}

LoopCandidateOutcome LoopCandidateSelector::gate(const Pose2& current_pose,
                                                 const double covariance[3][3],
                                                 const FeatureStore& store, const Pose2* slot_poses,
                                                 std::size_t slot_count,
                                                 FixedVector<LoopCandidate>& out) {
  out.clear();
  gated_.clear();
  if (!configured_) return LoopCandidateOutcome::not_configured;
  if (mahalanobis2(current_pose, covariance, current_pose) < 0.0)
    return LoopCandidateOutcome::bad_covariance;
  slot_count = std::min(slot_count, store.size());
  // Keep the max_appearance_checks smallest distances (sorted insertion, ties by slot).
  for (std::size_t slot = 0; slot < slot_count; ++slot) {
    const double d2 = mahalanobis2(current_pose, covariance, slot_poses[slot]);
    if (!(d2 >= 0.0) || d2 > options_.gate_chi2) continue;
    LoopCandidate candidate;
    candidate.slot = slot;
    candidate.mahalanobis2 = d2;
    if (gated_.full() && !(d2 < gated_.back().mahalanobis2)) continue;
    if (gated_.full()) gated_.pop_back();
    std::size_t at = gated_.size();
    while (at > 0 && gated_[at - 1].mahalanobis2 > d2) --at;
    gated_.push_back(candidate);
    for (std::size_t k = gated_.size() - 1; k > at; --k) gated_[k] = gated_[k - 1];
    gated_[at] = candidate;
  }
  return gated_.empty() ? LoopCandidateOutcome::none_in_gate : LoopCandidateOutcome::found;
}

void LoopCandidateSelector::check_appearance(std::size_t k, const KeyframeFeatures& current,
                                             const FeatureStore& store,
                                             FixedVector<LoopCandidate>& out) {
  if (k >= gated_.size()) return;
  const std::size_t limit = std::min(options_.max_candidates, out.capacity());
  LoopCandidate candidate = gated_[k];
  candidate.matches = verifier_.match(current, store.features(candidate.slot));
  if (candidate.matches < options_.min_matches) return;
  // Insert by matches (descending), then slot (ascending).
  std::size_t at = out.size();
  while (at > 0 &&
         (out[at - 1].matches < candidate.matches ||
          (out[at - 1].matches == candidate.matches && out[at - 1].slot > candidate.slot)))
    --at;
  if (at >= limit) return;
  if (out.size() >= limit) out.pop_back();
  if (!out.push_back(candidate)) return;
  for (std::size_t i = out.size() - 1; i > at; --i) out[i] = out[i - 1];
  out[at] = candidate;
}

Status Relocaliser::configure(const LoopCandidateOptions& candidates,
                              const LoopClosureOptions& matching, std::size_t max_features) {
  configured_ = false;
  if (Status s = candidates.validate(); !s) return s;
  if (Status s = verifier_.configure(matching, max_features); !s) return s;
  options_ = candidates;
  configured_ = true;
  return Status::ok();
}

namespace {

// The appearance check over candidates [first, first + max_appearance_checks) of `count`, the
// stored slot of candidate i being slot_of(i), then the geometric check of the best-matched one.
// next_slot is the candidate after the window (0 after the last).
template <class SlotOf>
RelocalisationResult relocalise_window(LoopClosureVerifier& verifier,
                                       const LoopCandidateOptions& options,
                                       const KeyframeFeatures& current, const FeatureStore& store,
                                       std::size_t count, std::size_t first, SlotOf slot_of) {
  RelocalisationResult result;
  if (first >= count) return result;
  const std::size_t last = std::min(count, first + options.max_appearance_checks);
  result.next_slot = last >= count ? 0 : last;
  std::size_t best_matches = 0, best_slot = 0;
  for (std::size_t i = first; i < last; ++i) {
    const std::size_t slot = slot_of(i);
    if (slot >= store.size()) continue;
    const std::size_t matches = verifier.match(current, store.features(slot));
    if (matches > best_matches) {
      best_matches = matches;
      best_slot = slot;
    }
  }
  if (best_matches < options.min_matches) return result;
  // verify(a, b) gives b in a's frame: the current camera in the stored keyframe's frame.
  result.closure = verifier.verify(store.features(best_slot), current);
  result.slot = best_slot;
  result.matches = best_matches;
  result.found = result.closure.accepted();
  return result;
}

}  // namespace

RelocalisationResult Relocaliser::relocalise(const KeyframeFeatures& current,
                                             const FeatureStore& store, std::size_t first_slot) {
  if (!configured_) return RelocalisationResult{};
  return relocalise_window(verifier_, options_, current, store, store.size(), first_slot,
                           [](std::size_t slot) { return slot; });
}

RelocalisationResult Relocaliser::relocalise_listed(const KeyframeFeatures& current,
                                                    const FeatureStore& store,
                                                    const std::uint32_t* slots, std::size_t count,
                                                    std::size_t first) {
  if (!configured_) return RelocalisationResult{};
  return relocalise_window(verifier_, options_, current, store, count, first,
                           [slots](std::size_t i) { return std::size_t{slots[i]}; });
}

void LoopCandidateOptions::declare_settings(SettingsScope scope) {
  scope.real("gate_chi2", gate_chi2, "chi2", Range::positive());
  scope.count("max_appearance_checks", max_appearance_checks, "checks", {1, 100000});
  scope.count("min_matches", min_matches, "matches", Range::at_least(1));
}

}  // namespace sae::algos
