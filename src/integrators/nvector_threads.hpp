// integrators/nvector_threads.hpp — OpenMP-threaded vector operations for the N_Vector of
// N_VMake_Petsc (src/integrators/nvector_threads.cpp): results the same on any number of threads.
#pragma once

#include <petscsys.h>
#include <sundials/sundials_nvector.h>

namespace sphark::internal {

// Replaces the elementwise operations, the fused linear combination and scale-add-multi, and the
// weighted RMS norm in v's ops table by threaded loops (clones of v copy the table). Errors if v
// is not a PETSc N_Vector.
PetscErrorCode UseThreadedVectorOps(N_Vector v);

}  // namespace sphark::internal
