#include "algos/slam/block_ldlt.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstddef>

namespace sae::algos::slam {

std::size_t BlockLdlt::bytes_required(std::size_t max_blocks, std::size_t max_pairs,
                                      std::size_t max_factor_blocks) {
  return BlockOrdering::bytes_required(max_blocks, max_pairs) +
         sizeof(std::int32_t) * (8 * max_blocks + 2) +  // permutation, etree, counts, marks
         (2 * sizeof(std::int32_t) + 1) * max_pairs +   // permuted pattern
         sizeof(std::int32_t) * max_factor_blocks +     // row indices of L
         sizeof(Eigen::Matrix3d) * max_factor_blocks +  // blocks of L
         2 * sizeof(Eigen::Matrix3d) * max_blocks +     // D factors, up-looking workspace
         3 * sizeof(double) * max_blocks;               // solve workspace
}

void BlockLdlt::reserve(std::size_t max_blocks, std::size_t max_pairs,
                        std::size_t max_factor_blocks) {
  max_blocks_ = max_blocks;
  max_pairs_ = max_pairs;
  max_factor_blocks_ = max_factor_blocks;
  ordering_.reserve(max_blocks, max_pairs);
  // Everything at full size now: the analysis only overwrites (and the pages are touched once).
  new_of_.assign(max_blocks, 0);
  old_of_.assign(max_blocks, 0);
  col_start_.assign(max_blocks + 1, 0);
  col_row_.assign(max_pairs, 0);
  col_pair_.assign(max_pairs, 0);
  col_transposed_.assign(max_pairs, 0);
  parent_.assign(max_blocks, -1);
  lp_.assign(max_blocks + 1, 0);
  lnz_.assign(max_blocks, 0);
  flag_.assign(max_blocks, -1);
  pattern_.assign(max_blocks, 0);
  li_.assign(max_factor_blocks, 0);
  lx_.assign(max_factor_blocks, Eigen::Matrix3d::Zero());
  d_cholesky_.assign(max_blocks, Eigen::Matrix3d::Identity());
  y_.assign(max_blocks, Eigen::Matrix3d::Zero());
  work_.assign(3 * max_blocks, 0.0);
  n_ = 0;
  factor_blocks_ = 0;
}

AnalyzeResult BlockLdlt::analyze(std::int32_t blocks, const std::vector<std::uint64_t>& pairs) {
  n_ = 0;  // until the analysis succeeds nothing may be factorised
  factor_blocks_ = 0;
  if (blocks < 0 || static_cast<std::size_t>(blocks) > max_blocks_ || pairs.size() > max_pairs_) {
    return AnalyzeResult::capacity_reached;
  }
  const auto n = static_cast<std::size_t>(blocks);
  if (!ordering_.order(blocks, pairs.data(), pairs.size(), old_of_.data())) {
    return AnalyzeResult::capacity_reached;
  }
  for (std::size_t k = 0; k < n; ++k)
    new_of_[static_cast<std::size_t>(old_of_[k])] = static_cast<std::int32_t>(k);
  // Permuted upper pattern by columns.
  std::fill(col_start_.begin(), col_start_.begin() + static_cast<std::ptrdiff_t>(n + 1), 0);
  for (std::uint64_t key : pairs) {
    const auto a = new_of_[static_cast<std::size_t>(key >> 32)];
    const auto b = new_of_[static_cast<std::size_t>(key & 0xffffffffu)];
    ++col_start_[static_cast<std::size_t>(std::max(a, b)) + 1];
  }
  for (std::size_t k = 0; k < n; ++k) col_start_[k + 1] += col_start_[k];
  // pattern_ serves as the fill pointer of each column here.
  std::copy(col_start_.begin(), col_start_.begin() + static_cast<std::ptrdiff_t>(n),
            pattern_.begin());
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    const auto hi = new_of_[static_cast<std::size_t>(pairs[p] >> 32)];
    const auto lo = new_of_[static_cast<std::size_t>(pairs[p] & 0xffffffffu)];
    const auto col = static_cast<std::size_t>(std::max(hi, lo));
    const auto q = static_cast<std::size_t>(pattern_[col]++);
    col_row_[q] = std::min(hi, lo);
    col_pair_[q] = static_cast<std::int32_t>(p);
    // The stored block is H(lo_old, hi_old); it lands transposed when the order flips.
    col_transposed_[q] = lo > hi ? 1 : 0;
  }
  // Elimination tree and column counts of L (ldl_symbolic).
  std::fill(parent_.begin(), parent_.begin() + static_cast<std::ptrdiff_t>(n), -1);
  std::fill(lnz_.begin(), lnz_.begin() + static_cast<std::ptrdiff_t>(n), 0);
  std::fill(flag_.begin(), flag_.begin() + static_cast<std::ptrdiff_t>(n), -1);
  for (std::int32_t k = 0; k < blocks; ++k) {
    const auto uk = static_cast<std::size_t>(k);
    flag_[uk] = k;
    for (std::int32_t q = col_start_[uk]; q < col_start_[uk + 1]; ++q) {
      for (std::int32_t i = col_row_[static_cast<std::size_t>(q)];
           flag_[static_cast<std::size_t>(i)] != k; i = parent_[static_cast<std::size_t>(i)]) {
        if (parent_[static_cast<std::size_t>(i)] == -1) parent_[static_cast<std::size_t>(i)] = k;
        ++lnz_[static_cast<std::size_t>(i)];
        flag_[static_cast<std::size_t>(i)] = k;
      }
    }
  }
  // Counted in 64 bits: a pattern far beyond the capacity must not wrap around.
  std::size_t total = 0;
  lp_[0] = 0;
  for (std::size_t k = 0; k < n; ++k) {
    total += static_cast<std::size_t>(lnz_[k]);
    if (total <= max_factor_blocks_) lp_[k + 1] = static_cast<std::int32_t>(total);
  }
  factor_blocks_ = total;
  if (total > max_factor_blocks_) return AnalyzeResult::capacity_reached;
  for (std::size_t k = 0; k < n; ++k) y_[k].setZero();
  n_ = blocks;
  return AnalyzeResult::ok;
}

bool BlockLdlt::finish_column(std::int32_t k, const Eigen::Matrix3d& d) {
  const Eigen::LLT<Eigen::Matrix3d> llt(d);
  if (llt.info() != Eigen::Success) return false;
  const Eigen::Matrix3d l = llt.matrixL();
  for (int i = 0; i < 3; ++i) {
    if (!(l(i, i) > 0.0) || !std::isfinite(l(i, i))) return false;
  }
  d_cholesky_[static_cast<std::size_t>(k)] = l;
  return true;
}

void BlockLdlt::solve(const double* b, double* x) {
  const auto n = static_cast<std::size_t>(n_);
  using Vector3Map = Eigen::Map<Eigen::Vector3d>;
  using ConstVector3Map = Eigen::Map<const Eigen::Vector3d>;
  double* work = work_.data();
  for (std::size_t k = 0; k < n; ++k) {
    Vector3Map(work + 3 * k) = ConstVector3Map(b + 3 * static_cast<std::size_t>(old_of_[k]));
  }
  // L z = b.
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d zi = Vector3Map(work + 3 * i);
    for (auto p = static_cast<std::size_t>(lp_[i]); p < static_cast<std::size_t>(lp_[i] + lnz_[i]);
         ++p) {
      Vector3Map(work + 3 * static_cast<std::size_t>(li_[p])) -= lx_[p] * zi;
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d zi = Vector3Map(work + 3 * i);
    const Eigen::Matrix3d& c = d_cholesky_[i];
    Vector3Map(work + 3 * i) = lower_transpose_solve(c, lower_solve(c, zi));
  }
  // L' x = z.
  for (std::size_t i = n; i-- > 0;) {
    Eigen::Vector3d xi = Vector3Map(work + 3 * i);
    for (auto p = static_cast<std::size_t>(lp_[i]); p < static_cast<std::size_t>(lp_[i] + lnz_[i]);
         ++p) {
      xi.noalias() -= lx_[p].transpose() * Vector3Map(work + 3 * static_cast<std::size_t>(li_[p]));
    }
    Vector3Map(work + 3 * i) = xi;
  }
  for (std::size_t k = 0; k < n; ++k) {
    Vector3Map(x + 3 * static_cast<std::size_t>(old_of_[k])) = Vector3Map(work + 3 * k);
  }
}

}  // namespace sae::algos::slam
