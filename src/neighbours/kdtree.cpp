// src/neighbours/kdtree.cpp — a static k-d tree for SPH neighbour search in open or periodic
// boxes, 1-3 D: build, k-nearest-neighbour and fixed-radius queries.
//
// The tree is Bentley's (J. L. Bentley, "Multidimensional binary search trees used for
// associative searching", CACM 18(9), 1975), built by nth_element median splits on the widest
// axis of each node's bounding box; the k-nearest search is the branch-and-bound of Friedman,
// Bentley & Finkel ("An algorithm for finding best matches in logarithmic expected time", ACM
// TOMS 3(3), 1977), nearer child first, with the k best so far in a bounded sorted array.
//
// Exactness: every point-to-point distance is Box::distance2 (LeafDistance2T performs the same
// operations), and the node bound NodeDistance2T is a floating-point lower bound of it, so the
// results equal a brute-force search bit for bit, with ties in r2 broken by original index.
// Minimum image on periodic axes is only meaningful for radii <= len / 2; the queries that can
// return an error check it (cheap: one comparison per query).
//
// Speed (1e6 points, k = 32): points stored by axis in tree order, distances two at a time in
// SSE2, queries in tree order in chunks per thread, and each k-nearest search of KNearestAll
// starts from a bound predicted by the previous query (exact whatever the prediction).
#include "sphark/neighbours.hpp"

#include <omp.h>
#if defined(__linux__)
#include <sys/mman.h>
#endif

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <utility>
#include <vector>

namespace sphark {

namespace {

// Queries are handed to threads in chunks of consecutive tree positions (nearby points, so the
// nodes and points they touch stay in cache).
constexpr int kQueryChunk = 256;
// KNearestAll starts each search with this times the previous query's k-th squared distance.
constexpr double kPredictionSlack = 1.3;
// Subtrees with more points than this are built as separate OpenMP tasks.
constexpr PetscInt kTaskPoints = 1 << 15;

// "a is worse than b" in the (r2, index) order: larger r2, or equal r2 and larger index.
// Bitwise operators: one branch for the caller instead of three.
inline bool Worse(double ra, PetscInt ia, double rb, PetscInt ib) {
  return (ra > rb) | ((ra == rb) & (ia > ib));
}

// Inserts (d2, j) into the sorted hidx/hr2[0, used), which has room for one more: larger
// entries move up by one (first by r2 alone, then the rare equal r2 with a larger index).
// Insertion from the back beats a binary heap here (whose sifts and final sort are all
// unpredictable branches) and also a branch-free binary search (a chain of dependent loads).
inline void InsertSorted(PetscInt *hidx, double *hr2, PetscInt used, double d2, PetscInt j) {
  PetscInt pos = used;
  while (pos > 0 && hr2[pos - 1] > d2) {
    hr2[pos] = hr2[pos - 1];
    hidx[pos] = hidx[pos - 1];
    --pos;
  }
  while (pos > 0 && hr2[pos - 1] == d2 && hidx[pos - 1] > j) {
    hr2[pos] = hr2[pos - 1];
    hidx[pos] = hidx[pos - 1];
    --pos;
  }
  hr2[pos] = d2;
  hidx[pos] = j;
}

}  // namespace

// Below this many points Build runs on one thread: a parallel region costs more than it saves.
constexpr PetscInt kBuildParallelMin = 8192;

// --- Memory --------------------------------------------------------------------------------
// Blocks of 4 MiB and more: 2 MiB aligned, rounded up to 2 MiB, huge pages requested.
constexpr size_t kHuge = size_t(2) << 20;

void *KdTree::AllocateLarge(size_t bytes, size_t align) {
  if (bytes < 2 * kHuge) return ::operator new(bytes, std::align_val_t(align));
  const size_t rounded = (bytes + kHuge - 1) / kHuge * kHuge;
  void *p = std::aligned_alloc(kHuge, rounded);
  if (!p) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  madvise(p, rounded, MADV_HUGEPAGE);  // advice only: failure just means 4 KiB pages
#endif
  return p;
}

void KdTree::FreeLarge(void *p, size_t bytes, size_t align) noexcept {
  if (bytes < 2 * kHuge)
    ::operator delete(p, bytes, std::align_val_t(align));
  else
    std::free(p);
}

// --- Half-box limit -------------------------------------------------------------------------
double KdTree::HalfPeriod2(int *axis) const {
  double h2 = std::numeric_limits<double>::infinity();
  *axis = -1;
  for (int k = 0; k < dim_; ++k) {
    if (!box_.periodic[k]) continue;
    const double h = 0.5 * box_.len[k];
    if (h * h < h2) {
      h2 = h * h;
      *axis = k;
    }
  }
  return h2;
}

// --- Build ----------------------------------------------------------------------------------
// Node count of a subtree of `count` points. Median splits halve the sizes, so one level holds
// at most two distinct sizes (consecutive integers); walk down level by level.
PetscInt KdTree::SubtreeNodes(PetscInt count) {
  PetscInt size[2] = {count, 0}, mult[2] = {1, 0};
  PetscInt total = 0;
  while (mult[0] + mult[1] > 0) {
    PetscInt nsize[4], nmult[4];
    int nn = 0;
    for (int s = 0; s < 2; ++s) {
      if (mult[s] == 0) continue;
      total += mult[s];
      if (size[s] <= kLeafSize) continue;
      const PetscInt a = size[s] / 2, b = size[s] - a;
      for (PetscInt c : {a, b}) {
        int m = 0;
        while (m < nn && nsize[m] != c) ++m;
        if (m == nn) {
          nsize[nn] = c;
          nmult[nn++] = 0;
        }
        nmult[m] += mult[s];
      }
    }
    // Children sizes are floor/ceil of the same quotient: at most two distinct values.
    size[0] = nn > 0 ? nsize[0] : 0;
    mult[0] = nn > 0 ? nmult[0] : 0;
    size[1] = nn > 1 ? nsize[1] : 0;
    mult[1] = nn > 1 ? nmult[1] : 0;
  }
  return total;
}

// Node `self` over pts[begin, end): tight bounding box; a leaf if small, otherwise an
// nth_element median split on the widest axis, children at self + 1 and after the left subtree.
void KdTree::BuildNode(BuildPoint *pts, PetscInt self, PetscInt begin, PetscInt end, int depth) {
  Node &nd = nodes_[self];
  nd.begin = begin;
  nd.end = end;
  for (int k = 0; k < 3; ++k) {
    nd.lo[k] = k < dim_ ? pts[begin].c[k] : 0;
    nd.hi[k] = nd.lo[k];
  }
  for (PetscInt t = begin + 1; t < end; ++t)
    for (int k = 0; k < dim_; ++k) {
      nd.lo[k] = std::min(nd.lo[k], pts[t].c[k]);
      nd.hi[k] = std::max(nd.hi[k], pts[t].c[k]);
    }
  if (end - begin <= kLeafSize) {
    nd.left = nd.right = -1;
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 2; ++c) nd.child_lo[k][c] = nd.child_hi[k][c] = 0;
    return;
  }
  int axis = 0;
  for (int k = 1; k < dim_; ++k)
    if (nd.hi[k] - nd.lo[k] > nd.hi[axis] - nd.lo[axis]) axis = k;
  const PetscInt mid = begin + (end - begin) / 2;
  std::nth_element(pts + begin, pts + mid, pts + end,
                   [axis](const BuildPoint &a, const BuildPoint &b) { return a.c[axis] < b.c[axis]; });
  const PetscInt left = self + 1, right = self + 1 + SubtreeNodes(mid - begin);
  nd.left = left;
  nd.right = right;
  if (end - begin > kTaskPoints) {
#pragma omp task firstprivate(pts, left, begin, mid, depth)
    BuildNode(pts, left, begin, mid, depth + 1);
    BuildNode(pts, right, mid, end, depth + 1);
#pragma omp taskwait
  } else {
    BuildNode(pts, left, begin, mid, depth + 1);
    BuildNode(pts, right, mid, end, depth + 1);
  }
  for (int k = 0; k < 3; ++k) {
    nd.child_lo[k][0] = nodes_[left].lo[k];
    nd.child_lo[k][1] = nodes_[right].lo[k];
    nd.child_hi[k][0] = nodes_[left].hi[k];
    nd.child_hi[k][1] = nodes_[right].hi[k];
  }
}

PetscErrorCode KdTree::Build(const double *x, PetscInt n, int stride, const Box &box) {
  PetscFunctionBeginUser;
  n_ = 0;
  pts_.clear();
  perm_.clear();
  nodes_.clear();
  if (box.dim < 1 || box.dim > 3)
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "Dimension %d must be 1, 2 or 3", box.dim);
  if (n < 1)
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
            "Number of particles %" PetscInt_FMT " must be at least 1", n);
  if (stride < box.dim)
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE, "Stride %d is less than the dimension %d",
            stride, box.dim);
  PetscCheck(x, PETSC_COMM_SELF, PETSC_ERR_ARG_NULL, "Null coordinate array");
  for (int k = 0; k < box.dim; ++k)
    if (box.periodic[k] && !(std::isfinite(box.lo[k]) && std::isfinite(box.len[k]) && box.len[k] > 0))
      SETERRQ(PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
              "Periodic axis %d needs a finite lo and a positive finite length (lo = %g, len = %g)",
              k, box.lo[k], box.len[k]);
  box_ = box;
  dim_ = box.dim;
  for (int k = 0; k < 3; ++k) {
    const bool p = k < dim_ && box.periodic[k];
    period_[k] = p ? box.len[k] : std::numeric_limits<double>::infinity();
    half_[k] = p ? 0.5 * box.len[k] : std::numeric_limits<double>::infinity();
    for (int lane = 0; lane < 2; ++lane) {
      period2_[k][lane] = period_[k];
      half2_[k][lane] = half_[k];
      mhalf2_[k][lane] = -half_[k];
    }
  }
  const int D = dim_;

  // Copy (wrapped) into build order; find the first particle with a non-finite coordinate.
  // The scratch and the arrays keep their capacity between builds (no new page faults when a
  // tree is rebuilt every step).
  Array<BuildPoint> &bp = scratch_;
  try {
    bp.resize((size_t)n);
    pts_.resize((size_t)n * D + 3);  // + 3: LeafDistance2W and the pair search read whole lane groups
    perm_.resize((size_t)n);
    nodes_.resize((size_t)SubtreeNodes(n));
  } catch (const std::bad_alloc &) {
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_MEM, "Out of memory building a k-d tree of %" PetscInt_FMT " points", n);
  }
  PetscInt bad = n;
#pragma omp parallel for schedule(static) reduction(min : bad) if (n >= kBuildParallelMin)
  for (PetscInt i = 0; i < n; ++i) {
    const double *xi = x + (size_t)i * stride;
    BuildPoint &p = bp[i];
    p.id = i;
    p.c[0] = p.c[1] = p.c[2] = 0;
    for (int k = 0; k < D; ++k) {
      if (!std::isfinite(xi[k])) bad = std::min(bad, i);
      p.c[k] = box_.wrap(k, xi[k]);
    }
  }
  if (bad < n) {
    int axis = 0;
    while (axis < D && std::isfinite(x[(size_t)bad * stride + axis])) ++axis;
    const double v = x[(size_t)bad * stride + axis];
    pts_.clear();
    perm_.clear();
    nodes_.clear();
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FP, "Particle %" PetscInt_FMT " has a non-finite coordinate %g on axis %d",
            bad, v, axis);
  }

  // Recursive median splits, large subtrees as tasks.
#pragma omp parallel if (n >= kBuildParallelMin)
#pragma omp single
  BuildNode(bp.data(), 0, 0, n, 0);

  // Points into tree order, contiguous, by axis.
  pts_[(size_t)n * D] = pts_[(size_t)n * D + 1] = pts_[(size_t)n * D + 2] = 0;
#pragma omp parallel for schedule(static) if (n >= kBuildParallelMin)
  for (PetscInt t = 0; t < n; ++t) {
    for (int k = 0; k < D; ++k) pts_[(size_t)k * n + t] = bp[t].c[k];
    perm_[t] = bp[t].id;
  }
  n_ = n;
  PetscFunctionReturn(0);
}

// --- Node minima ------------------------------------------------------------------------------
// A node's children follow it (BuildNode), so one pass from the last node to the root sees
// every child before its parent: leaves from their points (threaded, one leaf per iteration),
// then the internal nodes from their children.
void KdTree::NodeMinimum(const int *value, std::vector<int> *node_min) const {
  const PetscInt m = (PetscInt)nodes_.size();
  node_min->resize(m);
  int *out = node_min->data();
  const Node *nodes = nodes_.data();
  const PetscInt *perm = perm_.data();
#pragma omp parallel for schedule(static) if (n_ >= kBuildParallelMin)
  for (PetscInt i = 0; i < m; ++i) {
    if (nodes[i].left >= 0) continue;
    int v = std::numeric_limits<int>::max();
    for (PetscInt t = nodes[i].begin; t < nodes[i].end; ++t) v = std::min(v, value[perm[t]]);
    out[i] = v;
  }
  for (PetscInt i = m - 1; i >= 0; --i)
    if (nodes[i].left >= 0) out[i] = std::min(out[nodes[i].left], out[nodes[i].right]);
}

// --- k nearest: one query -------------------------------------------------------------------
// Depth-first, nearer child first, pruning nodes whose bound exceeds the current k-th distance.
// Strictly exceeds: a node at exactly that bound may hold a tie with a smaller index. The k best
// so far are kept sorted in hidx/hr2 (InsertSorted), so no final sort is needed.
template <int D>
PetscInt KdTree::KNearestT(const double *q, PetscInt skip, PetscInt m, PetscInt *hidx, double *hr2,
                           double bound) const {
  if (m <= 0) return 0;
  const Node *nodes = nodes_.data();
  const PetscInt *perm = perm_.data();
  struct Entry {
    PetscInt node;
    double bound;
  } stack[kStackSize];
  int top = 0;
  PetscInt count = 0;
  double worst = bound;
  PetscInt node = 0;  // the node being visited; the stack holds the deferred farther siblings
  if (NodeDistance2T<D>(nodes[0], q) > worst) return 0;
  for (;;) {
    const Node &nd = nodes[node];
    if (nd.left >= 0) {
      double bl, br;
      ChildBounds2T<D>(nd, q, &bl, &br);
      // Nearer child next, farther one deferred; selects, not branches (which child is
      // nearer is a coin toss).
      const bool left_first = bl <= br;
      const PetscInt near = nd.right + ((nd.left - nd.right) & -(PetscInt)left_first);
      const PetscInt far = nd.left + nd.right - near;
      const double near_bound = std::min(bl, br), far_bound = std::max(bl, br);
      stack[top] = {far, far_bound};
      top += far_bound <= worst;
      if (near_bound <= worst) {
        node = near;
        continue;
      }
    } else {
      // Leaf: scan its points.
      double dist2[kLeafSize + 1];
      LeafDistance2T<D>(nd, q, dist2);
      for (uint64_t bits = AtMost(dist2, nd.end - nd.begin, worst); bits; bits &= bits - 1) {
        const int b = std::countr_zero(bits);
        const double d2 = dist2[b];
        const PetscInt t = nd.begin + b;
        if (d2 > worst || t == skip) continue;  // worst may have dropped since the mask was made
        const PetscInt j = perm[t];
        PetscInt used = count;  // entries kept; when full the last (worst) one is dropped
        if (count < m) {
          ++count;
        } else {
          if (!Worse(hr2[m - 1], hidx[m - 1], d2, j)) continue;  // a tie at worst, larger index
          used = m - 1;
        }
        InsertSorted(hidx, hr2, used, d2, j);
        if (count == m) worst = hr2[m - 1];
      }
    }
    // Next: the most recently deferred node still within reach.
    while (top > 0 && stack[top - 1].bound > worst) --top;
    if (top == 0) break;
    node = stack[--top].node;
  }
  return count;
}

// --- k nearest of every particle ------------------------------------------------------------
// Queries in tree order; particle i's own slot 0 is itself, the search fills slots 1..k-1.
// row_of: particle i's row of the output (negative: not queried); null: row i for every i.
// check: the half-period check.
template <int D>
PetscErrorCode KdTree::KNearestAllT(PetscInt k, PetscInt *index, double *r2, const PetscInt *row_of,
                                    bool check) const {
  PetscFunctionBeginUser;
  int axis;
  const double half2 = HalfPeriod2(&axis);
  const PetscInt n = n_, m = k - 1;
  const double inf = std::numeric_limits<double>::infinity();
  PetscInt bad = n;
#pragma omp parallel reduction(min : bad)
  {
    // The previous query of this thread (usually the tree-order neighbour) predicts this one's
    // k-th distance: start with that bound, a little enlarged. Any starting bound gives the exact
    // answer as long as m particles lie within it; if fewer do, the bound was too small (below
    // the true m-th distance) and the search is repeated without one.
    double predicted = inf;
#pragma omp for schedule(dynamic, kQueryChunk)
    for (PetscInt t = 0; t < n; ++t) {
      const PetscInt i = perm_[t];
      const PetscInt row = row_of ? row_of[i] : i;
      if (row < 0) continue;
      PetscInt *oi = index + (size_t)row * k;
      double *orr = r2 + (size_t)row * k;
      oi[0] = i;
      orr[0] = 0;
      double q[3];
      TreePoint(t, q);
      if (m > 0) {
        if (KNearestT<D>(q, t, m, oi + 1, orr + 1, predicted) < m) KNearestT<D>(q, t, m, oi + 1, orr + 1, inf);
        predicted = kPredictionSlack * orr[m];
      }
      if (check && orr[m] > half2) bad = std::min(bad, row);
    }
  }
  if (bad < n)
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
            "The %" PetscInt_FMT "-th nearest neighbour of particle %" PetscInt_FMT
            " is at distance %g, more than half the periodic length %g of axis %d: minimum-image "
            "neighbours are not meaningful that far; use a smaller k (or more particles)",
            k, index[(size_t)bad * k], std::sqrt(r2[(size_t)bad * k + k - 1]), box_.len[axis], axis);
  PetscFunctionReturn(0);
}

PetscErrorCode KdTree::KNearestAll(PetscInt k, PetscInt *index, double *r2) const {
  PetscFunctionBeginUser;
  PetscCheck(n_ > 0, PETSC_COMM_SELF, PETSC_ERR_ORDER, "The k-d tree has not been built");
  if (k < 1 || k > n_)
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
            "k = %" PetscInt_FMT " must be between 1 and the number of particles %" PetscInt_FMT, k, n_);
  PetscCheck(index && r2, PETSC_COMM_SELF, PETSC_ERR_ARG_NULL, "Null output array");
  switch (dim_) {
    case 1: PetscCall(KNearestAllT<1>(k, index, r2, nullptr, true)); break;
    case 2: PetscCall(KNearestAllT<2>(k, index, r2, nullptr, true)); break;
    default: PetscCall(KNearestAllT<3>(k, index, r2, nullptr, true)); break;
  }
  PetscFunctionReturn(0);
}

PetscErrorCode KdTree::KNearestOf(const PetscInt *which, PetscInt count, PetscInt k, PetscInt *index,
                                  double *r2, bool check) const {
  PetscFunctionBeginUser;
  PetscCheck(n_ > 0, PETSC_COMM_SELF, PETSC_ERR_ORDER, "The k-d tree has not been built");
  if (k < 1 || k > n_)
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
            "k = %" PetscInt_FMT " must be between 1 and the number of particles %" PetscInt_FMT, k, n_);
  PetscCheck((index && r2) || count == 0, PETSC_COMM_SELF, PETSC_ERR_ARG_NULL, "Null output array");
  std::vector<PetscInt> row_of(n_, -1);
  for (PetscInt j = 0; j < count; ++j) {
    PetscCheck(which[j] >= 0 && which[j] < n_, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
               "KNearestOf: particle %" PetscInt_FMT " of %" PetscInt_FMT, which[j], n_);
    row_of[which[j]] = j;
  }
  switch (dim_) {
    case 1: PetscCall(KNearestAllT<1>(k, index, r2, row_of.data(), check)); break;
    case 2: PetscCall(KNearestAllT<2>(k, index, r2, row_of.data(), check)); break;
    default: PetscCall(KNearestAllT<3>(k, index, r2, row_of.data(), check)); break;
  }
  PetscFunctionReturn(0);
}

// --- k nearest of an arbitrary point --------------------------------------------------------
PetscErrorCode KdTree::KNearest(const double *q, PetscInt k, PetscInt *index, double *r2,
                                std::vector<double> &scratch) const {
  PetscFunctionBeginUser;
  (void)scratch;  // the search works in index/r2 themselves
  PetscCheck(n_ > 0, PETSC_COMM_SELF, PETSC_ERR_ORDER, "The k-d tree has not been built");
  if (k < 1 || k > n_)
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
            "k = %" PetscInt_FMT " must be between 1 and the number of particles %" PetscInt_FMT, k, n_);
  PetscCheck(q && index && r2, PETSC_COMM_SELF, PETSC_ERR_ARG_NULL, "Null argument");
  double qw[3] = {0, 0, 0};
  for (int a = 0; a < dim_; ++a) {
    PetscCheck(std::isfinite(q[a]), PETSC_COMM_SELF, PETSC_ERR_FP,
               "Query point has a non-finite coordinate %g on axis %d", q[a], a);
    qw[a] = box_.wrap(a, q[a]);
  }
  const double inf = std::numeric_limits<double>::infinity();
  switch (dim_) {
    case 1: KNearestT<1>(qw, -1, k, index, r2, inf); break;
    case 2: KNearestT<2>(qw, -1, k, index, r2, inf); break;
    default: KNearestT<3>(qw, -1, k, index, r2, inf); break;
  }
  int axis;
  const double half2 = HalfPeriod2(&axis);
  if (r2[k - 1] > half2)
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
            "The %" PetscInt_FMT "-th nearest neighbour of the query point is at distance %g, more "
            "than half the periodic length %g of axis %d: minimum-image neighbours are not "
            "meaningful that far; use a smaller k (or more particles)",
            k, std::sqrt(r2[k - 1]), box_.len[axis], axis);
  PetscFunctionReturn(0);
}

// --- All neighbours within per-particle radii -----------------------------------------------
// Two passes over the particles in tree order: count, prefix-sum the counts into the CSR offsets,
// then search again and write each particle's neighbours straight into its own row, sorted.
// No data races (each particle writes only its own range), no memory beyond the list itself
// (and a per-thread row of scratch), and a caller that reuses the list does not even
// reallocate it; the counting pass costs less than buffering the whole list once more would
// (page faults are expensive).
template <int D>
PetscErrorCode KdTree::WithinAllT(const double *radius, NeighbourList *list) const {
  PetscFunctionBeginUser;
  const PetscInt n = n_;
  try {
    list->offset.resize((size_t)n + 1);
  } catch (const std::bad_alloc &) {
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_MEM, "Out of memory for a neighbour list of %" PetscInt_FMT " particles", n);
  }
  PetscInt *offset = list->offset.data();
  offset[0] = 0;

  // Count.
  PetscInt most = 0;
#pragma omp parallel for schedule(dynamic, kQueryChunk) reduction(max : most)
  for (PetscInt t = 0; t < n; ++t) {
    const PetscInt i = perm_[t];
    double q[3];
    TreePoint(t, q);
    PetscInt count = 0;
    WalkWithinT<D>(q, radius[i] * radius[i],
                   [&count](const Node &, const double *, uint64_t bits) { count += std::popcount(bits); });
    offset[i + 1] = count;
    most = std::max(most, count);
  }

  // Offsets: prefix sum of the counts (checked against PetscInt overflow).
  long long total = 0;
  for (PetscInt i = 0; i < n; ++i) {
    total += offset[i + 1];
    if (total > (long long)PETSC_MAX_INT)
      SETERRQ(PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
              "The neighbour list has more than %d entries, too many for PetscInt", (int)PETSC_MAX_INT);
    offset[i + 1] = (PetscInt)total;
  }
  const int nthreads = omp_get_max_threads();
  std::vector<PetscInt> scratch_index, scratch_bucket;  // per thread: most (+ 1) entries each
  std::vector<double> scratch_r2;
  try {
    list->index.resize((size_t)total);
    list->r2.resize((size_t)total);
    scratch_index.resize((size_t)nthreads * most);
    scratch_r2.resize((size_t)nthreads * most);
    scratch_bucket.resize((size_t)nthreads * (most + 1));
  } catch (const std::bad_alloc &) {
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_MEM, "Out of memory for a neighbour list of %lld entries", total);
  }

  // Fill: each particle's hits go unsorted into its row, then a bucket sort on
  // floor(r2 / radius^2 * count) (monotone in r2, so buckets come in order), an insertion pass
  // for the few entries sharing a bucket, and i itself to the front (it is among the leading
  // r2 == 0 entries; only coincident particles put others before it). About O(count) per
  // particle instead of the O(count^2) of inserting hits one by one.
  PetscInt *lindex = list->index.data();
  double *lr2 = list->r2.data();
  const PetscInt *perm = perm_.data();
#pragma omp parallel num_threads(nthreads)
  {
    const size_t me = (size_t)omp_get_thread_num();
    PetscInt *sidx = scratch_index.data() + me * most;
    double *sr2 = scratch_r2.data() + me * most;
    PetscInt *start = scratch_bucket.data() + me * (most + 1);
#pragma omp for schedule(dynamic, kQueryChunk)
    for (PetscInt t = 0; t < n; ++t) {
      const PetscInt i = perm[t];
      double q[3];
      TreePoint(t, q);
      PetscInt *oi = lindex + offset[i];
      double *orr = lr2 + offset[i];
      const double r2max = radius[i] * radius[i];
      PetscInt used = 0;
      WalkWithinT<D>(q, r2max, [&](const Node &leaf, const double *d2, uint64_t bits) {
        for (; bits; bits &= bits - 1) {
          const int b = std::countr_zero(bits);
          oi[used] = perm[leaf.begin + b];
          orr[used++] = d2[b];
        }
      });
      if (used == 0) continue;  // cannot happen: i itself is at r2 = 0 < radius^2
      // Bucket sort into the scratch row, insertion pass there, copy back with i first.
      const double scale = (double)used / r2max;
      std::fill(start, start + used + 1, 0);
      for (PetscInt e = 0; e < used; ++e) ++start[std::min((PetscInt)(orr[e] * scale), used - 1) + 1];
      for (PetscInt c = 0; c < used; ++c) start[c + 1] += start[c];
      for (PetscInt e = 0; e < used; ++e) {
        const PetscInt to = start[std::min((PetscInt)(orr[e] * scale), used - 1)]++;
        sidx[to] = oi[e];
        sr2[to] = orr[e];
      }
      for (PetscInt e = 1; e < used; ++e) InsertSorted(sidx, sr2, e, sr2[e], sidx[e]);
      PetscInt self = 0;
      while (self < used && sidx[self] != i) ++self;
      oi[0] = i;
      orr[0] = 0;
      for (PetscInt e = 0, o = 1; e < used; ++e)
        if (e != self) {
          oi[o] = sidx[e];
          orr[o++] = sr2[e];
        }
    }
  }
  PetscFunctionReturn(0);
}

PetscErrorCode KdTree::WithinAll(const double *radius, NeighbourList *list) const {
  PetscFunctionBeginUser;
  PetscCheck(n_ > 0, PETSC_COMM_SELF, PETSC_ERR_ORDER, "The k-d tree has not been built");
  PetscCheck(radius && list, PETSC_COMM_SELF, PETSC_ERR_ARG_NULL, "Null argument");
  int axis;
  const double half2 = HalfPeriod2(&axis);
  for (PetscInt i = 0; i < n_; ++i) {
    const double h = radius[i];
    if (!(std::isfinite(h) && h > 0 && h * h > 0))
      SETERRQ(PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
              "Radius %g of particle %" PetscInt_FMT " must be positive and finite", h, i);
    if (h * h > half2)
      SETERRQ(PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
              "Radius %g of particle %" PetscInt_FMT " exceeds half the periodic length %g of axis %d: "
              "minimum-image neighbours are not meaningful that far",
              h, i, box_.len[axis], axis);
  }
  switch (dim_) {
    case 1: PetscCall(WithinAllT<1>(radius, list)); break;
    case 2: PetscCall(WithinAllT<2>(radius, list)); break;
    default: PetscCall(WithinAllT<3>(radius, list)); break;
  }
  PetscFunctionReturn(0);
}

}  // namespace sphark
