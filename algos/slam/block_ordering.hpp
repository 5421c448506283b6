#pragma once
// Fill-reducing ordering of the 3x3 block pattern of the normal equations: approximate minimum
// degree (Amestoy, Davis and Duff 1996) in the formulation of CSparse's cs_amd, as adapted in
// Eigen's Amd.h (the file block_ordering.cpp is a derivative of that file and is therefore under
// the Mozilla Public License 2.0, like Eigen itself). It runs on the quotient graph inside
// workspace reserved once: the quotient graph never needs more than the input pattern plus the
// elbow room cs_amd reserves (a fifth of the pattern plus 2 entries per block), garbage
// collecting in place when that room runs out, so no call after reserve() allocates.
// Same input order and tie-breaking as Eigen::internal::minimum_degree_ordering on the symmetric
// pattern with its diagonal, so the permutation is identical to it (tested).
#include <cstddef>
#include <cstdint>
#include <vector>

namespace sae::algos::slam {

class BlockOrdering {
 public:
  static std::size_t bytes_required(std::size_t max_blocks, std::size_t max_pairs);
  void reserve(std::size_t max_blocks, std::size_t max_pairs);
  // `pairs`: the upper block triangle as (hi << 32 | lo), lo < hi < blocks, sorted and unique.
  // Writes old_of[new] for new in [0, blocks). Returns false (and writes nothing) when blocks or
  // pair_count exceed the reserved capacity.
  bool order(std::int32_t blocks, const std::uint64_t* pairs, std::size_t pair_count,
             std::int32_t* old_of);

 private:
  std::size_t max_blocks_ = 0, max_pairs_ = 0;
  std::vector<std::int32_t> column_start_;  // Cp: n + 1
  std::vector<std::int32_t> adjacency_;     // Ci: pattern + elbow room
  std::vector<std::int32_t> work_;   // 8 (n + 1): len, nv, next, head, elen, degree, w, hhead
  std::vector<std::int32_t> order_;  // n + 1: "last" during elimination, then the postorder
};

}  // namespace sae::algos::slam
