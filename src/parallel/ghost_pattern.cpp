// One build of the ghost pattern (include/sphark/distributed_hydro.hpp, BuildGhostPattern):
// every rank's bounding box (the shortest arc on periodic axes) and largest radius to all, each owned particle exported to the
// ranks whose box lies within max(R_rank, R_particle) of it (minimum image), and a PetscSF from
// the owned particles to the local set sorted by global index. Used by DistributedHydro's
// pattern and by `sphark density` (its k-NN search, src/app/cmd_density.cpp).
#include <algorithm>
#include <cmath>

#include "sphark/distributed_hydro.hpp"

namespace sphark {
namespace {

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
  double mine[8] = {INFINITY, INFINITY, INFINITY, -INFINITY, -INFINITY, -INFINITY, 0, 0};
  // The box: on a periodic axis the shortest arc holding every particle (the complement of the
  // largest gap between consecutive coordinates, the wrap included), so that a set spanning
  // most of the axis does not get a box that covers its neighbours' too.
  std::vector<double> u(n_own);
  for (int k = 0; k < d && n_own > 0; ++k) {
    for (PetscInt i = 0; i < n_own; ++i) u[i] = xw[3 * (size_t)i + k];
    std::sort(u.begin(), u.end());
    mine[k] = u.front();
    mine[3 + k] = u.back();
    if (!box.periodic[k]) continue;
    double gap = u.front() + box.len[k] - u.back();  // across the wrap
    for (PetscInt i = 0; i + 1 < n_own; ++i)
      if (u[i + 1] - u[i] > gap) {
        gap = u[i + 1] - u[i];
        mine[k] = u[i + 1];
        mine[3 + k] = u[i] + box.len[k];
      }
  }
  for (PetscInt i = 0; i < n_own; ++i) mine[6] = std::max(mine[6], radius[i]);
  mine[7] = n_own > 0 ? 1 : 0;
  std::copy(mine, mine + 8, p->bounds);
  std::vector<double> all(8 * (size_t)size);
  PetscCallMPI(MPI_Allgather(mine, 8, MPI_DOUBLE, all.data(), 8, MPI_DOUBLE, comm));
  // Exports: (owner offset, global index) per target rank.
  std::vector<std::vector<std::int64_t>> out(size);
  for (PetscInt i = 0; i < n_own; ++i)
    for (int r = 0; r < size; ++r) {
      const double *b = &all[8 * (size_t)r];
      if (r == rank || b[7] == 0) continue;
      const double reach = std::max(b[6], radius[i]) * (1 + kGhostMargin);
      if (BoxDistance2(box, &xw[3 * (size_t)i], b, b + 3) < reach * reach) {
        out[r].push_back(i);
        out[r].push_back(gid[i]);
      }
    }
  std::vector<int> scount(size), rcount(size), sdispl(size + 1, 0), rdispl(size + 1, 0);
  for (int r = 0; r < size; ++r) scount[r] = (int)out[r].size();
  PetscCallMPI(MPI_Alltoall(scount.data(), 1, MPI_INT, rcount.data(), 1, MPI_INT, comm));
  for (int r = 0; r < size; ++r) {
    sdispl[r + 1] = sdispl[r] + scount[r];
    rdispl[r + 1] = rdispl[r] + rcount[r];
  }
  std::vector<std::int64_t> sbuf(sdispl[size]), rbuf(rdispl[size]);
  for (int r = 0; r < size; ++r) std::copy(out[r].begin(), out[r].end(), sbuf.begin() + sdispl[r]);
  PetscCallMPI(MPI_Alltoallv(sbuf.data(), scount.data(), sdispl.data(), MPI_INT64_T, rbuf.data(),
                             rcount.data(), rdispl.data(), MPI_INT64_T, comm));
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

}  // namespace sphark
