// Pair geometry for the SPH traversal: minimum-image separations and distances from one
// particle to a list of others, as loops that vectorise where the target has gathers (AVX2,
// AVX-512) and stay cheap scalar code where it does not (SSE2); the same values as Box::delta
// and Box::distance2, bit for bit.
#pragma once

#include <petscsys.h>

#include <cmath>
#include <cstddef>
#include <limits>

#include "sphark/neighbours.hpp"
#include "util/target_clones.hpp"

namespace sphark {

// Box::delta's constants per axis: the period, and half of it (+inf on an open axis, where the
// minimum-image corrections never fire).
struct MinimumImage {
  double len[3], half[3];
  explicit MinimumImage(const Box &box) {
    for (int k = 0; k < 3; ++k) {
      const bool p = k < box.dim && box.periodic[k];
      len[k] = p ? box.len[k] : 0.0;
      half[k] = p ? 0.5 * box.len[k] : std::numeric_limits<double>::infinity();
    }
  }
  // a - b along axis k, as Box::delta (inputs inside the box): beyond half a period, one period
  // towards zero (copysign: the same result as Box::delta's two cases, bit for bit). A loop
  // over it vectorises (with -fno-trapping-math, the select becomes a mask); in scalar code
  // the branch is almost always predicted: only particles near a periodic face ever take it.
  double Delta(int k, double a, double b) const {
    double d = a - b;
    if (std::fabs(d) > half[k]) d -= std::copysign(len[k], d);
    return d;
  }
};

// r[c] = |x_a - x_list[c]| (minimum image) for c < n; positions 3 per particle.
template <int D>
SPHARK_INLINE void ListDistancesT(const Box &box, const double *xa, const double *x, const PetscInt *list,
                           size_t n, double *r) {
  const MinimumImage mi(box);
  const double a0 = xa[0], a1 = D > 1 ? xa[1] : 0, a2 = D > 2 ? xa[2] : 0;
#pragma omp simd
  for (size_t c = 0; c < n; ++c) {
    const size_t j = 3 * (size_t)list[c];
    double s = 0;
    const double d0 = mi.Delta(0, a0, x[j]);
    s += d0 * d0;
    if constexpr (D > 1) {
      const double d1 = mi.Delta(1, a1, x[j + 1]);
      s += d1 * d1;
    }
    if constexpr (D > 2) {
      const double d2 = mi.Delta(2, a2, x[j + 2]);
      s += d2 * d2;
    }
    r[c] = std::sqrt(s);
  }
}

inline void ListDistances(const Box &box, const double *xa, const double *x, const PetscInt *list,
                          size_t n, double *r) {
  switch (box.dim) {
    case 1: ListDistancesT<1>(box, xa, x, list, n, r); break;
    case 2: ListDistancesT<2>(box, xa, x, list, n, r); break;
    default: ListDistancesT<3>(box, xa, x, list, n, r); break;
  }
}

}  // namespace sphark
