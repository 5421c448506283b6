// The block ordering against Eigen's AMD, the factor size against brute-force elimination, and the
// capacity outcomes of the block LDL' and of the optimiser.
#include <Eigen/OrderingMethods>
#include <Eigen/SparseCore>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cstdint>
#include <vector>

#include "algos/slam/block_ldlt.hpp"
#include "algos/slam/block_ordering.hpp"
#include "algos/slam/optimizer.hpp"
#include "hal/support/random.hpp"
#include "tests/test_slam_synthetic.hpp"

using namespace sae;
using namespace sae::algos::slam;

namespace {

std::uint64_t key(std::int32_t a, std::int32_t b) {
  return (static_cast<std::uint64_t>(std::max(a, b)) << 32) |
         static_cast<std::uint64_t>(std::min(a, b));
}

// A chain (odometry) plus `extra` random pairs (loop closures), plus `hubs` nodes linked to many.
std::vector<std::uint64_t> random_pattern(Random& random, std::int32_t n, int extra, int hubs) {
  std::vector<std::uint64_t> pairs;
  for (std::int32_t k = 0; k + 1 < n; ++k) pairs.push_back(key(k, k + 1));
  for (int e = 0; e < extra && n > 1; ++e) {
    const auto a = static_cast<std::int32_t>(random.below(static_cast<std::uint64_t>(n)));
    const auto b = static_cast<std::int32_t>(random.below(static_cast<std::uint64_t>(n)));
    if (a != b) pairs.push_back(key(a, b));
  }
  for (int h = 0; h < hubs && n > 2; ++h) {
    const auto hub = static_cast<std::int32_t>(random.below(static_cast<std::uint64_t>(n)));
    for (std::int32_t k = 0; k < n; k += 2) {
      if (k != hub) pairs.push_back(key(hub, k));
    }
  }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  return pairs;
}

std::vector<int> eigen_order(std::int32_t n, const std::vector<std::uint64_t>& pairs) {
  Eigen::SparseMatrix<double, Eigen::ColMajor, int> pattern(n, n);
  std::vector<Eigen::Triplet<double, int>> entries;
  for (std::uint64_t p : pairs) {
    const auto hi = static_cast<int>(p >> 32), lo = static_cast<int>(p & 0xffffffffu);
    entries.emplace_back(lo, hi, 1.0);
    entries.emplace_back(hi, lo, 1.0);
  }
  for (int b = 0; b < n; ++b) entries.emplace_back(b, b, 1.0);
  pattern.setFromTriplets(entries.begin(), entries.end());
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> permutation;
  Eigen::internal::minimum_degree_ordering(pattern, permutation);
  return std::vector<int>(permutation.indices().data(), permutation.indices().data() + n);
}

// Off-diagonal blocks of L by eliminating a dense boolean matrix in the given order.
std::size_t brute_force_fill(std::int32_t n, const std::vector<std::uint64_t>& pairs,
                             const std::vector<std::int32_t>& old_of) {
  std::vector<std::int32_t> new_of(static_cast<std::size_t>(n));
  for (std::int32_t k = 0; k < n; ++k) new_of[static_cast<std::size_t>(old_of[k])] = k;
  const auto un = static_cast<std::size_t>(n);
  std::vector<char> linked(un * un, 0);
  for (std::uint64_t p : pairs) {
    const auto a = static_cast<std::size_t>(new_of[p >> 32]);
    const auto b = static_cast<std::size_t>(new_of[p & 0xffffffffu]);
    linked[a * un + b] = linked[b * un + a] = 1;
  }
  std::size_t fill = 0;
  for (std::size_t k = 0; k < un; ++k) {
    std::vector<std::size_t> later;
    for (std::size_t j = k + 1; j < un; ++j) {
      if (linked[k * un + j]) later.push_back(j);
    }
    fill += later.size();
    for (std::size_t a : later) {
      for (std::size_t b : later) {
        if (a != b) linked[a * un + b] = 1;
      }
    }
  }
  return fill;
}

}  // namespace

TEST_CASE("block ordering: the same permutation as Eigen's AMD on the same pattern") {
  Random random(21);
  struct Case {
    std::int32_t n;
    int extra, hubs;
  };
  // Small, chain-only, with loop closures, and with dense rows (hubs above AMD's dense threshold
  // of max(16, 10 sqrt(n)) neighbours, ordered last).
  const Case cases[] = {{1, 0, 0},    {2, 0, 0},     {3, 1, 0},     {17, 5, 0},   {60, 30, 0},
                        {200, 10, 0}, {200, 150, 2}, {500, 400, 0}, {900, 50, 3}, {1500, 3000, 1}};
  for (const Case& c : cases) {
    INFO("n = " << c.n << ", extra = " << c.extra << ", hubs = " << c.hubs);
    const std::vector<std::uint64_t> pairs = random_pattern(random, c.n, c.extra, c.hubs);
    BlockOrdering ordering;
    ordering.reserve(static_cast<std::size_t>(c.n), pairs.size());
    std::vector<std::int32_t> old_of(static_cast<std::size_t>(c.n), -1);
    REQUIRE(ordering.order(c.n, pairs.data(), pairs.size(), old_of.data()));
    const std::vector<int> reference = eigen_order(c.n, pairs);
    CHECK(std::equal(old_of.begin(), old_of.end(), reference.begin()));
    // The reserved workspace is reusable: a second, smaller problem in the same object.
    const std::vector<std::uint64_t> small = random_pattern(random, c.n / 2 + 1, c.extra / 3, 0);
    std::vector<std::int32_t> old_small(static_cast<std::size_t>(c.n / 2 + 1), -1);
    REQUIRE(ordering.order(c.n / 2 + 1, small.data(), small.size(), old_small.data()));
    const std::vector<int> reference_small = eigen_order(c.n / 2 + 1, small);
    CHECK(std::equal(old_small.begin(), old_small.end(), reference_small.begin()));
  }
  // Beyond the reserved capacity: refused, nothing written.
  BlockOrdering ordering;
  ordering.reserve(4, 3);
  const std::vector<std::uint64_t> pairs = {key(0, 1), key(1, 2), key(2, 3), key(0, 3)};
  std::vector<std::int32_t> old_of(5, -1);
  CHECK_FALSE(ordering.order(4, pairs.data(), pairs.size(), old_of.data()));
  CHECK_FALSE(ordering.order(5, pairs.data(), 3, old_of.data()));
  CHECK(old_of[0] == -1);
  CHECK(ordering.order(4, pairs.data(), 3, old_of.data()));
}

TEST_CASE("block LDL': factor size equals brute-force elimination; beyond capacity is refused") {
  Random random(5);
  for (int trial = 0; trial < 6; ++trial) {
    const auto n = static_cast<std::int32_t>(40 + 60 * trial);
    const std::vector<std::uint64_t> pairs = random_pattern(random, n, 8 * trial + 3, trial % 2);
    std::vector<std::int32_t> old_of(static_cast<std::size_t>(n));
    BlockOrdering ordering;
    ordering.reserve(static_cast<std::size_t>(n), pairs.size());
    REQUIRE(ordering.order(n, pairs.data(), pairs.size(), old_of.data()));
    const std::size_t expected = brute_force_fill(n, pairs, old_of);
    INFO("n = " << n << ", pairs = " << pairs.size() << ", expected fill " << expected);
    BlockLdlt ldlt;
    ldlt.reserve(static_cast<std::size_t>(n), pairs.size(), expected);
    CHECK(ldlt.analyze(n, pairs) == AnalyzeResult::ok);
    CHECK(ldlt.factor_blocks() == expected);
    // One block less: refused, and the needed size is reported.
    BlockLdlt tight;
    tight.reserve(static_cast<std::size_t>(n), pairs.size(), expected - 1);
    CHECK(tight.analyze(n, pairs) == AnalyzeResult::capacity_reached);
    CHECK(tight.factor_blocks() == expected);
    // More blocks or pairs than reserved.
    CHECK(tight.analyze(n + 1, pairs) == AnalyzeResult::capacity_reached);
  }
}

TEST_CASE("optimiser: a factor beyond max_factor_blocks is capacity_reached, poses unchanged") {
  // 5 x 5 square driven 4 times: each revisit closes a loop and fills the factor in.
  test::SyntheticGraph s = test::heading_noise_loop(80, 0.03);
  OptimizerOptions o = test::options_for_capacity(s.graph);
  // What the full graph needs, measured on a roomy optimiser.
  Optimizer roomy;
  REQUIRE(roomy.reserve(o));
  REQUIRE(roomy.prepare(s.graph));
  const std::size_t needed = roomy.factor_blocks();
  // Odometry alone: a chain, n - 2 blocks (the anchor is not a variable).
  CHECK(needed > s.graph.node_count() - 2);
  CHECK(roomy.factor_block_capacity() == kFactorBlocksPerNode * o.max_nodes);

  o.max_factor_blocks = needed - 1;
  Optimizer tight;
  REQUIRE(tight.reserve(o));
  CHECK(tight.factor_block_capacity() == needed - 1);
  OptimizerOptions roomy_options = o;
  roomy_options.max_factor_blocks = 0;
  CHECK(Optimizer::bytes_required(o) < Optimizer::bytes_required(roomy_options));
  std::vector<Pose2> before;
  for (std::size_t i = 0; i < s.graph.node_count(); ++i) before.push_back(s.graph.pose(i));
  const StepReport r = tight.step(s.graph, 5);
  CHECK(r.state == OptimizerState::capacity_reached);
  CHECK(r.factorizations == 0);
  CHECK(tight.state() == OptimizerState::capacity_reached);
  CHECK(std::string(to_string(r.state)) == "capacity_reached");
  CHECK(tight.last_error().find("max_factor_blocks is " + std::to_string(needed - 1)) !=
        std::string::npos);
  CHECK(tight.last_error().find("needs " + std::to_string(needed)) != std::string::npos);
  for (std::size_t i = 0; i < s.graph.node_count(); ++i) {
    CHECK(s.graph.pose(i).x == before[i].x);
    CHECK(s.graph.pose(i).y == before[i].y);
    CHECK(s.graph.pose(i).yaw == before[i].yaw);
  }
  // Still refused on the next call, and by prepare() with the same message.
  CHECK(tight.step(s.graph, 1).state == OptimizerState::capacity_reached);
  const Status prepared = tight.prepare(s.graph);
  REQUIRE_FALSE(prepared);
  CHECK(prepared.message().find("max_factor_blocks") != std::string::npos);
  // Exactly the needed capacity suffices and gives the same optimum as the roomy optimiser.
  o.max_factor_blocks = needed;
  Optimizer exact;
  REQUIRE(exact.reserve(o));
  PoseGraph a = test::copy_of(s.graph);
  PoseGraph b = test::copy_of(s.graph);
  REQUIRE(exact.optimize(a, 100).state == OptimizerState::converged);
  REQUIRE(roomy.optimize(b, 100).state == OptimizerState::converged);
  for (std::size_t i = 0; i < a.node_count(); ++i) {
    CHECK(a.pose(i).x == b.pose(i).x);
    CHECK(a.pose(i).yaw == b.pose(i).yaw);
  }
  // Node and edge capacities are capacity_reached too.
  OptimizerOptions small = o;
  small.max_nodes = 10;
  Optimizer too_small;
  REQUIRE(too_small.reserve(small));
  CHECK(too_small.step(s.graph, 1).state == OptimizerState::capacity_reached);
  CHECK(too_small.last_error().find("capacity is 10 nodes") != std::string::npos);
}
