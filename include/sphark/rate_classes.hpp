// sphark/rate_classes.hpp — individual time steps: particles grouped by their own stable step
// into power-of-two levels, and the time-step limiter.
//
// Levels. Level 0 is the slowest class, with the base step dt_0; level L steps at dt_0 / 2^L.
// A particle with stable step dt_a (its CFL step C h_a / v_sig,a, Monaghan 1997, J. Comput.
// Phys. 136, 298, eq. 4.6, and the explicit diffusion limit where one is on) goes to the lowest
// level whose step does not exceed dt_a: L_a = max(0, ceil(log2(dt_0 / dt_a))), the usual
// time-bin assignment of GADGET-2 (Springel 2005, MNRAS 364, 1105, §5) and SWIFT.
//
// Limiter. Saitoh & Makino (2009, ApJ 697, L99, §2): a particle's step may be at most 2^Δ times
// that of any neighbour (they use Δ = 2, a factor 4), so that a shock cannot run into a particle
// on a long step. LimitLevels raises levels until L_a >= L_b - Δ for every neighbour pair.
// Durier & Dalla Vecchia (2012, MNRAS 419, 465, §3): limiting the *new* steps is not enough; a
// particle in the middle of a long step must be woken — its step shortened at once — when a
// neighbour's new level demands it. WakeUp does that on an integer time line.
//
// Integer time line (as SWIFT's): ticks, with level L's step 2^(max_level - L) ticks and the
// base step 2^max_level ticks. A particle at level L is due at tick t when t is a multiple of
// its step.
#pragma once

#include <petscsys.h>

#include <cstdint>
#include <vector>

namespace sphark {

// Neighbour pairs as compressed rows: the neighbours of a are index[offset[a] .. offset[a+1]).
struct NeighbourRows {
  const PetscInt *offset = nullptr;
  const PetscInt *index = nullptr;
};

// The level of a stable step dt for the base step dt0 (dt0 / 2^L <= dt), capped at max_level.
// dt <= 0 or not finite gives max_level.
int LevelOfStep(double dt, double dt0, int max_level);

// Levels of n particles from their stable steps; returns the number capped at max_level (their
// stable steps are shorter than the deepest level's step: the base step must shrink).
PetscInt AssignLevels(const double *dt, PetscInt n, double dt0, int max_level, int *level);

// Saitoh & Makino (2009): raises levels until level[a] >= level[b] - max_diff for every pair
// (a, b) in rows (which need not be symmetric: both directions of every listed pair are
// limited). Levels never exceed the largest level present. Returns the number of particles
// raised. Cost O(n + pairs) per sweep; sweeps repeat until nothing changes (at most
// max level / max_diff + 1).
PetscInt LimitLevels(PetscInt n, NeighbourRows rows, int max_diff, int *level);

// Integer time line of the levels.
inline std::int64_t LevelTicks(int level, int max_level) {
  return std::int64_t(1) << (max_level - level);
}

// Durier & Dalla Vecchia (2012) wake-up at tick `now` of particles in the middle of a step.
// Particle a has level[a] and its current step ends at step_end[a] (> now for a particle
// inactive at `now`). For every pair (a, b) with b due at now (step_end[b] == now or b's new
// level just assigned: `due[b]` true) and level[b] - max_diff > level[a], a is woken: its level
// becomes level[b] - max_diff and its step ends at the first tick after `now` on the new
// level's grid, which is never later than the old end. Returns the particles woken (each once),
// in index order.
std::vector<PetscInt> WakeUp(PetscInt n, NeighbourRows rows, int max_diff, int max_level,
                             std::int64_t now, const bool *due, int *level,
                             std::int64_t *step_end);

}  // namespace sphark
