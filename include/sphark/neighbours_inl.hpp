// sphark/neighbours_inl.hpp — inline parts of the k-d tree (included by neighbours.hpp):
// the point-to-node distance bound used for pruning and the templated radius search
// ForEachWithin. See src/neighbours/kdtree.cpp for the build and the other queries.
#pragma once

#include <algorithm>
#include <bit>
#include <cstdint>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace sphark {

// SSE2 is part of x86-64, so the vector paths need no compiler flags; other targets use the
// scalar forms, which compute the same values. (The scalar compiler output has branches here:
// under the default -ftrapping-math GCC will not turn these floating-point selects into masks.)
#if defined(__SSE2__)
#define SPHARK_NEIGHBOURS_SSE2 1
#endif

// --- Point-to-node bound --------------------------------------------------------------------
// Per axis, with b = lo - q and a = q - hi: the gap is 0 if q is inside [lo, hi], b below it,
// a above it; on a periodic axis the gap going around the box, a + len below and b + len above,
// is taken when smaller. These are the subtractions Box::delta performs, so by the monotonicity
// of rounding the gap never exceeds the computed |delta(q, p)| of a point p of the node, and
// the squared sum never exceeds the computed distance2: pruning with it is exact in floating
// point, not just approximately right.
//   Branch-free: g = max(min(b, a + len), min(a, b + len), 0). When q is below, a < 0, so the
// second term is negative and the first is the gap; vice versa above; inside, both are <= 0.
// On an open axis period_ is +inf, so the way around never wins.
template <int D>
inline double KdTree::NodeDistance2T(const Node &nd, const double *q) const {
#if SPHARK_NEIGHBOURS_SSE2
  __m128d s = _mm_setzero_pd();
  for (int k = 0; k < D; ++k) {
    const __m128d qk = _mm_set_sd(q[k]), len = _mm_set_sd(period_[k]);
    const __m128d b = _mm_sub_sd(_mm_set_sd(nd.lo[k]), qk), a = _mm_sub_sd(qk, _mm_set_sd(nd.hi[k]));
    __m128d g = _mm_max_sd(_mm_min_sd(b, _mm_add_sd(a, len)), _mm_min_sd(a, _mm_add_sd(b, len)));
    g = _mm_max_sd(g, _mm_setzero_pd());
    s = _mm_add_sd(s, _mm_mul_sd(g, g));
  }
  return _mm_cvtsd_f64(s);
#else
  double s = 0;
  for (int k = 0; k < D; ++k) {
    const double b = nd.lo[k] - q[k], a = q[k] - nd.hi[k];
    const double u = std::min(b, a + period_[k]), v = std::min(a, b + period_[k]);
    const double g = std::max(std::max(u, v), 0.0);
    s += g * g;
  }
  return s;
#endif
}

// The bounds of both children of a node at once, one per SSE2 lane, from the child boxes the
// parent keeps (the same expressions as NodeDistance2T).
template <int D>
inline void KdTree::ChildBounds2T(const Node &parent, const double *q, double *bl, double *br) const {
#if SPHARK_NEIGHBOURS_SSE2
  __m128d s = _mm_setzero_pd();
  for (int k = 0; k < D; ++k) {
    const __m128d qk = _mm_set1_pd(q[k]), len = _mm_load_pd(period2_[k]);
    const __m128d b = _mm_sub_pd(_mm_load_pd(parent.child_lo[k]), qk);
    const __m128d a = _mm_sub_pd(qk, _mm_load_pd(parent.child_hi[k]));
    __m128d g = _mm_max_pd(_mm_min_pd(b, _mm_add_pd(a, len)), _mm_min_pd(a, _mm_add_pd(b, len)));
    g = _mm_max_pd(g, _mm_setzero_pd());
    s = _mm_add_pd(s, _mm_mul_pd(g, g));
  }
  *bl = _mm_cvtsd_f64(s);
  *br = _mm_cvtsd_f64(_mm_unpackhi_pd(s, s));
#else
  double s[2] = {0, 0};
  for (int c = 0; c < 2; ++c)
    for (int k = 0; k < D; ++k) {
      const double b = parent.child_lo[k][c] - q[k], a = q[k] - parent.child_hi[k][c];
      const double u = std::min(b, a + period_[k]), v = std::min(a, b + period_[k]);
      const double g = std::max(std::max(u, v), 0.0);
      s[c] += g * g;
    }
  *bl = s[0];
  *br = s[1];
#endif
}

inline double KdTree::NodeDistance2(const Node &nd, const double *q) const {
  switch (dim_) {
    case 1: return NodeDistance2T<1>(nd, q);
    case 2: return NodeDistance2T<2>(nd, q);
    default: return NodeDistance2T<3>(nd, q);
  }
}

// --- Point-to-point distance ----------------------------------------------------------------
// Box::distance2(q, p) for all points p of a leaf at once, coordinates stored by axis, two points
// per SSE2 register: identical operations in identical order (s = 0, s += d0*d0, s += d1*d1, ...),
// hence identical results bit for bit (the tests compare against Box::distance2). Box::delta's
// branches become masks: d -= (d > len/2 ? len : 0), then d += (d < -len/2 ? len : 0); adding
// or subtracting 0 changes nothing but the sign of a zero, and d - len >= -len/2 when d > len/2,
// so the second cannot undo the first. On an open axis half_ is +inf and the masks are empty.
//   Most leaves lie within half a period of q on every axis: by monotonicity of rounding every
// computed d = q - x is then within [q - hi, q - lo] and inside [-len/2, len/2], no mask can
// fire, and the masks are skipped (Wrap = false) with the same result.
template <int D, bool Wrap>
inline void KdTree::LeafDistance2W(const double *q, PetscInt begin, PetscInt end, double *d2) const {
  const PetscInt count = end - begin;
#if SPHARK_NEIGHBOURS_SSE2
  const double *x[D];
  __m128d qk[D], hk[D], mhk[D], lk[D];
  for (int k = 0; k < D; ++k) {
    x[k] = pts_.data() + (size_t)k * n_ + begin;
    qk[k] = _mm_set1_pd(q[k]);
    if constexpr (Wrap) {
      hk[k] = _mm_load_pd(half2_[k]);
      mhk[k] = _mm_load_pd(mhalf2_[k]);
      lk[k] = _mm_load_pd(period2_[k]);
    }
  }
  // Whole pairs: an odd leaf also computes the point after it (pts_ is padded at the end) into
  // d2[count], which callers ignore. A trip count that depends on count / 2 only is better
  // predicted, as leaf sizes alternate between two neighbouring values.
  for (PetscInt i = 0; i < count; i += 2) {
    __m128d s = _mm_setzero_pd();
    for (int k = 0; k < D; ++k) {
      __m128d d = _mm_sub_pd(qk[k], _mm_loadu_pd(x[k] + i));
      if constexpr (Wrap) {
        d = _mm_sub_pd(d, _mm_and_pd(_mm_cmpgt_pd(d, hk[k]), lk[k]));
        d = _mm_add_pd(d, _mm_and_pd(_mm_cmplt_pd(d, mhk[k]), lk[k]));
      }
      s = _mm_add_pd(s, _mm_mul_pd(d, d));
    }
    _mm_storeu_pd(d2 + i, s);
  }
#else
  for (PetscInt i = 0; i < count; ++i) {
    double s = 0;
    for (int k = 0; k < D; ++k) {
      const double d = box_.delta(k, q[k], pts_[(size_t)k * n_ + begin + i]);
      s += d * d;
    }
    d2[i] = s;
  }
#endif
}

template <int D>
inline void KdTree::LeafDistance2T(const Node &leaf, const double *q, double *d2) const {
  bool wrap = false;
  for (int k = 0; k < D; ++k) wrap |= (q[k] - leaf.lo[k] > half_[k]) | (q[k] - leaf.hi[k] < -half_[k]);
  if (wrap)
    LeafDistance2W<D, true>(q, leaf.begin, leaf.end, d2);
  else
    LeafDistance2W<D, false>(q, leaf.begin, leaf.end, d2);
}

// Bit i set iff d2[i] <= limit, for i < count <= 64 (the candidates of a leaf; d2 as written
// by LeafDistance2T).
inline uint64_t KdTree::AtMost(const double *d2, PetscInt count, double limit) {
  uint64_t bits = 0;
#if SPHARK_NEIGHBOURS_SSE2
  const __m128d lim = _mm_set1_pd(limit);
  for (PetscInt i = 0; i < count; i += 2)  // d2 holds whole pairs (LeafDistance2T)
    bits |= (uint64_t)_mm_movemask_pd(_mm_cmple_pd(_mm_loadu_pd(d2 + i), lim)) << i;
  if (count < 64) bits &= ((uint64_t)1 << count) - 1;
#else
  for (PetscInt i = 0; i < count; ++i) bits |= (uint64_t)(d2[i] <= limit) << i;
#endif
  return bits;
}

// Bit i set iff d2[i] < limit.
inline uint64_t KdTree::Below(const double *d2, PetscInt count, double limit) {
  uint64_t bits = 0;
#if SPHARK_NEIGHBOURS_SSE2
  const __m128d lim = _mm_set1_pd(limit);
  for (PetscInt i = 0; i < count; i += 2)  // d2 holds whole pairs (LeafDistance2T)
    bits |= (uint64_t)_mm_movemask_pd(_mm_cmplt_pd(_mm_loadu_pd(d2 + i), lim)) << i;
  if (count < 64) bits &= ((uint64_t)1 << count) - 1;
#else
  for (PetscInt i = 0; i < count; ++i) bits |= (uint64_t)(d2[i] < limit) << i;
#endif
  return bits;
}

// --- Radius search ---------------------------------------------------------------------------
// Depth-first over an explicit stack; a node is skipped when its bound is >= r2max or keep
// refuses it. For each leaf reached, leaf(node, d2, bits) gets the squared distances of its
// points and the mask of those with d2 < r2max.
template <int D, class Keep, class Leaf>
void KdTree::WalkWithinIfT(const double *q, double r2max, Keep &keep, Leaf &&leaf) const {
  const Node *nodes = nodes_.data();
  PetscInt stack[kStackSize];
  int top = 0;
  if (NodeDistance2T<D>(nodes[0], q) < r2max && keep((PetscInt)0)) stack[top++] = 0;
  while (top > 0) {
    const Node &nd = nodes[stack[--top]];
    if (nd.left < 0) {
      double d2[kLeafSize + 1];
      LeafDistance2T<D>(nd, q, d2);
      const uint64_t bits = Below(d2, nd.end - nd.begin, r2max);
      if (bits) leaf(nd, d2, bits);
      continue;
    }
    double bl, br;
    ChildBounds2T<D>(nd, q, &bl, &br);
    stack[top] = nd.right;
    top += br < r2max && keep(nd.right);
    stack[top] = nd.left;
    top += bl < r2max && keep(nd.left);
  }
}

template <int D, class Keep, class Visit>
void KdTree::ForEachWithinT(const double *q, double r2max, Keep &keep, Visit &visit) const {
  const PetscInt *perm = perm_.data();
  WalkWithinIfT<D>(q, r2max, keep, [&](const Node &nd, const double *d2, uint64_t bits) {
    for (; bits; bits &= bits - 1) {
      const int i = std::countr_zero(bits);
      visit(perm[nd.begin + i], d2[i]);
    }
  });
}

// Visits every j with distance2(q, x_j) < radius * radius. q is wrapped into the box on
// periodic axes first. On a periodic axis radius should be <= len / 2 (not checked here: this
// call returns nothing; WithinAll checks it).
template <class Visit>
void KdTree::ForEachWithin(const double *q, double radius, Visit &&visit) const {
  ForEachWithinIf(q, radius, [](PetscInt) { return true; }, visit);
}

template <class Keep, class Visit>
void KdTree::ForEachWithinIf(const double *q, double radius, Keep &&keep, Visit &&visit) const {
  if (n_ < 1 || !(radius > 0)) return;
  double qw[3] = {0, 0, 0};
  for (int k = 0; k < dim_; ++k) qw[k] = box_.wrap(k, q[k]);
  const double r2max = radius * radius;
  switch (dim_) {
    case 1: ForEachWithinT<1>(qw, r2max, keep, visit); break;
    case 2: ForEachWithinT<2>(qw, r2max, keep, visit); break;
    default: ForEachWithinT<3>(qw, r2max, keep, visit); break;
  }
}

}  // namespace sphark
