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
// and tests the survivors' points two at a time (SSE2), against max(R_i^2, R_j^2) per pair.
// Each list is then put in index order (a transpose of the symmetric lists, no sort), so that
// it is the same sequence whatever tree found it.
// Distances are minimum-image: a radius beyond half a periodic side finds each particle once, at
// its nearest image.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "sphark/neighbours.hpp"

namespace sphark {

namespace {
// Below this many points one thread builds the lists.
constexpr PetscInt kPairsParallelMin = 4096;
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
PetscErrorCode KdTree::SymmetricWithinT(const double *radius, std::vector<PetscInt> *offset,
                                        std::vector<PetscInt> *index) const {
  PetscFunctionBeginUser;
  const PetscInt n = n_;
  // Squared radii in tree order (one entry of padding: leaves are read in whole pairs), and the
  // largest per node, children before parents (a child's index exceeds its parent's).
  // Working arrays kept between calls (PairScratch): a rebuild every few steps would otherwise
  // pay for fresh pages each time (first-touch faults cost more than the search on some VMs).
  PairScratch &w = pair_scratch_;
  std::vector<double> &r2t = w.r2t, &node_r2 = w.node_r2;
  r2t.assign((size_t)n + 1, 0.0);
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
  std::vector<std::vector<PetscInt>> &buffers = w.buffers;
  if ((int)buffers.size() < nthreads) buffers.resize(nthreads);
  for (auto &b : buffers) b.clear();  // capacity kept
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
    std::vector<PetscInt> &buf = buffers[omp_get_thread_num()];
    std::vector<PetscInt> near;  // the leaves within reach of this leaf's box
    PetscInt stack[kStackSize];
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
      for (PetscInt t = leaf.begin; t < leaf.end; ++t) {
        double q[3] = {0, 0, 0};
        TreePoint(t, q);
        const double r2 = r2t[t];
        const PetscInt i = perm[t];
        owner[i] = omp_get_thread_num();
        start[i] = (PetscInt)buf.size();
        for (PetscInt v : near) {
          const Node &nd = nodes[v];
          if (!(NodeDistance2T<D>(nd, q) < std::max(r2, node_r2[v]))) continue;
          double d2[kLeafSize + 1];
          LeafDistance2T<D>(nd, q, d2);
          const PetscInt m = nd.end - nd.begin;
          const double *rb = &r2t[nd.begin];
          for (PetscInt c = 0; c < m; ++c)
            if (d2[c] < std::max(r2, rb[c])) buf.push_back(perm[nd.begin + c]);
        }
        count[i] = (PetscInt)buf.size() - start[i];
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
  std::vector<PetscInt> cursor((size_t)nthreads * n), end((size_t)nthreads * n);  // nthreads x n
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

PetscErrorCode KdTree::SymmetricWithin(const double *radius, std::vector<PetscInt> *offset,
                                       std::vector<PetscInt> *index) const {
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
