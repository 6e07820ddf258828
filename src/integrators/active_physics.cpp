// The physics of individual time steps on one rank (include/sphark/active_physics.hpp): the
// limiter's and the wake-up's neighbour reductions over Hydro's lists, restricted to the pairs
// of F (r_ab < max(h_a, h_b)) so that they do not depend on the lists' skin.
#include "sphark/active_physics.hpp"

#include <climits>

namespace sphark {

PetscErrorCode ActivePhysics::SumOverRanks(std::int64_t *v, int n) const {
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_INT64_T, MPI_SUM, comm()));
  PetscFunctionReturn(0);
}

PetscErrorCode ActivePhysics::MaxOverRanks(int *v, int n) const {
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_INT, MPI_MAX, comm()));
  PetscFunctionReturn(0);
}

PetscErrorCode HydroActivePhysics::PartnerMax(const int *value, const PetscInt *targets, PetscInt k, int *out) {
  PetscFunctionBeginUser;
  for (PetscInt i = 0; i < k; ++i) out[i] = PartnerMaxOf(*hydro_, targets[i], value);
  PetscFunctionReturn(0);
}

PetscErrorCode HydroActivePhysics::PartnerMark(const PetscInt *sources, PetscInt k, char *mark) {
  PetscFunctionBeginUser;
  for (PetscInt i = 0; i < k; ++i) ForEachPartner(*hydro_, sources[i], [&](PetscInt b) { mark[b] = 1; });
  PetscFunctionReturn(0);
}

PetscErrorCode HydroActivePhysics::SpreadMax(const int *value, const PetscInt *sources, PetscInt k, int *out,
                                             std::vector<PetscInt> *touched) {
  PetscFunctionBeginUser;
  for (PetscInt i = 0; i < k; ++i) {
    const PetscInt a = sources[i];
    ForEachWakeable(*hydro_, a, [&](PetscInt b) {
      if (out[b] == INT_MIN && value[a] != INT_MIN) touched->push_back(b);
      out[b] = std::max(out[b], value[a]);
    });
  }
  PetscFunctionReturn(0);
}

}  // namespace sphark
