#pragma once
// Sparse LDL' factorisation on 3x3 blocks (one block per pose), up-looking like CSparse's ldl but
// with dense 3x3 block arithmetic: a ninth of the index work of a scalar factorisation and
// fixed-size products the compiler unrolls. D is block diagonal (3x3 SPD blocks, kept as their
// Cholesky factors). Ordering: approximate minimum degree on the block pattern (BlockOrdering).
// reserve() sizes everything (pattern, elimination tree, ordering workspace, factor storage for
// max_factor_blocks off-diagonal blocks of L); analyze(), factorize() and solve() never allocate.
// A pattern whose factor needs more blocks than reserved is refused by analyze() (a defined
// outcome: the previous analysis is gone, the caller must not factorise).
#include <Eigen/Core>
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "algos/slam/block_ordering.hpp"

namespace sae::algos::slam {

enum class AnalyzeResult : std::uint8_t {
  ok,
  capacity_reached,  // blocks, pairs or factor blocks beyond the reserved capacity
};

// x = C^-1 b and x = C'^-1 b for a lower-triangular 3x3 C with a positive diagonal, by plain
// substitution: Eigen's triangularView<>::solve() on fixed 3x3 operands goes through its general
// blocked triangular solver, which took a quarter of the factorisation time. One substitution
// serves both: forward through C's rows, or backward through C' (row r of C' is column r of C).
// Each row subtracts the solved entries in increasing index order, as the written-out sums did.
template <bool Transposed, typename Rhs>
Rhs lower_substitute(const Eigen::Matrix3d& c, const Rhs& b) {
  Rhs x;
  for (Eigen::Index j = 0; j < b.cols(); ++j) {
    for (int step = 0; step < 3; ++step) {
      const int r = Transposed ? 2 - step : step;
      const int solved_begin = Transposed ? r + 1 : 0;
      const int solved_end = Transposed ? 3 : r;
      double rest = b(r, j);
      for (int k = solved_begin; k < solved_end; ++k)
        rest -= (Transposed ? c(k, r) : c(r, k)) * x(k, j);
      x(r, j) = rest / c(r, r);
    }
  }
  return x;
}
template <typename Rhs>
Rhs lower_solve(const Eigen::Matrix3d& c, const Rhs& b) {
  return lower_substitute<false>(c, b);
}
template <typename Rhs>
Rhs lower_transpose_solve(const Eigen::Matrix3d& c, const Rhs& b) {
  return lower_substitute<true>(c, b);
}

class BlockLdlt {
 public:
  static std::size_t bytes_required(std::size_t max_blocks, std::size_t max_pairs,
                                    std::size_t max_factor_blocks);
  void reserve(std::size_t max_blocks, std::size_t max_pairs, std::size_t max_factor_blocks);
  // Pattern of the upper block triangle: `pairs` sorted (hi << 32 | lo), lo < hi, blocks in
  // [0, blocks). The diagonal blocks are implicit.
  AnalyzeResult analyze(std::int32_t blocks, const std::vector<std::uint64_t>& pairs);
  // Reads block (lo, hi) = H rows 3lo.., cols 3hi.. of the scalar upper CSC matrix described by
  // outer/values through `block_of_pair(p, r, c)` and diagonal block b through
  // `diagonal(b, r, c)` (r <= c). Returns false when a pivot block is not positive definite.
  template <typename OffDiagonal, typename Diagonal>
  bool factorize(OffDiagonal block_of_pair, Diagonal diagonal);
  // x = H^-1 b (both 3 * blocks values; may alias).
  void solve(const double* b, double* x);
  // Off-diagonal blocks of L of the last analysis; when analyze() refused a pattern for its
  // factor size, the number that pattern would have needed.
  std::size_t factor_blocks() const { return factor_blocks_; }
  std::size_t factor_block_capacity() const { return max_factor_blocks_; }

 private:
  bool finish_column(std::int32_t k, const Eigen::Matrix3d& d);
  std::size_t max_blocks_ = 0, max_pairs_ = 0, max_factor_blocks_ = 0;
  std::size_t factor_blocks_ = 0;
  BlockOrdering ordering_;
  std::int32_t n_ = 0;
  std::vector<std::int32_t> new_of_, old_of_;
  std::vector<std::int32_t> col_start_, col_row_, col_pair_;  // permuted upper pattern
  std::vector<char> col_transposed_;
  std::vector<std::int32_t> parent_, lp_, lnz_, li_, flag_, pattern_;
  std::vector<Eigen::Matrix3d> lx_, d_cholesky_, y_;  // d_cholesky_: lower factor of D_k
  std::vector<double> work_;
};

template <typename OffDiagonal, typename Diagonal>
bool BlockLdlt::factorize(OffDiagonal block_of_pair, Diagonal diagonal) {
  // Stale marks of the previous factorisation would hide nodes from the reach.
  std::fill(flag_.begin(), flag_.begin() + n_, -1);
  for (std::int32_t k = 0; k < n_; ++k) {
    const auto uk = static_cast<std::size_t>(k);
    y_[uk].setZero();
    std::int32_t top = n_;
    flag_[uk] = k;
    lnz_[uk] = 0;
    for (std::int32_t q = col_start_[uk]; q < col_start_[uk + 1]; ++q) {
      const auto uq = static_cast<std::size_t>(q);
      std::int32_t i = col_row_[uq];
      Eigen::Matrix3d block;
      for (int c = 0; c < 3; ++c) {
        for (int r = 0; r < 3; ++r) block(r, c) = block_of_pair(col_pair_[uq], r, c);
      }
      if (col_transposed_[uq]) block.transposeInPlace();
      y_[static_cast<std::size_t>(i)] = block;
      std::int32_t length = 0;
      for (; flag_[static_cast<std::size_t>(i)] != k; i = parent_[static_cast<std::size_t>(i)]) {
        pattern_[static_cast<std::size_t>(length++)] = i;
        flag_[static_cast<std::size_t>(i)] = k;
      }
      while (length > 0) {
        pattern_[static_cast<std::size_t>(--top)] = pattern_[static_cast<std::size_t>(--length)];
      }
    }
    const std::int32_t original = old_of_[uk];
    Eigen::Matrix3d d;
    for (int c = 0; c < 3; ++c) {
      for (int r = 0; r <= c; ++r) d(r, c) = d(c, r) = diagonal(original, r, c);
    }
    for (; top < n_; ++top) {
      const auto i = static_cast<std::size_t>(pattern_[static_cast<std::size_t>(top)]);
      const Eigen::Matrix3d yi = y_[i];
      y_[i].setZero();
      const auto begin = static_cast<std::size_t>(lp_[i]);
      const auto end = begin + static_cast<std::size_t>(lnz_[i]);
      for (std::size_t p = begin; p < end; ++p) {
        y_[static_cast<std::size_t>(li_[p])].noalias() -= lx_[p] * yi;
      }
      // With D_i = C C' (Cholesky of the pivot): w = C^-1 y_i, L(k, i) = (C'^-1 w)' and
      // D_k -= w' w. No explicit inverse, and the update is symmetric by construction (an
      // inverted ill-conditioned pivot wrecked carlone/input_INTEL).
      const Eigen::Matrix3d& c = d_cholesky_[i];
      const Eigen::Matrix3d w = lower_solve(c, yi);
      const Eigen::Matrix3d l_ki = lower_transpose_solve(c, w).transpose();
      d.noalias() -= w.transpose() * w;
      li_[end] = k;
      lx_[end] = l_ki;
      ++lnz_[i];
    }
    if (!finish_column(k, d)) return false;
  }
  return true;
}

}  // namespace sae::algos::slam
