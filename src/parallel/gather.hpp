// Gathering a distributed state to every rank (include/sphark/problem.hpp, ViewState, GatherView:
// the scenes' error norms and the run's totals). O(N) memory on every rank. Snapshots are written
// collectively from each rank's own particles (HydroSnapshotWrite on the communicator).
#pragma once

#include <petscsys.h>

#include <cstdint>
#include <string>
#include <vector>

#include "sphark/hydro_snapshot.hpp"
#include "sphark/problem.hpp"

namespace sphark {

// Replaces the per-particle arrays of v (this rank's particles, global indices gid) by those of
// every particle, in global-index order, on every rank. Collective.
PetscErrorCode GatherStateView(MPI_Comm comm, const std::vector<std::int64_t> &gid, ProblemStateView *v);

// The same for one field of width values per particle. Collective.
PetscErrorCode GatherGlobalOrder(MPI_Comm comm, const std::vector<std::int64_t> &gid, int width,
                                 std::vector<double> *field);

}  // namespace sphark
