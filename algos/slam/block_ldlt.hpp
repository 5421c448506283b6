#pragma once
// Sparse LDL' factorisation on 3x3 blocks (one block per pose), up-looking like CSparse's ldl but
// with dense 3x3 block arithmetic: a ninth of the index work of a scalar factorisation and
// fixed-size products the compiler unrolls. D is block diagonal (3x3 SPD blocks, kept as their
// Cholesky factors). Ordering: approximate minimum degree on the block pattern (Eigen's AMD).
// analyze() allocates (pattern, factor storage); factorize() and solve() do not.
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace sae::algos::slam {

class BlockLdlt {
 public:
  // Pattern of the upper block triangle: `pairs` sorted (hi << 32 | lo), lo < hi, blocks in
  // [0, blocks). The diagonal blocks are implicit.
  void analyze(std::int32_t blocks, const std::vector<std::uint64_t>& pairs);
  // Reads block (lo, hi) = H rows 3lo.., cols 3hi.. of the scalar upper CSC matrix described by
  // outer/values through `block_of_pair(p, r, c)` and diagonal block b through
  // `diagonal(b, r, c)` (r <= c). Returns false when a pivot block is not positive definite.
  template <typename OffDiagonal, typename Diagonal>
  bool factorize(OffDiagonal block_of_pair, Diagonal diagonal);
  // x = H^-1 b (both of size 3 * blocks).
  void solve(const Eigen::VectorXd& b, Eigen::VectorXd* x);
  std::size_t factor_blocks() const { return li_.size(); }

 private:
  bool finish_column(std::int32_t k, const Eigen::Matrix3d& d);
  std::int32_t n_ = 0;
  std::vector<std::int32_t> new_of_, old_of_;
  std::vector<std::int32_t> col_start_, col_row_, col_pair_;  // permuted upper pattern
  std::vector<char> col_transposed_;
  std::vector<std::int32_t> parent_, lp_, lnz_, li_, flag_, pattern_;
  std::vector<Eigen::Matrix3d> lx_, d_cholesky_, y_;  // d_cholesky_: lower factor of D_k
  Eigen::VectorXd work_;
};

template <typename OffDiagonal, typename Diagonal>
bool BlockLdlt::factorize(OffDiagonal block_of_pair, Diagonal diagonal) {
  // Stale marks of the previous factorisation would hide nodes from the reach.
  for (std::int32_t& f : flag_) f = -1;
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
      const Eigen::Matrix3d w = c.triangularView<Eigen::Lower>().solve(yi);
      const Eigen::Matrix3d l_ki =
          c.transpose().triangularView<Eigen::Upper>().solve(w).transpose();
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
