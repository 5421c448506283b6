#include "algos/slam/block_ldlt.hpp"

#include <Eigen/Cholesky>
#include <Eigen/OrderingMethods>
#include <Eigen/SparseCore>
#include <cmath>

namespace sae::algos::slam {

void BlockLdlt::analyze(std::int32_t blocks, const std::vector<std::uint64_t>& pairs) {
  n_ = blocks;
  const auto n = static_cast<std::size_t>(blocks);
  // Ordering on the symmetric block pattern.
  Eigen::SparseMatrix<double, Eigen::ColMajor, int> pattern(blocks, blocks);
  std::vector<Eigen::Triplet<double, int>> entries;
  entries.reserve(2 * pairs.size() + n);
  for (std::uint64_t key : pairs) {
    const auto hi = static_cast<int>(key >> 32), lo = static_cast<int>(key & 0xffffffffu);
    entries.emplace_back(lo, hi, 1.0);
    entries.emplace_back(hi, lo, 1.0);
  }
  for (int b = 0; b < blocks; ++b) entries.emplace_back(b, b, 1.0);
  pattern.setFromTriplets(entries.begin(), entries.end());
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> permutation;
  if (blocks > 0) Eigen::internal::minimum_degree_ordering(pattern, permutation);
  // Eigen's convention (SimplicialCholesky): permutation.indices()[new] = old.
  new_of_.assign(n, 0);
  old_of_.assign(n, 0);
  for (std::size_t k = 0; k < n; ++k) {
    const auto old = static_cast<std::size_t>(permutation.indices()(static_cast<Eigen::Index>(k)));
    old_of_[k] = static_cast<std::int32_t>(old);
    new_of_[old] = static_cast<std::int32_t>(k);
  }
  // Permuted upper pattern by columns.
  col_start_.assign(n + 1, 0);
  for (std::uint64_t key : pairs) {
    const auto a = new_of_[static_cast<std::size_t>(key >> 32)];
    const auto b = new_of_[static_cast<std::size_t>(key & 0xffffffffu)];
    ++col_start_[static_cast<std::size_t>(std::max(a, b)) + 1];
  }
  for (std::size_t k = 0; k < n; ++k) col_start_[k + 1] += col_start_[k];
  col_row_.assign(pairs.size(), 0);
  col_pair_.assign(pairs.size(), 0);
  col_transposed_.assign(pairs.size(), 0);
  std::vector<std::int32_t> fill(col_start_.begin(), col_start_.end() - 1);
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    const auto hi = new_of_[static_cast<std::size_t>(pairs[p] >> 32)];
    const auto lo = new_of_[static_cast<std::size_t>(pairs[p] & 0xffffffffu)];
    const auto col = static_cast<std::size_t>(std::max(hi, lo));
    const auto q = static_cast<std::size_t>(fill[col]++);
    col_row_[q] = std::min(hi, lo);
    col_pair_[q] = static_cast<std::int32_t>(p);
    // The stored block is H(lo_old, hi_old); it lands transposed when the order flips.
    col_transposed_[q] = lo > hi ? 1 : 0;
  }
  // Elimination tree and column counts of L (ldl_symbolic).
  parent_.assign(n, -1);
  lnz_.assign(n, 0);
  flag_.assign(n, -1);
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
  lp_.assign(n + 1, 0);
  for (std::size_t k = 0; k < n; ++k) lp_[k + 1] = lp_[k] + lnz_[k];
  const auto total = static_cast<std::size_t>(lp_[n]);
  li_.resize(total);
  lx_.resize(total);  // written before read by factorize()
  d_cholesky_.resize(n);
  y_.assign(n, Eigen::Matrix3d::Zero());
  pattern_.assign(n, 0);
  flag_.assign(n, -1);
  work_.resize(static_cast<Eigen::Index>(3 * n));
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

void BlockLdlt::solve(const Eigen::VectorXd& b, Eigen::VectorXd* x) {
  const auto n = static_cast<std::size_t>(n_);
  for (std::size_t k = 0; k < n; ++k) {
    work_.segment<3>(static_cast<Eigen::Index>(3 * k)) =
        b.segment<3>(static_cast<Eigen::Index>(3 * old_of_[k]));
  }
  // L z = b.
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d zi = work_.segment<3>(static_cast<Eigen::Index>(3 * i));
    for (auto p = static_cast<std::size_t>(lp_[i]); p < static_cast<std::size_t>(lp_[i] + lnz_[i]);
         ++p) {
      work_.segment<3>(static_cast<Eigen::Index>(3 * li_[p])) -= lx_[p] * zi;
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d zi = work_.segment<3>(static_cast<Eigen::Index>(3 * i));
    const Eigen::Matrix3d& c = d_cholesky_[i];
    const Eigen::Vector3d half = c.triangularView<Eigen::Lower>().solve(zi);
    work_.segment<3>(static_cast<Eigen::Index>(3 * i)) =
        c.transpose().triangularView<Eigen::Upper>().solve(half);
  }
  // L' x = z.
  for (std::size_t i = n; i-- > 0;) {
    Eigen::Vector3d xi = work_.segment<3>(static_cast<Eigen::Index>(3 * i));
    for (auto p = static_cast<std::size_t>(lp_[i]); p < static_cast<std::size_t>(lp_[i] + lnz_[i]);
         ++p) {
      xi.noalias() -= lx_[p].transpose() * work_.segment<3>(static_cast<Eigen::Index>(3 * li_[p]));
    }
    work_.segment<3>(static_cast<Eigen::Index>(3 * i)) = xi;
  }
  if (x->size() != b.size()) x->resize(b.size());
  for (std::size_t k = 0; k < n; ++k) {
    x->segment<3>(static_cast<Eigen::Index>(3 * old_of_[k])) =
        work_.segment<3>(static_cast<Eigen::Index>(3 * k));
  }
}

}  // namespace sae::algos::slam
