// One build of the ghost pattern (include/sphark/distributed_hydro.hpp, BuildGhostPattern):
// every rank's particles grouped in a tree of boxes (the bounding box, on periodic axes the
// shortest arc, halved at the median along its longest axis down to kBoxDepth levels, each box
// with the largest layer radius of its particles) sent to all; each owned particle exported
// to the ranks with a leaf box within max(R_box, R_particle) of it (minimum image); a PetscSF
// from the owned particles to the local set sorted by global index. Used by DistributedHydro's
// pattern and by `sphark density` (its k-NN search, src/app/cmd_density.cpp).
#include <algorithm>
#include <cmath>
#include <numeric>

#include "sphark/distributed_hydro.hpp"
#include "sphark/neighbours.hpp"

namespace sphark {
namespace {

// Levels of each rank's tree of boxes (2^kBoxDepth leaves at most) and the fewest particles a
// box is halved with (twice kLeafMin).
constexpr int kBoxDepth = 7;
constexpr PetscInt kLeafMin = 16;
constexpr int kNodes = (2 << kBoxDepth) - 1;
// A node: lo[3], hi[3], the largest radius, the particle count (0: no node).
constexpr int kNodeLen = 8;

// Squared minimum-image distance from x (wrapped) to the box [lo, hi] (wrapped coordinates).
double BoxDistance2(const Box &box, const double *x, const double *lo, const double *hi) {
  double s = 0;
  for (int k = 0; k < box.dim; ++k) {
    auto gap = [&](double u) { return u < lo[k] ? lo[k] - u : u > hi[k] ? u - hi[k] : 0.0; };
    double g = gap(x[k]);
    if (box.periodic[k]) g = std::min({g, gap(x[k] + box.len[k]), gap(x[k] - box.len[k])});
    s += g * g;
  }
  return s;
}

// The tree of boxes of the points u (3 values each, shifted onto each periodic axis' arc) with
// radii radius, in heap order (children of node i: 2i + 1, 2i + 2).
void BuildBoxes(const std::vector<double> &u, const std::vector<double> &radius, int dim,
                std::vector<PetscInt> &idx, size_t first, size_t last, int node, int depth, double *nodes) {
  double *b = nodes + (size_t)kNodeLen * node;
  for (int k = 0; k < 3; ++k) b[k] = INFINITY, b[3 + k] = -INFINITY;
  for (int k = dim; k < 3; ++k) b[k] = b[3 + k] = 0;
  b[6] = 0;
  b[7] = (double)(last - first);
  for (size_t i = first; i < last; ++i) {
    const PetscInt a = idx[i];
    for (int k = 0; k < dim; ++k) {
      b[k] = std::min(b[k], u[3 * (size_t)a + k]);
      b[3 + k] = std::max(b[3 + k], u[3 * (size_t)a + k]);
    }
    b[6] = std::max(b[6], radius[a]);
  }
  if (depth == kBoxDepth || (PetscInt)(last - first) < 2 * kLeafMin) return;  // a leaf
  int axis = 0;
  for (int k = 1; k < dim; ++k)
    if (b[3 + k] - b[k] > b[3 + axis] - b[axis]) axis = k;
  const size_t mid = first + (last - first) / 2;
  std::nth_element(idx.begin() + first, idx.begin() + mid, idx.begin() + last, [&](PetscInt p, PetscInt q) {
    const double xp = u[3 * (size_t)p + axis], xq = u[3 * (size_t)q + axis];
    return xp != xq ? xp < xq : p < q;
  });
  BuildBoxes(u, radius, dim, idx, first, mid, 2 * node + 1, depth + 1, nodes);
  BuildBoxes(u, radius, dim, idx, mid, last, 2 * node + 2, depth + 1, nodes);
}

// Whether x (radius r) reaches a leaf of the tree nodes: a leaf box within max(R_box, r) of x.
// A child's box lies inside its parent's and its radius is at most the parent's, so a node
// out of reach prunes its subtree.
bool Reaches(const Box &box, const double *x, double r, const double *nodes, int node, int depth) {
  const double *b = nodes + (size_t)kNodeLen * node;
  if (b[7] == 0) return false;
  const double reach = std::max(b[6], r) * (1 + kGhostMargin);
  if (!(BoxDistance2(box, x, b, b + 3) < reach * reach)) return false;
  if (depth == kBoxDepth || nodes[(size_t)kNodeLen * (2 * node + 1) + 7] == 0) return true;  // a leaf
  return Reaches(box, x, r, nodes, 2 * node + 1, depth + 1) || Reaches(box, x, r, nodes, 2 * node + 2, depth + 1);
}

// out[r] sent to rank r, for every r: what the ranks sent this one, rank after rank, into recv,
// rank r's part from rdispl[r] to rdispl[r + 1]. An MPI_Alltoall of the counts, an
// MPI_Alltoallv of the values. Collective.
template <class T>
PetscErrorCode ExchangeByRank(MPI_Comm comm, PetscMPIInt size, const std::vector<std::vector<T>> &out, MPI_Datatype type,
                              std::vector<T> *recv, std::vector<int> *rdispl) {
  PetscFunctionBeginUser;
  std::vector<int> scount(size), rcount(size), sdispl(size + 1, 0);
  rdispl->assign(size + 1, 0);
  for (int r = 0; r < size; ++r) scount[r] = (int)out[r].size();
  PetscCallMPI(MPI_Alltoall(scount.data(), 1, MPI_INT, rcount.data(), 1, MPI_INT, comm));
  for (int r = 0; r < size; ++r) {
    sdispl[r + 1] = sdispl[r] + scount[r];
    (*rdispl)[r + 1] = (*rdispl)[r] + rcount[r];
  }
  std::vector<T> sbuf(sdispl[size]);
  recv->resize((*rdispl)[size]);
  for (int r = 0; r < size; ++r) std::copy(out[r].begin(), out[r].end(), sbuf.begin() + sdispl[r]);
  PetscCallMPI(MPI_Alltoallv(sbuf.data(), scount.data(), sdispl.data(), type, recv->data(), rcount.data(),
                             rdispl->data(), type, comm));
  PetscFunctionReturn(0);
}

// The exports out[r] ((owner offset, global index) pairs for rank r) sent, and the local set
// (the owned particles and what the others sent, sorted by global index) made a PetscSF.
PetscErrorCode FinishPattern(MPI_Comm comm, PetscMPIInt rank, PetscMPIInt size, const std::vector<std::int64_t> &gid,
                             const std::vector<std::vector<std::int64_t>> &out, GhostPattern *p) {
  PetscFunctionBeginUser;
  const PetscInt n_own = (PetscInt)gid.size();
  std::vector<std::int64_t> rbuf;
  std::vector<int> rdispl;
  PetscCall(ExchangeByRank(comm, size, out, MPI_INT64_T, &rbuf, &rdispl));
  // The local set: (global index, owner, offset), sorted by global index.
  struct Entry {
    std::int64_t gid;
    int rank;
    PetscInt index;
  };
  std::vector<Entry> entries;
  entries.reserve(n_own + rbuf.size() / 2);
  for (PetscInt i = 0; i < n_own; ++i) entries.push_back({gid[i], rank, i});
  for (int r = 0; r < size; ++r)
    for (int j = rdispl[r]; j < rdispl[r + 1]; j += 2) entries.push_back({rbuf[j + 1], r, (PetscInt)rbuf[j]});
  std::sort(entries.begin(), entries.end(), [](const Entry &a, const Entry &b) { return a.gid < b.gid; });
  const PetscInt n_loc = (PetscInt)entries.size();
  std::vector<PetscSFNode> remote(n_loc);
  p->gid.resize(n_loc);
  p->owned_local.assign(n_own, -1);
  for (PetscInt l = 0; l < n_loc; ++l) {
    remote[l].rank = entries[l].rank;
    remote[l].index = entries[l].index;
    p->gid[l] = entries[l].gid;
    if (entries[l].rank == rank) p->owned_local[entries[l].index] = l;
  }
  PetscCall(PetscSFDestroy(&p->sf));
  PetscCall(PetscSFCreate(comm, &p->sf));
  PetscCall(PetscSFSetGraph(p->sf, n_own, n_loc, nullptr, PETSC_COPY_VALUES, remote.data(), PETSC_COPY_VALUES));
  PetscCall(PetscSFSetUp(p->sf));
  PetscFunctionReturn(0);
}

}  // namespace

PetscErrorCode BuildGhostPattern(MPI_Comm comm, const Box &box, const double *xw,
                                 const std::vector<double> &radius, const std::vector<std::int64_t> &gid,
                                 GhostPattern *p) {
  PetscFunctionBeginUser;
  PetscMPIInt rank, size;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  PetscCallMPI(MPI_Comm_size(comm, &size));
  const int d = box.dim;
  const PetscInt n_own = (PetscInt)gid.size();
  PetscCheck((PetscInt)radius.size() == n_own, PETSC_COMM_SELF, PETSC_ERR_ARG_SIZ,
             "BuildGhostPattern: %zu radii for %" PetscInt_FMT " particles", radius.size(), n_own);
  // On a periodic axis the particles are shifted onto the shortest arc holding them all (the
  // complement of the largest gap between consecutive coordinates, the wrap included), so that
  // a set spanning most of the axis does not get a box that covers its neighbours' too.
  std::vector<double> u(xw, xw + 3 * (size_t)n_own), c(n_own);
  for (int k = 0; k < d && n_own > 0; ++k) {
    if (!box.periodic[k]) continue;
    for (PetscInt i = 0; i < n_own; ++i) c[i] = xw[3 * (size_t)i + k];
    std::sort(c.begin(), c.end());
    double gap = c.front() + box.len[k] - c.back(), start = c.front();  // across the wrap
    for (PetscInt i = 0; i + 1 < n_own; ++i)
      if (c[i + 1] - c[i] > gap) gap = c[i + 1] - c[i], start = c[i + 1];
    for (PetscInt i = 0; i < n_own; ++i)
      if (u[3 * (size_t)i + k] < start) u[3 * (size_t)i + k] += box.len[k];
  }
  std::vector<double> mine((size_t)kNodes * kNodeLen, 0.0), all((size_t)kNodes * kNodeLen * size);
  std::vector<PetscInt> idx(n_own);
  std::iota(idx.begin(), idx.end(), 0);
  BuildBoxes(u, radius, d, idx, 0, (size_t)n_own, 0, 0, mine.data());
  std::copy(mine.begin(), mine.begin() + 8, p->bounds);
  p->layer_min = INFINITY;
  for (PetscInt i = 0; i < n_own; ++i) p->layer_min = std::min(p->layer_min, radius[i]);
  PetscCallMPI(MPI_Allgather(mine.data(), kNodes * kNodeLen, MPI_DOUBLE, all.data(), kNodes * kNodeLen,
                             MPI_DOUBLE, comm));
  // Exports: (owner offset, global index) per target rank.
  std::vector<std::vector<std::int64_t>> out(size);
  for (PetscInt i = 0; i < n_own; ++i)
    for (int r = 0; r < size; ++r) {
      if (r == rank) continue;
      if (Reaches(box, &xw[3 * (size_t)i], radius[i], &all[(size_t)kNodes * kNodeLen * r], 0, 0)) {
        out[r].push_back(i);
        out[r].push_back(gid[i]);
      }
    }
  PetscCall(FinishPattern(comm, rank, size, gid, out, p));
  PetscFunctionReturn(0);
}

PetscErrorCode BuildGatherPattern(MPI_Comm comm, const Box &box, const double *xw,
                                  const std::vector<double> &radius, const std::vector<std::int64_t> &gid,
                                  GhostPattern *p) {
  PetscFunctionBeginUser;
  PetscMPIInt rank, size;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  PetscCallMPI(MPI_Comm_size(comm, &size));
  const int d = box.dim;
  const PetscInt n_own = (PetscInt)gid.size();
  PetscCheck((PetscInt)radius.size() == n_own, PETSC_COMM_SELF, PETSC_ERR_ARG_SIZ,
             "BuildGatherPattern: %zu radii for %" PetscInt_FMT " particles", radius.size(), n_own);
  // Every rank's bounding box of its wrapped positions (lo, hi, count).
  double mine[7] = {INFINITY, INFINITY, INFINITY, -INFINITY, -INFINITY, -INFINITY, (double)n_own};
  for (int k = d; k < 3; ++k) mine[k] = mine[3 + k] = 0;
  for (PetscInt i = 0; i < n_own; ++i)
    for (int k = 0; k < d; ++k) {
      mine[k] = std::min(mine[k], xw[3 * (size_t)i + k]);
      mine[3 + k] = std::max(mine[3 + k], xw[3 * (size_t)i + k]);
    }
  std::vector<double> boxes(7 * (size_t)size);
  PetscCallMPI(MPI_Allgather(mine, 7, MPI_DOUBLE, boxes.data(), 7, MPI_DOUBLE, comm));
  std::copy(mine, mine + 6, p->bounds);
  p->bounds[6] = 0;
  p->bounds[7] = (double)n_own;
  p->layer_min = INFINITY;
  for (PetscInt i = 0; i < n_own; ++i) {
    p->bounds[6] = std::max(p->bounds[6], radius[i]);
    p->layer_min = std::min(p->layer_min, radius[i]);
  }
  // Queries (x, R) of the owned particles whose ball reaches another rank's box.
  std::vector<std::vector<double>> ask(size);
  for (PetscInt i = 0; i < n_own; ++i)
    for (int r = 0; r < size; ++r) {
      const double *b = &boxes[7 * (size_t)r];
      if (r == rank || b[6] == 0) continue;
      const double reach = radius[i] * (1 + kGhostMargin);
      if (std::isfinite(reach) && !(BoxDistance2(box, &xw[3 * (size_t)i], b, b + 3) < reach * reach)) continue;
      ask[r].insert(ask[r].end(), {xw[3 * (size_t)i], xw[3 * (size_t)i + 1], xw[3 * (size_t)i + 2], radius[i]});
    }
  std::vector<double> rbuf;
  std::vector<int> rdispl;
  PetscCall(ExchangeByRank(comm, size, ask, MPI_DOUBLE, &rbuf, &rdispl));
  // The answers: every owned particle within a query's radius (all of them for a radius the
  // tree's minimum image cannot answer: infinite, or over half a periodic side), once per rank.
  KdTree tree;
  if (n_own > 0) PetscCall(tree.Build(xw, n_own, 3, box));
  double half = INFINITY;
  for (int k = 0; k < d; ++k)
    if (box.periodic[k]) half = std::min(half, 0.5 * box.len[k]);
  std::vector<std::vector<std::int64_t>> out(size);
  std::vector<int> sent(n_own, -1);
  for (int s = 0; s < size; ++s) {
    auto give = [&](PetscInt i) {
      if (sent[i] == s) return;
      sent[i] = s;
      out[s].push_back(i);
      out[s].push_back(gid[i]);
    };
    for (int j = rdispl[s]; j < rdispl[s + 1] && n_own > 0; j += 4) {
      const double reach = rbuf[j + 3] * (1 + kGhostMargin);
      if (!(reach < half)) {
        for (PetscInt i = 0; i < n_own; ++i) give(i);
        continue;
      }
      tree.ForEachWithin(&rbuf[j], reach, [&](PetscInt i, double) { give(i); });
    }
  }
  PetscCall(FinishPattern(comm, rank, size, gid, out, p));
  PetscFunctionReturn(0);
}

}  // namespace sphark
