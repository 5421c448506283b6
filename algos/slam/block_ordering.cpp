// This Source Code Form is subject to the terms of the Mozilla Public License, v. 2.0. If a copy
// of the MPL was not distributed with this file, You can obtain one at http://mozilla.org/MPL/2.0/.
//
// Derived from Eigen's Eigen/src/OrderingMethods/Amd.h (Copyright (C) 2010 Gael Guennebaud),
// itself adapted from CSparse's cs_amd (Copyright (c) 2006, Timothy A. Davis; distributed as part
// of Eigen under the MPL 2.0 by license with its author). Changes: the pattern is built here from
// the block pairs, and every array lives in storage reserved by BlockOrdering::reserve().
#include "algos/slam/block_ordering.hpp"

#include <algorithm>
#include <cmath>

namespace sae::algos::slam {

namespace {

using Index = std::int32_t;

inline Index flip(Index i) { return -i - 2; }

// Resets the marks of w once `mark` would overflow; afterwards w[0..n-1] < mark.
Index clear_marks(Index mark, Index lemax, Index* w, Index n) {
  if (mark < 2 || (mark + lemax < 0)) {
    for (Index k = 0; k < n; ++k) {
      if (w[k] != 0) w[k] = 1;
    }
    mark = 2;
  }
  return mark;
}

// Depth-first postorder of the tree rooted at j (children lists head/next), from position k.
Index tree_postorder(Index j, Index k, Index* head, const Index* next, Index* post, Index* stack) {
  Index top = 0;
  stack[0] = j;
  while (top >= 0) {
    const Index p = stack[top];
    const Index i = head[p];
    if (i == -1) {
      --top;
      post[k++] = p;
    } else {
      head[p] = next[i];
      stack[++top] = i;
    }
  }
  return k;
}

std::size_t pattern_entries(std::size_t blocks, std::size_t pairs) { return 2 * pairs + blocks; }

std::size_t elbow_entries(std::size_t blocks, std::size_t pairs) {
  const std::size_t cnz = pattern_entries(blocks, pairs);
  return cnz + cnz / 5 + 2 * blocks;
}

}  // namespace

std::size_t BlockOrdering::bytes_required(std::size_t max_blocks, std::size_t max_pairs) {
  return sizeof(std::int32_t) * ((max_blocks + 1) + elbow_entries(max_blocks, max_pairs) +
                                 8 * (max_blocks + 1) + (max_blocks + 1));
}

void BlockOrdering::reserve(std::size_t max_blocks, std::size_t max_pairs) {
  max_blocks_ = max_blocks;
  max_pairs_ = max_pairs;
  column_start_.assign(max_blocks + 1, 0);
  adjacency_.assign(elbow_entries(max_blocks, max_pairs), 0);
  work_.assign(8 * (max_blocks + 1), 0);
  order_.assign(max_blocks + 1, 0);
}

bool BlockOrdering::order(std::int32_t blocks, const std::uint64_t* pairs, std::size_t pair_count,
                          std::int32_t* old_of) {
  if (blocks < 0 || static_cast<std::size_t>(blocks) > max_blocks_ || pair_count > max_pairs_) {
    return false;
  }
  const Index n = blocks;
  if (n == 0) return true;
  const auto un = static_cast<std::size_t>(n);
  Index* Cp = column_start_.data();
  Index* Ci = adjacency_.data();
  Index* len = work_.data();
  Index* nv = len + (un + 1);
  Index* next = len + 2 * (un + 1);
  Index* head = len + 3 * (un + 1);
  Index* elen = len + 4 * (un + 1);
  Index* degree = len + 5 * (un + 1);
  Index* w = len + 6 * (un + 1);
  Index* hhead = len + 7 * (un + 1);
  Index* last = order_.data();

  // Symmetric pattern with the diagonal, rows ascending in each column (what setFromTriplets
  // gives Eigen): column c = [pairs (c, lo) | c | pairs (hi, c)]; both parts arrive sorted.
  for (Index k = 0; k < n; ++k) len[k] = 1;
  for (std::size_t p = 0; p < pair_count; ++p) {
    ++len[static_cast<std::size_t>(pairs[p] >> 32)];
    ++len[static_cast<std::size_t>(pairs[p] & 0xffffffffu)];
  }
  Cp[0] = 0;
  for (Index k = 0; k < n; ++k) Cp[k + 1] = Cp[k] + len[k];
  // next: fill position of the upper part; head: of the lower part (both scratch here).
  for (Index k = 0; k < n; ++k) head[k] = Cp[k];
  for (std::size_t p = 0; p < pair_count; ++p) {
    const auto hi = static_cast<Index>(pairs[p] >> 32);
    Ci[head[hi]++] = static_cast<Index>(pairs[p] & 0xffffffffu);
  }
  for (Index k = 0; k < n; ++k) {
    Ci[head[k]] = k;
    next[k] = head[k] + 1;
  }
  for (std::size_t p = 0; p < pair_count; ++p) {
    const auto lo = static_cast<Index>(pairs[p] & 0xffffffffu);
    Ci[next[lo]++] = static_cast<Index>(pairs[p] >> 32);
  }
  Index cnz = Cp[n];
  const Index nzmax = static_cast<Index>(elbow_entries(un, pair_count));

  Index d, dk, dext, lemax = 0, e, elenk, eln, i, j, k, k1, k2, k3, jlast, ln, mindeg = 0, nvi, nvj,
                     nvk, mark, wnvi, ok, nel = 0, p, p1, p2, p3, p4, pj, pk, pk1, pk2, pn, q, h;
  Index dense = std::max<Index>(16, static_cast<Index>(10 * std::sqrt(static_cast<double>(n))));
  dense = std::min<Index>(n - 2, dense);

  for (k = 0; k < n; ++k) len[k] = Cp[k + 1] - Cp[k];
  len[n] = 0;
  for (i = 0; i <= n; ++i) {
    head[i] = -1;
    last[i] = -1;
    next[i] = -1;
    hhead[i] = -1;
    nv[i] = 1;
    w[i] = 1;
    elen[i] = 0;
    degree[i] = len[i];
  }
  mark = clear_marks(0, 0, w, n);

  // Degree lists. Every column holds its diagonal here.
  for (i = 0; i < n; ++i) {
    d = degree[i];
    if (d == 1) {  // no neighbour: an element already
      elen[i] = -2;
      ++nel;
      Cp[i] = -1;
      w[i] = 0;
    } else if (d > dense) {  // dense: ordered last, absorbed into the dummy element n
      nv[i] = 0;
      elen[i] = -1;
      ++nel;
      Cp[i] = flip(n);
      ++nv[n];
    } else {
      if (head[d] != -1) last[head[d]] = i;
      next[i] = head[d];
      head[d] = i;
    }
  }
  elen[n] = -2;
  Cp[n] = -1;
  w[n] = 0;

  while (nel < n) {
    // Node of minimum approximate degree.
    for (k = -1; mindeg < n && (k = head[mindeg]) == -1; ++mindeg) {
    }
    if (next[k] != -1) last[next[k]] = -1;
    head[mindeg] = next[k];
    elenk = elen[k];
    nvk = nv[k];
    nel += nvk;

    // Garbage collection (compacts the live objects to the front of Ci).
    if (elenk > 0 && cnz + mindeg >= nzmax) {
      for (j = 0; j < n; ++j) {
        if ((p = Cp[j]) >= 0) {
          Cp[j] = Ci[p];
          Ci[p] = flip(j);
        }
      }
      for (q = 0, p = 0; p < cnz;) {
        if ((j = flip(Ci[p++])) >= 0) {
          Ci[q] = Cp[j];
          Cp[j] = q++;
          for (k3 = 0; k3 < len[j] - 1; ++k3) Ci[q++] = Ci[p++];
        }
      }
      cnz = q;
    }

    // New element Lk.
    dk = 0;
    nv[k] = -nvk;
    p = Cp[k];
    pk1 = (elenk == 0) ? p : cnz;
    pk2 = pk1;
    for (k1 = 1; k1 <= elenk + 1; ++k1) {
      if (k1 > elenk) {
        e = k;
        pj = p;
        ln = len[k] - elenk;
      } else {
        e = Ci[p++];
        pj = Cp[e];
        ln = len[e];
      }
      for (k2 = 1; k2 <= ln; ++k2) {
        i = Ci[pj++];
        if ((nvi = nv[i]) <= 0) continue;
        dk += nvi;
        nv[i] = -nvi;
        Ci[pk2++] = i;
        if (next[i] != -1) last[next[i]] = last[i];
        if (last[i] != -1) {
          next[last[i]] = next[i];
        } else {
          head[degree[i]] = next[i];
        }
      }
      if (e != k) {
        Cp[e] = flip(k);
        w[e] = 0;
      }
    }
    if (elenk != 0) cnz = pk2;
    degree[k] = dk;
    Cp[k] = pk1;
    len[k] = pk2 - pk1;
    elen[k] = -2;

    // Set differences |Le \ Lk|.
    mark = clear_marks(mark, lemax, w, n);
    for (pk = pk1; pk < pk2; ++pk) {
      i = Ci[pk];
      if ((eln = elen[i]) <= 0) continue;
      nvi = -nv[i];
      wnvi = mark - nvi;
      for (p = Cp[i]; p <= Cp[i] + eln - 1; ++p) {
        e = Ci[p];
        if (w[e] >= mark) {
          w[e] -= nvi;
        } else if (w[e] != 0) {
          w[e] = degree[e] + wnvi;
        }
      }
    }

    // Degree update.
    for (pk = pk1; pk < pk2; ++pk) {
      i = Ci[pk];
      p1 = Cp[i];
      p2 = p1 + elen[i] - 1;
      pn = p1;
      for (h = 0, d = 0, p = p1; p <= p2; ++p) {
        e = Ci[p];
        if (w[e] != 0) {
          dext = w[e] - mark;
          if (dext > 0) {
            d += dext;
            Ci[pn++] = e;
            h += e;
          } else {
            Cp[e] = flip(k);  // aggressive absorption
            w[e] = 0;
          }
        }
      }
      elen[i] = pn - p1 + 1;
      p3 = pn;
      p4 = p1 + len[i];
      for (p = p2 + 1; p < p4; ++p) {
        j = Ci[p];
        if ((nvj = nv[j]) <= 0) continue;
        d += nvj;
        Ci[pn++] = j;
        h += j;
      }
      if (d == 0) {  // mass elimination
        Cp[i] = flip(k);
        nvi = -nv[i];
        dk -= nvi;
        nvk += nvi;
        nel += nvi;
        nv[i] = 0;
        elen[i] = -1;
      } else {
        degree[i] = std::min<Index>(degree[i], d);
        Ci[pn] = Ci[p3];
        Ci[p3] = Ci[p1];
        Ci[p1] = k;
        len[i] = pn - p1 + 1;
        h %= n;
        next[i] = hhead[h];
        hhead[h] = i;
        last[i] = h;
      }
    }
    degree[k] = dk;
    lemax = std::max<Index>(lemax, dk);
    mark = clear_marks(mark + lemax, lemax, w, n);

    // Supernode detection: nodes with identical adjacency merge.
    for (pk = pk1; pk < pk2; ++pk) {
      i = Ci[pk];
      if (nv[i] >= 0) continue;
      h = last[i];
      i = hhead[h];
      hhead[h] = -1;
      for (; i != -1 && next[i] != -1; i = next[i], ++mark) {
        ln = len[i];
        eln = elen[i];
        for (p = Cp[i] + 1; p <= Cp[i] + ln - 1; ++p) w[Ci[p]] = mark;
        jlast = i;
        for (j = next[i]; j != -1;) {
          ok = (len[j] == ln) && (elen[j] == eln);
          for (p = Cp[j] + 1; ok && p <= Cp[j] + ln - 1; ++p) {
            if (w[Ci[p]] != mark) ok = 0;
          }
          if (ok) {
            Cp[j] = flip(i);
            nv[i] += nv[j];
            nv[j] = 0;
            elen[j] = -1;
            j = next[j];
            next[jlast] = j;
          } else {
            jlast = j;
            j = next[j];
          }
        }
      }
    }

    // Finalise Lk and put its nodes back into the degree lists.
    for (p = pk1, pk = pk1; pk < pk2; ++pk) {
      i = Ci[pk];
      if ((nvi = -nv[i]) <= 0) continue;
      nv[i] = nvi;
      d = degree[i] + dk - nvi;
      d = std::min<Index>(d, n - nel - nvi);
      if (head[d] != -1) last[head[d]] = i;
      next[i] = head[d];
      last[i] = -1;
      head[d] = i;
      mindeg = std::min<Index>(mindeg, d);
      degree[i] = d;
      Ci[p++] = i;
    }
    nv[k] = nvk;
    if ((len[k] = p - pk1) == 0) {
      Cp[k] = -1;
      w[k] = 0;
    }
    if (elenk != 0) cnz = p;
  }

  // Postorder of the assembly tree.
  for (i = 0; i < n; ++i) Cp[i] = flip(Cp[i]);
  for (j = 0; j <= n; ++j) head[j] = -1;
  for (j = n; j >= 0; --j) {
    if (nv[j] > 0) continue;
    next[j] = head[Cp[j]];
    head[Cp[j]] = j;
  }
  for (e = n; e >= 0; --e) {
    if (nv[e] <= 0) continue;
    if (Cp[e] != -1) {
      next[e] = head[Cp[e]];
      head[Cp[e]] = e;
    }
  }
  Index* post = order_.data();
  for (k = 0, i = 0; i <= n; ++i) {
    if (Cp[i] == -1) k = tree_postorder(i, k, head, next, post, w);
  }
  // The dummy element n is the last root, so post[0..n-1] is a permutation of the blocks.
  std::copy(post, post + n, old_of);
  return true;
}

}  // namespace sae::algos::slam
