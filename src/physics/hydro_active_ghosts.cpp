// F on an active subset over owned particles and ghosts (include/sphark/hydro.hpp, "Distributed
// evaluation"; the driver is src/parallel/distributed_active.cpp): the phases of
// Hydro::RhsActive (src/physics/hydro_active.cpp) split where the ghosts' data must come from
// their owners.
//
// An active particle's derivative needs h, rho, Omega, P and c of itself and of every member of
// its Verlet list (Price 2012, J. Comput. Phys. 231, 759, eqs. 35 and 38), each solved from y
// over its own list as the full pass does. A ghost's list is not complete on this rank, so its
// owner solves it: the driver marks the active particles and their list members here
// (GhostedActiveMarks), collects the marks on the owners, has each owner solve its marked
// particles (GhostedActiveDensity, each Newton solve from the particle's own last h, as
// RhsActive), copies the ghosts' h, rho and Omega from their owners, then runs the equation of
// state of the set and the switch factors of the marked owned ones (GhostedActiveState) and the
// force pass of the active ones (GhostedForces, GhostedSwitches).
#include <omp.h>

#include <algorithm>
#include <cmath>

#include "sphark/hydro.hpp"

namespace sphark {

extern PetscLogEvent ev_density;  // src/physics/hydro.cpp

namespace {
constexpr PetscInt kMinParallelActive = 4096;
}  // namespace

PetscErrorCode Hydro::GhostedActiveMarks(const double *y, const PetscInt *active, PetscInt k, int *mark) {
  PetscFunctionBeginUser;
  PetscCheck(opts_.scheme == Scheme::kClassic, PETSC_COMM_SELF, PETSC_ERR_SUP,
             "-sph_scheme iad does not work with individual time steps (F on an active subset) "
             "yet: use a single-rate integrator, or -sph_scheme classic");
  PetscCall(PrepareNeighbours(y));
  std::fill(mark, mark + n_, 0);
  for (PetscInt i = 0; i < k; ++i) {
    mark[active[i]] = 1;
    for (const PetscInt *b = verlet_.begin(active[i]); b != verlet_.end(active[i]); ++b) mark[*b] = 1;
  }
  PetscFunctionReturn(0);
}

PetscErrorCode Hydro::GhostedActiveDensity(const double *y, const PetscInt *set, PetscInt k) {
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(ev_density, 0, 0, 0, 0));
  for (ThreadWork &w : work_) {
    w.failed = 0;
    w.uncovered = false;
  }
  const bool summation = opts_.density == DensityMethod::kSummation;
  // The set's list distances, written by its h solves for the passes over it.
  if (summation && list_r_.size() < (size_t)verlet_.entries()) list_r_.resize(verlet_.entries());
  store_list_r_ = summation;
#pragma omp parallel if (k >= kMinParallelActive)
  {
    const int t = omp_get_thread_num();
    ThreadWork &w = work_[t];
#pragma omp for schedule(dynamic, 32)
    for (PetscInt i = 0; i < k; ++i) {
      const PetscInt a = set[i];
      if (summation) {
        if (!w.failed && (this->*solve_)(a, t, aux_.h[a])) w.failed = 2;
      } else {
        ContinuityDensity(y, a, t);
      }
    }
  }
  store_list_r_ = false;
  PetscCall(DensityPassResult(&ghosted_uncovered_));
  ghosted_list_r_ = summation && !ghosted_uncovered_;
  PetscCall(PetscLogEventEnd(ev_density, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

PetscErrorCode Hydro::GhostedActiveState(const double *y, const PetscInt *set, PetscInt nset,
                                         const PetscInt *owned, PetscInt nowned, bool *rebuilt) {
  PetscFunctionBeginUser;
  // The ghosts' h are their owners' now: a set whose lists no longer cover some h gets new
  // lists, and the caller takes the set again from them (its members may differ).
  bool rebuild = ghosted_uncovered_;
  for (PetscInt i = 0; i < nset && !rebuild; ++i)
    if (!(aux_.h[set[i]] < verlet_.Coverage(set[i], disp_[set[i]], d_max_))) rebuild = true;
  ghosted_uncovered_ = false;
  *rebuilt = rebuild;
  if (rebuild) {
    PetscCall(RebuildNeighbours(true));
    ghosted_list_r_ = false;
    PetscFunctionReturn(0);
  }
  // The equation of state of the set (a ghost's P and c enter its pairs), the switch factors
  // of the owned ones solved here (a ghost's come from its owner).
  {
    OwnedPasses passes(this, set, nset);
    EquationOfState(y);
  }
  OwnedPasses passes(this, owned, nowned);
  SwitchFactors(y);
  PetscFunctionReturn(0);
}

}  // namespace sphark
