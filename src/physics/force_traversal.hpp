// The pair traversal of the SPH force-type passes, written once for every scheme
// (src/physics/schemes/<scheme>/ hold the pair functions it runs):
//
//   CanonicalPairs  reduces particle a's Verlet list to its pairs, in the order of the list (by
//                   index): b != a inside either support, r_ab < h_a or r_ab < h_b (the kernel's
//                   own test q < 1), padded to whole lane blocks with a itself at a distance
//                   beyond every support (terms that are exact zeros). Any list that covers the
//                   supports gives the same sequence, so F does not depend on the Verlet skin.
//   ForEachPairLane runs a pair function over that sequence, term c into lane c mod kLanes
//                   (src/physics/lane_sums.hpp): a vectorised loop whose sums depend on the
//                   sequence alone.
//   ForEachGather   the gather set of a (0 < r_ab < h_a) in list order, one term at a time, for
//                   the per-particle estimates (velocity gradients, switches) whose sums are
//                   added in index order.
#pragma once

#include <petscsys.h>

#include <cmath>
#include <cstddef>

#include "physics/hydro_geometry.hpp"
#include "physics/lane_sums.hpp"

namespace sphark {

// The pairs of a among list[0..len) at distances r[0..len) into pb, pr (room for
// LanePadded(len)); returns their number rounded up to whole lane blocks.
SPHARK_INLINE size_t CanonicalPairs(PetscInt a, const PetscInt *list, const double *r, size_t len,
                             const double *inv_h, PetscInt *pb, double *pr) {
  const double ih_a = inv_h[a];
  size_t m = 0;
  // Blocks of kBlock entries: the tests in a vectorised loop, then a branch-free compaction.
  constexpr size_t kBlock = 64;
  for (size_t c0 = 0; c0 < len; c0 += kBlock) {
    const size_t nb = len - c0 < kBlock ? len - c0 : kBlock;
    const PetscInt *lb = list + c0;
    const double *rb = r + c0;
    unsigned char keep[kBlock];
#pragma omp simd
    for (size_t c = 0; c < nb; ++c)
      keep[c] = (rb[c] > 0) & ((rb[c] * ih_a < 1.0) | (rb[c] * inv_h[lb[c]] < 1.0));
    for (size_t c = 0; c < nb; ++c) {
      pb[m] = lb[c];
      pr[m] = rb[c];
      m += keep[c];
    }
  }
  // Padding to whole lane blocks: a with itself at a distance beyond the support, whose terms
  // are all exact zeros.
  for (const size_t pairs = m; m < LanePadded(pairs); ++m) {
    pb[m] = a;
    pr[m] = 1e300;
  }
  return m;
}

// term(l, b, dx0, dx1, dx2, r) for the pairs pb[0..m), pr[0..m) of a (m whole lane blocks), in
// lane l = c mod kLanes; dx = x_a - x_b by minimum image (MinimumImage::Delta's operations), 0
// on the axes beyond D.
template <int D, class Term>
SPHARK_INLINE void ForEachPairLane(const MinimumImage &mi, const double *__restrict xw, PetscInt a,
                            const PetscInt *__restrict pb, const double *__restrict pr, size_t m,
                            Term &&term) {
  const double xa0 = xw[3 * (size_t)a], xa1 = xw[3 * (size_t)a + 1], xa2 = xw[3 * (size_t)a + 2];
  const double len0 = mi.len[0], len1 = mi.len[1], len2 = mi.len[2];
  const double half0 = mi.half[0], half1 = mi.half[1], half2 = mi.half[2];
  for (size_t blk = 0; blk < m; blk += kLanes) {
#pragma omp simd
    for (int l = 0; l < kLanes; ++l) {
      const size_t c = blk + l;
      const size_t b = (size_t)pb[c];
      double dx0 = xa0 - xw[3 * b], dx1 = 0, dx2 = 0;
      if (std::fabs(dx0) > half0) dx0 -= std::copysign(len0, dx0);
      if constexpr (D > 1) {
        dx1 = xa1 - xw[3 * b + 1];
        if (std::fabs(dx1) > half1) dx1 -= std::copysign(len1, dx1);
      }
      if constexpr (D > 2) {
        dx2 = xa2 - xw[3 * b + 2];
        if (std::fabs(dx2) > half2) dx2 -= std::copysign(len2, dx2);
      }
      term(l, b, dx0, dx1, dx2, pr[c]);
    }
  }
}

// term(b, q, r, dx) for the gather set of a (0 < r_ab, q = r_ab / h_a... as r * inv_h_a < 1), in
// list order; dx = x_a - x_b by minimum image (3 values, 0 beyond D).
template <int D, class Term>
inline void ForEachGather(const MinimumImage &mi, const double *xw, PetscInt a, double inv_h_a,
                          const PetscInt *list, const double *r, size_t len, Term &&term) {
  const double *xa = &xw[3 * (size_t)a];
  for (size_t c = 0; c < len; ++c) {
    const double q = r[c] * inv_h_a;
    if (!(r[c] > 0 && q < 1.0)) continue;
    const PetscInt b = list[c];
    double dx[3] = {0, 0, 0};
    for (int k = 0; k < D; ++k) dx[k] = mi.Delta(k, xa[k], xw[3 * (size_t)b + k]);
    term(b, q, r[c], dx);
  }
}

}  // namespace sphark
