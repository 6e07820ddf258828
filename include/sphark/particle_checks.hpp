// sphark/particle_checks.hpp — checks of a particle set before a solver uses it, and the memory a
// run needs: degenerate sets (coincident particles, too few for the kernel's neighbours, all on
// a plane or a line) give wrong answers (NaN densities, an h solve that cannot converge), so
// they are refused with a message naming the particles.
#pragma once

#include <petscsys.h>

#include "sphark/particles.hpp"

namespace sphark {

// Errors if two particles share a position, if there are fewer than min_count particles, or
// if a set in d > 1 dimensions lies on a (d-1)-dimensional plane (or a line). `what` names the
// source in the messages ("the initial conditions", a file name).
PetscErrorCode CheckParticleSet(const ParticleSet &parts, PetscInt64 min_count, const char *what);

// Errors unless bytes (the estimate of what a run of n particles allocates) fit in the memory
// the system has available (MemAvailable of /proc/meminfo; no check where it is unknown).
PetscErrorCode CheckMemory(double bytes, PetscInt64 n, const char *what);

}  // namespace sphark
