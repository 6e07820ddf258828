// The k-NN density on several MPI ranks (include/sphark/distributed_density.hpp).
#include "sphark/distributed_density.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "sphark/collective.hpp"
#include "sphark/distributed_hydro.hpp"
#include "sphark/neighbours.hpp"

namespace sphark {

PetscErrorCode DistributedKnnDensity(MPI_Comm comm, const ParticleSet &all, PetscInt k,
                                     const std::vector<Kernel> &kernels, DistributedDensity *out) {
  PetscFunctionBeginUser;
  const Box &box = all.box;
  const PetscInt n = all.size();
  PetscCheck(k >= 2 && k <= n, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "k = %" PetscInt_FMT " nearest neighbours with %" PetscInt_FMT
             " particles: use 2 <= k <= the number of particles",
             k, n);
  // The decomposition: orthogonal recursive bisection of the wrapped positions.
  std::vector<double> xw(3 * (size_t)n, 0.0);
  for (PetscInt a = 0; a < n; ++a)
    for (int d = 0; d < box.dim; ++d) xw[3 * (size_t)a + d] = box.wrap(d, all.x[3 * (size_t)a + d]);
  std::vector<PetscInt> mine;
  PetscCall(DecomposeByOrb(comm, box, xw.data(), n, {}, &mine));
  const PetscInt n_own = (PetscInt)mine.size();
  ParticleSet &own = out->own;
  own.box = box;
  own.time = all.time;
  own.x.resize(3 * (size_t)n_own);
  own.mass.resize(n_own);
  own.id.resize(n_own);
  out->gid.assign(mine.begin(), mine.end());
  std::vector<double> xw_own(3 * (size_t)n_own);
  for (PetscInt i = 0; i < n_own; ++i) {
    const PetscInt a = mine[i];
    for (int d = 0; d < 3; ++d) {
      own.x[3 * (size_t)i + d] = all.x[3 * (size_t)a + d];
      xw_own[3 * (size_t)i + d] = xw[3 * (size_t)a + d];
    }
    own.mass[i] = all.mass[a];
    own.id[i] = all.id[a];
  }
  // An upper bound of each owned particle's h: its k-th nearest among the owned (a subset of
  // all), infinite when the rank owns fewer than k.
  std::vector<double> radius(n_own, INFINITY);
  if (n_own >= k) {
    KdTree tree;
    PetscCall(tree.Build(own.x.data(), n_own, 3, box));
    std::vector<PetscInt> every(n_own), index((size_t)n_own * k);
    std::vector<double> r2((size_t)n_own * k);
    std::iota(every.begin(), every.end(), 0);
    PetscCall(tree.KNearestOf(every.data(), n_own, k, index.data(), r2.data(), false));
    for (PetscInt i = 0; i < n_own; ++i) radius[i] = std::sqrt(r2[(size_t)i * k + k - 1]);
  }
  GhostPattern p;
  PetscCall(BuildGatherPattern(comm, box, xw_own.data(), radius, out->gid, &p));
  const PetscInt n_loc = (PetscInt)p.gid.size();
  out->ghosts = n_loc - n_own;
  // The local set's positions and masses from their owners.
  ParticleSet loc;
  loc.box = box;
  loc.time = all.time;
  loc.x.assign(3 * (size_t)n_loc, 0.0);
  loc.mass.assign(n_loc, 0.0);
  loc.id.assign(n_loc, 0);
  MPI_Datatype unit3;
  PetscCallMPI(MPI_Type_contiguous(3, MPI_DOUBLE, &unit3));
  PetscCallMPI(MPI_Type_commit(&unit3));
  PetscCall(PetscSFBcastBegin(p.sf, unit3, own.x.data(), loc.x.data(), MPI_REPLACE));
  PetscCall(PetscSFBcastEnd(p.sf, unit3, own.x.data(), loc.x.data(), MPI_REPLACE));
  PetscCallMPI(MPI_Type_free(&unit3));
  PetscCall(PetscSFBcastBegin(p.sf, MPI_DOUBLE, own.mass.data(), loc.mass.data(), MPI_REPLACE));
  PetscCall(PetscSFBcastEnd(p.sf, MPI_DOUBLE, own.mass.data(), loc.mass.data(), MPI_REPLACE));
  PetscCall(PetscSFBcastBegin(p.sf, MPI_INT64_T, own.id.data(), loc.id.data(), MPI_REPLACE));
  PetscCall(PetscSFBcastEnd(p.sf, MPI_INT64_T, own.id.data(), loc.id.data(), MPI_REPLACE));
  // The search and the sums of the owned particles (errors agreed on by every rank).
  PetscCall(CollectiveCheck(comm, [&]() -> PetscErrorCode {
    PetscFunctionBeginUser;
    out->result.h.clear();
    out->result.rho.assign(kernels.size(), {});
    if (n_own > 0) PetscCall(KnnDensityOf(loc, p.owned_local.data(), n_own, k, kernels, &out->result));
    PetscFunctionReturn(0);
  }));
  PetscFunctionReturn(0);
}

}  // namespace sphark
