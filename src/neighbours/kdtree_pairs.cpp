// src/neighbours/kdtree_pairs.cpp — symmetric fixed-radius lists from the k-d tree, leaf by leaf
// (KdTree::SymmetricWithin; the Verlet lists of include/sphark/verlet_list.hpp are built here).
//
// For every particle i the list holds every j with distance2(x_i, x_j) < max(R_i, R_j)^2. The
// test is symmetric in i and j bit for bit (Box::distance2 is), so j is in list(i) exactly when
// i is in list(j), without a transpose.
//
// Work: the points of one leaf are near each other, so each leaf first collects the leaves
// whose boxes come within max(R of its points, R of theirs) of its own box (one traversal per
// leaf instead of one per point); each point then prunes those leaves by its own distance bound
// and tests the survivors' points against max(R_i^2, R_j^2) per pair (src/neighbours/
// pair_leaf.inc: the near leaves' boxes and the points stored by axis, 4 lanes with AVX2 where
// the CPU has it, else 2 with SSE2; the same entries either way), as a bit mask whose set bits
// are the entries written.
// Each list is then put in index order (a transpose of the symmetric lists, no sort), so that
// it is the same sequence whatever tree found it.
// Distances are minimum-image: a radius beyond half a periodic side finds each particle once, at
// its nearest image.
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdint>
#include <vector>

#include "pair_lanes.hpp"
#include "sphark/neighbours.hpp"

namespace sphark {

namespace {
// Below this many points one thread builds the lists.
constexpr PetscInt kPairsParallelMin = 4096;

// One leaf's work for the kernel of src/neighbours/pair_leaf.inc: the tree's points by axis,
// squared radii and order, the leaf's range, and its near leaves stored by axis.
struct PairLeafTask {
  const double *pts = nullptr;  // pts[k * n + t], padded
  PetscInt n = 0;
  const double *r2t = nullptr;  // squared radii in tree order, padded
  const PetscInt *perm = nullptr;
  PetscInt begin = 0, end = 0;  // the leaf's tree positions
  double half[3] = {0, 0, 0}, len[3] = {0, 0, 0};  // +inf on open axes
  // The near leaves, padded: box bounds by axis, largest R^2, first point, point count, and
  // whether a point of this leaf may need a minimum-image correction towards it.
  PetscInt nnear = 0;
  const double *nlo[3] = {}, *nhi[3] = {}, *nr2 = nullptr;
  const PetscInt *nbegin = nullptr, *ncount = nullptr;
  const unsigned char *nwrap = nullptr;
  PetscInt *pass = nullptr;  // room for nnear entries
  PetscInt *out = nullptr;   // room for (end - begin) x the near leaves' points
};

namespace leaf_scalar {
using namespace lanes_scalar;
#include "pair_leaf.inc"
}  // namespace leaf_scalar
#if defined(__SSE2__)
namespace leaf_sse2 {
using namespace lanes_sse2;
#include "pair_leaf.inc"
}  // namespace leaf_sse2
#endif
#if SPHARK_PAIR_AVX2
#pragma GCC push_options
#pragma GCC target("avx2")
namespace leaf_avx2 {
using namespace lanes_avx2;
#include "pair_leaf.inc"
}  // namespace leaf_avx2
#pragma GCC pop_options
#endif

// KdTree::UsePairKernel's choice.
std::atomic<int> pair_kernel{0};

// The widest version the CPU runs (the same entries from each), unless another is chosen.
template <int D>
PetscInt LeafPairsBest(const PairLeafTask &w, PetscInt *counts) {
  const int forced = pair_kernel.load(std::memory_order_relaxed);
#if defined(__SSE2__)
  if (forced == (int)KdTree::PairKernel::kSse2) return leaf_sse2::LeafPairs<D>(w, counts);
#endif
  if (forced == (int)KdTree::PairKernel::kScalar) return leaf_scalar::LeafPairs<D>(w, counts);
#if SPHARK_PAIR_AVX2
#if defined(__AVX2__)
  return leaf_avx2::LeafPairs<D>(w, counts);
#else
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx2) return leaf_avx2::LeafPairs<D>(w, counts);
  return leaf_sse2::LeafPairs<D>(w, counts);
#endif
#elif defined(__SSE2__)
  return leaf_sse2::LeafPairs<D>(w, counts);
#else
  return leaf_scalar::LeafPairs<D>(w, counts);
#endif
}
}  // namespace

template <int D>
double KdTree::BoxGap2T(const Node &a, const Node &b) const {
  double s = 0;
  for (int k = 0; k < D; ++k) {
    // The gap between [a.lo, a.hi] and [b.lo, b.hi], and on a periodic axis between a and b
    // shifted by one period either way (period_ is +inf on an open axis: no shift wins).
    auto gap = [&](double shift) {
      return std::max(0.0, std::max(b.lo[k] + shift - a.hi[k], a.lo[k] - (b.hi[k] + shift)));
    };
    const double g = std::min(gap(0.0), std::min(gap(period_[k]), gap(-period_[k])));
    s += g * g;
  }
  return s;
}

template <int D>
PetscErrorCode KdTree::SymmetricWithinT(const double *radius, UninitVector<PetscInt> *offset,
                                        UninitVector<PetscInt> *index) const {
  PetscFunctionBeginUser;
  const PetscInt n = n_;
  // Squared radii in tree order (padded: leaves are read in whole lane groups), and the
  // largest per node, children before parents (a child's index exceeds its parent's).
  // Working arrays kept between calls (PairScratch): a rebuild every few steps would otherwise
  // pay for fresh pages each time (first-touch faults cost more than the search on some VMs).
  PairScratch &w = pair_scratch_;
  std::vector<double> &r2t = w.r2t, &node_r2 = w.node_r2;
  r2t.assign((size_t)n + 4, 0.0);
  node_r2.assign(nodes_.size(), 0.0);
  for (PetscInt t = 0; t < n; ++t) {
    const PetscInt i = perm_[t];
    const double r = radius[i];
    PetscCheck(r > 0 && std::isfinite(r), PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
               "Search radius %g of particle %" PetscInt_FMT " must be positive and finite", r, i);
    r2t[t] = r * r;
  }
  std::vector<PetscInt> &leaves = w.leaves;
  leaves.clear();
  for (PetscInt v = (PetscInt)nodes_.size() - 1; v >= 0; --v) {
    const Node &nd = nodes_[v];
    if (nd.left < 0) {
      double m = 0;
      for (PetscInt t = nd.begin; t < nd.end; ++t) m = std::max(m, r2t[t]);
      node_r2[v] = m;
    } else {
      node_r2[v] = std::max(node_r2[nd.left], node_r2[nd.right]);
    }
  }
  for (PetscInt v = 0; v < (PetscInt)nodes_.size(); ++v)
    if (nodes_[v].left < 0) leaves.push_back(v);

  // Lists into per-thread buffers; where each particle's list starts, and its length.
  const int nthreads = n >= kPairsParallelMin ? omp_get_max_threads() : 1;
  std::vector<UninitVector<PetscInt>> &buffers = w.buffers;
  if ((int)buffers.size() < nthreads) buffers.resize(nthreads);
  // Their sizes are only capacities: the lengths written are counted in the loop below.
  std::vector<int> &owner = w.owner;
  std::vector<PetscInt> &start = w.start, &count = w.count;
  owner.resize(n);
  start.resize(n);
  count.resize(n);
  const Node *nodes = nodes_.data();
  const PetscInt *perm = perm_.data();
  // Box gaps are lower bounds up to rounding: compare them with a little slack.
  double scale = 0;
  for (int k = 0; k < D; ++k) scale = std::max(scale, std::fabs(nodes[0].lo[k]) + std::fabs(nodes[0].hi[k]));
  const double slack = 1e-12 * scale * scale;
#pragma omp parallel num_threads(nthreads)
  {
    UninitVector<PetscInt> &buf = buffers[omp_get_thread_num()];
    std::vector<PetscInt> near;  // the leaves within reach of this leaf's box
    // The near leaves by axis for the kernel (padded by a lane group), and its scratch.
    constexpr size_t kPad = 4;
    std::vector<double> nbox[7];  // lo by axis, hi by axis, largest R^2
    std::vector<PetscInt> nbegin, ncount, pass;
    std::vector<unsigned char> nwrap;
    PetscInt counts[kLeafSize];
    // The buffer is written through a pointer, grown before each leaf so that the leaf's entries
    // always fit (no per-entry capacity check); len entries are in use.
    size_t len = 0;
    PetscInt stack[kStackSize];
    PairLeafTask task;
    task.pts = pts_.data();
    task.n = n;
    task.r2t = r2t.data();
    task.perm = perm;
    for (int k = 0; k < D; ++k) {
      task.half[k] = half_[k];
      task.len[k] = period_[k];
    }
#pragma omp for schedule(dynamic, 8)
    for (size_t l = 0; l < leaves.size(); ++l) {
      const Node &leaf = nodes[leaves[l]];
      const double leaf_r2 = node_r2[leaves[l]];
      near.clear();
      int top = 0;
      stack[top++] = 0;
      while (top > 0) {
        const PetscInt v = stack[--top];
        const Node &nd = nodes[v];
        if (!(BoxGap2T<D>(leaf, nd) < std::max(leaf_r2, node_r2[v]) * (1 + 1e-9) + slack)) continue;
        if (nd.left < 0) {
          near.push_back(v);
        } else {  // left first: the leaves come out in tree order
          stack[top++] = nd.right;
          stack[top++] = nd.left;
        }
      }
      const size_t m = near.size();
      for (auto &b : nbox) b.assign(m + kPad, 0.0);
      nbegin.assign(m + kPad, 0);
      ncount.assign(m + kPad, 0);
      nwrap.assign(m + kPad, 0);
      pass.resize(m + kPad);
      size_t points = 0;
      for (size_t j = 0; j < m; ++j) {
        const Node &nd = nodes[near[j]];
        bool wrap = false;
        for (int k = 0; k < D; ++k) {
          nbox[k][j] = nd.lo[k];
          nbox[3 + k][j] = nd.hi[k];
          // No point q of this leaf needs a minimum-image correction towards nd if none would
          // at the leaf's extremes: q - nd.lo <= leaf.hi - nd.lo in floating point too
          // (rounding is monotone), and so on (KdTree::LeafDistance2T's test, for the leaf).
          wrap |= (leaf.hi[k] - nd.lo[k] > half_[k]) | (leaf.lo[k] - nd.hi[k] < -half_[k]);
        }
        nbox[6][j] = node_r2[near[j]];
        nbegin[j] = nd.begin;
        ncount[j] = nd.end - nd.begin;
        nwrap[j] = wrap;
        points += (size_t)(nd.end - nd.begin);
      }
      const size_t room = (size_t)(leaf.end - leaf.begin) * points;
      if (buf.size() < len + room) buf.resize(std::max(2 * buf.size(), len + room));
      task.begin = leaf.begin;
      task.end = leaf.end;
      task.nnear = (PetscInt)m;
      for (int k = 0; k < 3; ++k) {
        task.nlo[k] = nbox[k].data();
        task.nhi[k] = nbox[3 + k].data();
      }
      task.nr2 = nbox[6].data();
      task.nbegin = nbegin.data();
      task.ncount = ncount.data();
      task.nwrap = nwrap.data();
      task.pass = pass.data();
      task.out = buf.data() + len;
      LeafPairsBest<D>(task, counts);
      for (PetscInt t = leaf.begin; t < leaf.end; ++t) {
        const PetscInt i = perm[t];
        owner[i] = omp_get_thread_num();
        start[i] = (PetscInt)len;
        count[i] = counts[t - leaf.begin];
        len += (size_t)count[i];
      }
    }
  }
  offset->resize((size_t)n + 1);
  (*offset)[0] = 0;
  for (PetscInt i = 0; i < n; ++i) (*offset)[i + 1] = (*offset)[i] + count[i];
  index->resize((size_t)(*offset)[n]);
  // Every list in index order without a sort: the lists are symmetric (j in list(i) exactly
  // when i in list(j)), so writing j into the lists of the members of list(j), for j in
  // increasing order, fills every list in increasing order (a transpose). Thread t takes the j
  // of one block of indices and writes each list(i) from where the entries of list(i) below its
  // block end: those are counted first.
  const PetscInt block = (n + nthreads - 1) / nthreads;
  UninitVector<PetscInt> cursor((size_t)nthreads * n), end((size_t)nthreads * n);  // nthreads x n
#pragma omp parallel num_threads(nthreads)
  {
#pragma omp for schedule(static)
    for (PetscInt i = 0; i < n; ++i) {
      const PetscInt *from = buffers[owner[i]].data() + start[i];
      PetscInt at = (*offset)[i];
      for (int t = 0; t < nthreads; ++t) {  // block t of list(i) starts after its entries below t block
        cursor[(size_t)t * n + i] = at;
        if (t + 1 == nthreads) {
          at = (*offset)[i + 1];
        } else {
          const PetscInt upto = (t + 1) * block;
          PetscInt below = 0;
          for (PetscInt c = 0; c < count[i]; ++c) below += from[c] < upto;
          at = (*offset)[i] + below;
        }
        end[(size_t)t * n + i] = at;
      }
    }
    const int t = omp_get_thread_num();
    PetscInt *cur = &cursor[(size_t)t * n], *to = index->data();
    for (PetscInt j = t * block; j < std::min(n, (t + 1) * block); ++j) {
      const PetscInt *from = buffers[owner[j]].data() + start[j];
      for (PetscInt c = 0; c < count[j]; ++c) to[cur[from[c]]++] = j;
    }
  }
  // Each list got exactly its own entries (the symmetry of the test, checked).
  PetscCheck(std::equal(cursor.begin(), cursor.end(), end.begin()), PETSC_COMM_SELF, PETSC_ERR_PLIB,
             "The neighbour lists are not symmetric: the transpose does not fill them");
  PetscFunctionReturn(0);
}

void KdTree::UsePairKernel(PairKernel kernel) { pair_kernel.store((int)kernel, std::memory_order_relaxed); }

PetscErrorCode KdTree::SymmetricWithin(const double *radius, UninitVector<PetscInt> *offset,
                                       UninitVector<PetscInt> *index) const {
  PetscFunctionBeginUser;
  PetscCheck(n_ > 0, PETSC_COMM_SELF, PETSC_ERR_ORDER, "Build the tree before searching it");
  switch (dim_) {
    case 1: PetscCall(SymmetricWithinT<1>(radius, offset, index)); break;
    case 2: PetscCall(SymmetricWithinT<2>(radius, offset, index)); break;
    default: PetscCall(SymmetricWithinT<3>(radius, offset, index)); break;
  }
  PetscFunctionReturn(0);
}

}  // namespace sphark
