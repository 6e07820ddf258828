// sphark/neighbours.hpp — neighbour search over particles in open or periodic boxes, 1/2/3-D.
//
// A static k-d tree (median split on the widest axis, built in O(N log N)) answers
//   * k nearest neighbours of every particle (the particle itself counts as the first), and
//   * all particles strictly within a radius of a point, or within a per-particle radius.
// Distances are minimum-image on periodic axes; a radius (or k-th neighbour distance) must not
// exceed half the shortest periodic side, or a particle could be a neighbour through two
// images (checked where an error can be returned). Queries allocate nothing: the k-nearest
// searches work in the output rows, WithinAll counts first and then fills the list in place.
// Ties in distance are broken by particle index, so results are deterministic, independent of
// the thread count, and equal to a brute-force search bit for bit (both use Box::distance2).
// (That equality assumes the default floating-point contract: no -ffast-math or FMA contraction
// of Box::distance2; the project compiles ISO C++20, where GCC does not contract.)
#pragma once

#include <petscsys.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <new>
#include <utility>
#include <vector>

#include "sphark/uninit_vector.hpp"

namespace sphark {

// The simulation box. On a periodic axis, coordinates are taken modulo len (the tree wraps its
// own copy into [lo, lo + len)); on an open axis lo/len only describe the extent.
struct Box {
  int dim = 3;
  double lo[3] = {0, 0, 0};
  double len[3] = {1, 1, 1};
  bool periodic[3] = {false, false, false};

  // Displacement a - b along axis k, minimum image on periodic axes (inputs inside the box).
  inline double delta(int k, double a, double b) const {
    double d = a - b;
    if (periodic[k]) {
      if (d > 0.5 * len[k]) d -= len[k];
      else if (d < -0.5 * len[k]) d += len[k];
    }
    return d;
  }
  // Squared distance between points a and b (dim components each).
  inline double distance2(const double *a, const double *b) const {
    double s = 0;
    for (int k = 0; k < dim; ++k) {
      const double d = delta(k, a[k], b[k]);
      s += d * d;
    }
    return s;
  }
  // Wrap a coordinate into [lo, lo + len) on a periodic axis; unchanged on an open one, and
  // unchanged (bit for bit) if it is already inside.
  inline double wrap(int k, double x) const {
    if (!periodic[k] || (x >= lo[k] && x < lo[k] + len[k])) return x;
    double y = x - len[k] * std::floor((x - lo[k]) / len[k]);
    if (y < lo[k]) y += len[k];                         // round-off just below lo
    if (y >= lo[k] + len[k] || y < lo[k]) y = lo[k];    // round-off at the top
    return y;
  }
};

// Neighbours of every particle in compressed-row form: the neighbours of particle i are
// index[offset[i] .. offset[i+1]) with squared distances r2[...], sorted by (r2, index).
struct NeighbourList {
  std::vector<PetscInt> offset;
  std::vector<PetscInt> index;
  std::vector<double> r2;
  PetscInt size() const { return offset.empty() ? 0 : (PetscInt)offset.size() - 1; }
  PetscInt count(PetscInt i) const { return offset[i + 1] - offset[i]; }
};

class KdTree {
 public:
  // Builds the tree over n points; point i has coordinates x[i*stride + 0 .. dim-1].
  // Coordinates are copied (wrapped into the box on periodic axes). Errors if n < 1, the
  // dimension is not 1-3, or a coordinate is not finite.
  PetscErrorCode Build(const double *x, PetscInt n, int stride, const Box &box);

  PetscInt size() const { return n_; }
  const Box &box() const { return box_; }

  // For every particle i, its k nearest particles (i itself first, at distance 0), written to
  // index[i*k .. i*k+k) and their squared distances to r2[i*k ..], ascending by (r2, index)
  // after i (i stays first even if another particle sits exactly on it). Threaded with OpenMP.
  // Errors if k < 1 or k > n, or if some particle's k-th neighbour is farther than half the
  // shortest periodic side: minimum-image distances (one image per particle) are meaningless
  // beyond that, so on periodic axes k must be small relative to n.
  PetscErrorCode KNearestAll(PetscInt k, PetscInt *index, double *r2) const;

  // The same lists for the particles which[0..count) only, written to rows 0..count (row j is
  // particle which[j]'s, bit for bit what KNearestAll gives it), the half-period check made on
  // them only (check false: none; the lists are then only upper bounds of distances beyond
  // half a period). For a rank's owned particles among its ghosts, whose own lists are
  // incomplete.
  PetscErrorCode KNearestOf(const PetscInt *which, PetscInt count, PetscInt k, PetscInt *index,
                            double *r2, bool check = true) const;

  // k nearest particles of an arbitrary point q (dim coordinates, wrapped into the box on
  // periodic axes), ascending by (r2, index). The same errors as KNearestAll. scratch is one per
  // thread; this implementation needs none (the search works in index/r2), so it is left
  // untouched.
  PetscErrorCode KNearest(const double *q, PetscInt k, PetscInt *index, double *r2,
                          std::vector<double> &scratch) const;

  // All particles j with |q - x_j| < radius (strictly: Box::distance2 < radius * radius), in
  // any order; calls visit(j, r2) for each. q is wrapped into the box on periodic axes. No
  // allocation. On a periodic axis radius must be <= len / 2 (not checked: nothing returned).
  template <class Visit>
  void ForEachWithin(const double *q, double radius, Visit &&visit) const;
  // The same search skipping every node that keep(node) refuses, with its subtree: keep gets a
  // node number in [0, nodes()), the numbering of NodeMinimum. A refused node is not measured,
  // so a keep that refuses only nodes without wanted points returns every wanted point at
  // fewer distances.
  template <class Keep, class Visit>
  void ForEachWithinIf(const double *q, double radius, Keep &&keep, Visit &&visit) const;
  // The number of nodes, and for every node the minimum of value[j] over its points j
  // (original indices; value has size() entries) into node_min[0 .. nodes()): what a keep of
  // ForEachWithinIf reads to skip the nodes where no value is below a threshold. Threaded.
  PetscInt nodes() const { return (PetscInt)nodes_.size(); }
  void NodeMinimum(const int *value, std::vector<int> *node_min) const;

  // For every particle i, all j with r_ij < radius[i] (strictly; i itself included and first),
  // then sorted by (r2, index). Threaded. Errors if a radius is not positive and finite or
  // exceeds half the shortest periodic side. Two passes (count, then fill in place), so no
  // memory beyond the list; it is resized, not freed, so reusing one list between calls avoids
  // reallocating it.
  PetscErrorCode WithinAll(const double *radius, NeighbourList *list) const;

  // Symmetric radius lists (the Verlet lists of include/sphark/verlet_list.hpp): for every
  // particle i, every j with distance2(x_i, x_j) < max(R_i, R_j)^2, i itself included, with
  // R = radius[original index]; in CSR form by original index (offset has n + 1 entries), each
  // list sorted by index. Leaf by leaf, threaded: a leaf finds the leaves within reach of its bounding box
  // once; its points then test those leaves' boxes and points 4 at a time with AVX2 where the
  // CPU has it, else 2 (SSE2), with the same results (src/neighbours/pair_leaf.inc). Errors if a
  // radius is not positive and finite.
  PetscErrorCode SymmetricWithin(const double *radius, UninitVector<PetscInt> *offset,
                                 UninitVector<PetscInt> *index) const;
  // Which version of SymmetricWithin's leaf kernel runs, for every tree of the process: kBest
  // (the default: AVX2 where the CPU has it, else SSE2), kSse2 or kScalar (where the build has
  // them; else the best). For the tests, which check that all give the same lists.
  enum class PairKernel { kBest, kSse2, kScalar };
  static void UsePairKernel(PairKernel kernel);

 private:
  struct Node {
    // Bounding boxes of the two children, interleaved for SSE2 ([axis][0] left, [1] right), so
    // both children's bounds come from one pass over the parent (children pruned there are
    // never touched). Unused in a leaf.
    alignas(16) double child_lo[3][2], child_hi[3][2];
    double lo[3], hi[3];   // bounding box of the node's own points
    PetscInt begin, end;   // range in perm_ / pts_
    PetscInt left, right;  // children, -1 for a leaf
  };
  // A point of the tree under construction: coordinates and original index, moved as one.
  struct BuildPoint {
    double c[3];
    PetscInt id;
  };
  // Leaves hold at most this many points.
  static constexpr PetscInt kLeafSize = 24;
  static_assert(kLeafSize <= 64, "leaf candidates are bit masks in a uint64_t");
  // The explicit traversal stack holds (node, lower bound) pairs; the tree is balanced (median
  // split), so its depth is at most ~log2(n / kLeafSize) + 1 and this is ample.
  static constexpr int kStackSize = 128;

  // Squared minimum-image distance from point q to the node's bounding box: a lower bound of
  // Box::distance2(q, p) for every point p of the node, also in floating point.
  inline double NodeDistance2(const Node &nd, const double *q) const;
  // The same for a compile-time dimension (the hot loops).
  template <int D>
  inline double NodeDistance2T(const Node &nd, const double *q) const;
  // The bounds of both children of an internal node at once (bl left, br right).
  template <int D>
  inline void ChildBounds2T(const Node &parent, const double *q, double *bl, double *br) const;
  // Box::distance2(q, p) for the points p of a leaf, written to d2[0 .. count) (and d2[count]
  // if count is odd, to be ignored): the same operations in the same order, two points at once.
  template <int D>
  inline void LeafDistance2T(const Node &leaf, const double *q, double *d2) const;
  // The same over tree positions begin..end, with (Wrap) or without the minimum-image masks.
  template <int D, bool Wrap>
  inline void LeafDistance2W(const double *q, PetscInt begin, PetscInt end, double *d2) const;
  // Bit masks over a leaf's squared distances: d2[i] <= limit, d2[i] < limit (count <= 64).
  static inline uint64_t AtMost(const double *d2, PetscInt count, double limit);
  static inline uint64_t Below(const double *d2, PetscInt count, double limit);
  // Coordinates of the point at tree position t.
  inline void TreePoint(PetscInt t, double *q) const {
    for (int k = 0; k < dim_; ++k) q[k] = pts_[(size_t)k * n_ + t];
  }
  // Radius search: leaf(node, d2, bits) for every leaf with points at d2 < r2max (bit i of
  // bits: point begin + i of the node is one).
  template <int D, class Leaf>
  void WalkWithinT(const double *q, double r2max, Leaf &&leaf) const {
    auto all = [](PetscInt) { return true; };
    WalkWithinIfT<D>(q, r2max, all, leaf);
  }
  // The same over the nodes keep(node number) accepts.
  template <int D, class Keep, class Leaf>
  void WalkWithinIfT(const double *q, double r2max, Keep &keep, Leaf &&leaf) const;
  template <int D, class Keep, class Visit>
  void ForEachWithinT(const double *q, double r2max, Keep &keep, Visit &visit) const;

  // Builds the subtree over pts[begin, end) whose node index is `self`; the node indices of a
  // subtree depend only on its size (SubtreeNodes), so subtrees are built as parallel tasks.
  void BuildNode(BuildPoint *pts, PetscInt self, PetscInt begin, PetscInt end, int depth);
  static PetscInt SubtreeNodes(PetscInt count);

  // k-nearest search of q (wrapped): the m best by (r2, index), sorted, into hidx/hr2, skipping
  // tree position `skip` (-1: none), among the particles with r2 <= bound. Returns how many were
  // found (< m only if fewer than m lie within bound; then the results are not the m nearest).
  template <int D>
  PetscInt KNearestT(const double *q, PetscInt skip, PetscInt m, PetscInt *hidx, double *hr2,
                     double bound) const;
  template <int D>
  PetscErrorCode KNearestAllT(PetscInt k, PetscInt *index, double *r2, const PetscInt *row_of, bool check) const;
  template <int D>
  PetscErrorCode WithinAllT(const double *radius, NeighbourList *list) const;
  template <int D>
  PetscErrorCode SymmetricWithinT(const double *radius, UninitVector<PetscInt> *offset,
                                  UninitVector<PetscInt> *index) const;
  // Squared minimum-image gap between the bounding boxes of two nodes (0 if they overlap): a
  // lower bound of the squared distance between any of their points, up to rounding (callers
  // add a margin).
  template <int D>
  double BoxGap2T(const Node &a, const Node &b) const;
  // Squared half of the shortest periodic side (+inf if no axis is periodic), and that axis.
  double HalfPeriod2(int *axis) const;

  // An allocator that leaves elements default-initialised (no zero fill): the arrays are
  // first written by the parallel loops of Build. Large blocks are 2 MiB aligned and, on
  // Linux, marked for transparent huge pages: first-touch page faults are expensive (in this
  // project's VM 4 KiB faults cost ~1.1 s per 384 MiB, huge pages ~30 ms).
  template <class T>
  struct UninitAllocator : std::allocator<T> {
    using value_type = T;
    UninitAllocator() = default;
    template <class U>
    UninitAllocator(const UninitAllocator<U> &) noexcept {}
    template <class U>
    struct rebind {
      using other = UninitAllocator<U>;
    };
    T *allocate(size_t count) { return static_cast<T *>(AllocateLarge(count * sizeof(T), alignof(T))); }
    void deallocate(T *p, size_t count) noexcept { FreeLarge(p, count * sizeof(T), alignof(T)); }
    template <class U>
    void construct(U *p) noexcept {
      ::new ((void *)p) U;
    }
    template <class U, class... Args>
    void construct(U *p, Args &&...args) {
      ::new ((void *)p) U(std::forward<Args>(args)...);
    }
  };
  static void *AllocateLarge(size_t bytes, size_t align);
  static void FreeLarge(void *p, size_t bytes, size_t align) noexcept;
  template <class T>
  using Array = std::vector<T, UninitAllocator<T>>;

  Box box_;
  double period_[3] = {0, 0, 0};  // len on periodic axes, +inf on open ones
  double half_[3] = {0, 0, 0};    // 0.5 * len on periodic axes (as Box::delta), +inf on open ones
  // The same, each duplicated for the two SSE2 lanes (and -half_).
  alignas(16) double period2_[3][2] = {}, half2_[3][2] = {}, mhalf2_[3][2] = {};
  PetscInt n_ = 0;
  int dim_ = 3;
  Array<double> pts_;         // points in tree order (wrapped), by axis: pts_[k * n_ + t]
  Array<PetscInt> perm_;      // tree order -> original index
  Array<Node> nodes_;         // nodes_[0] is the root; a left child follows its parent
  Array<BuildPoint> scratch_;  // Build's working copy, kept for the next Build
  // SymmetricWithin's working arrays, kept for the next call.
  struct PairScratch {
    std::vector<double> r2t, node_r2;
    std::vector<PetscInt> leaves, start, count;
    std::vector<int> owner;
    std::vector<UninitVector<PetscInt>> buffers;  // per thread
  };
  mutable PairScratch pair_scratch_;
};

}  // namespace sphark

#include "sphark/neighbours_inl.hpp"
