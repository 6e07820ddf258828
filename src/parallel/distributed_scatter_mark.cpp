// The relation of -ts_type mprk's buffer on several ranks (include/sphark/distributed_hydro.hpp,
// DistributedHydro::ScatterMark; src/problem/problem_mprk.cpp): b is marked from a source a
// when b's kernel reaches a, r_ab < h_b. Each rank reads its owned sources' rows of the local
// Hydro's scatter lists (built from a's complete Verlet list, at the local set's positions and
// the h of the last full evaluation, the ghosts' from their owners: the one-rank rows, entry by
// entry, the same distances), marks the local set, and the marks are reduced onto the owners
// (a PetscSF reduction, MPI_MAX). So the marked set is the one-rank set whatever the rank count
// (to the rounding of h at the threshold).
#include "sphark/distributed_hydro.hpp"

namespace sphark {

PetscErrorCode DistributedHydro::ScatterMark(const PetscInt *sources, PetscInt k, char *mark) {
  PetscFunctionBeginUser;
  int_loc_.assign(n_loc_, 0);
  int_own_.assign(n_own_, 0);
  if (n_loc_ > 0 && k > 0) {
    const NeighbourList &scatter = local_->scatter();
    for (PetscInt i = 0; i < k; ++i) {
      const PetscInt a = owned_local_[sources[i]];
      for (PetscInt j = scatter.offset[a]; j < scatter.offset[a + 1]; ++j) int_loc_[scatter.index[j]] = 1;
    }
  }
  PetscCall(PetscSFReduceBegin(sf_, MPI_INT, int_loc_.data(), int_own_.data(), MPI_MAX));
  PetscCall(PetscSFReduceEnd(sf_, MPI_INT, int_loc_.data(), int_own_.data(), MPI_MAX));
  for (PetscInt i = 0; i < n_own_; ++i)
    if (int_own_[i]) mark[i] = 1;
  PetscFunctionReturn(0);
}

}  // namespace sphark
