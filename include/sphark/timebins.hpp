// sphark/timebins.hpp — the baseline of the multirate work: a SWIFT-style kick-drift-kick
// leapfrog on power-of-two time bins (Springel 2005, MNRAS 364, 1105, §5; Schaller et al. 2024,
// MNRAS 530, 2378, §4 for SWIFT), in the same code and on the same F as -ts_type mri.
//
// Time line: integer ticks, level L steps 2^(max_level - L) ticks, level 0 the whole run
// (include/sphark/rate_classes.hpp). Each particle a keeps its step [t_begin, t_end), its
// acceleration and de/dt of its last kick, and its half-step velocity and energy. At every tick
// where some particles are due (the active set A):
//   drift    every position to the tick, x += v_half dt (exact: v_half is constant between a
//            particle's kicks); the inactive particles' v and e predicted to the tick from
//            their last kick, v = v_half + a (t - t_mid), as SWIFT does;
//   force    F on A alone (Hydro::RhsActive), at the drifted positions with v and e of A
//            predicted to the step end from the old kick (velocity-dependent dissipation);
//   kick 2   the active ones to the full step with the new force, v = v_half + a dt/2;
//   steps    new levels of A from dt_a = C h_a / v_sig,a, no longer than the tick allows (a
//            particle may lengthen its step only where the tick is on the longer step's grid);
//            the limiter (Saitoh & Makino 2009): at most -kdk_limiter levels slower than any
//            neighbour (one pass over the neighbours' levels as they stand: the active ones'
//            from their CFL steps, the others' current ones); the wake-up (Durier & Dalla
//            Vecchia 2012): an inactive neighbour whose level is too low for the fastest of its
//            active neighbours gets its step ended at the next tick of the demanded level, and
//            its half kick corrected to the shortened step, once;
//   kick 1   A to the half step, v_half = v + a dt_new/2.
// Who is due comes from per-level lists of particles (SWIFT's time bins): O(due + levels) per
// tick; the drift is one stream over N, the pair work O(due x neighbours) (Hydro::RhsActive).
// At the start of a time line (-kdk_fine_start, on by default) every particle takes the finest
// level in use: the initial state's levels would let cold gas next to a hot region step 4, 16,
// ... times longer than the hot gas whose pressure is about to reach it.
// Neighbours are the pairs of F, r_ab < max(h_a, h_b) (include/sphark/active_physics.hpp), not
// the Verlet lists with their skin, and neither the limiter nor the wake-up depends on the order
// of the particles: the levels and active sets are the same on any number of MPI ranks.
// Dissipation makes the forces velocity-dependent, so this is a leapfrog only approximately
// (docs/multirate.md): energy is conserved to the time-step error, momentum to round-off only
// where all particles share a step.
#pragma once

#include <petscts.h>

#include <cstdint>
#include <vector>

#include <memory>

#include "sphark/active_physics.hpp"
#include "sphark/hydro.hpp"

namespace sphark {

struct TimeBinOptions {
  PetscInt limiter = 2;        // -kdk_limiter: at most this many levels slower than a neighbour
  PetscBool wake = PETSC_TRUE; // -kdk_wake: wake-up of inactive particles (Durier & DV 2012)
  PetscInt max_level = 40;     // deepest level below the whole run's step
  PetscBool fine_start = PETSC_TRUE;  // -kdk_fine_start: every particle starts on the finest
                                      // level in use, and lengthens its step from there
};

struct TimeBinStats {
  std::int64_t ticks = 0;            // ticks at which some particles were due
  std::int64_t particle_updates = 0; // sum over ticks of the active particles
  std::int64_t woken = 0;            // wake-ups
  std::int64_t solved = 0;           // h and rho solves: the active particles and their neighbours
  std::int64_t pair_entries = 0;     // list entries visited by those solves and the force passes
  std::vector<std::int64_t> per_level;  // active particles per level, summed over ticks
};

class TimeBinKDK {
 public:
  // y: the state (the owned rows of the physics' layout; positions, velocities, energies at
  // t0), advanced in place to each due tick; the run covers [t0, t_end]. Collective over the
  // physics' ranks (every call below too).
  PetscErrorCode Setup(ActivePhysics *physics, const TimeBinOptions &opts, Vec y, double t0, double t_end);
  // One rank: the physics of hydro (HydroActivePhysics).
  PetscErrorCode Setup(Hydro *hydro, const TimeBinOptions &opts, Vec y, double t0, double t_end);
  // Advances to the next due tick; *t the time reached. The state in y is then the drifted and
  // predicted state at that time (the full-step values for the particles just kicked).
  PetscErrorCode Step(double *t);
  double time() const { return t0_ + dt_tick_ * (double)now_; }
  bool done() const { return now_ >= end_; }
  const TimeBinStats &stats() const { return stats_; }  // this rank's counts (ticks: all ranks')
  double last_step() const { return last_dt_; }
  // Each owned particle's level, and the particles due at the last tick (ascending).
  const std::vector<int> &levels() const { return level_; }
  const std::vector<PetscInt> &last_active() const { return active_; }

 private:
  PetscErrorCode Force(const std::vector<PetscInt> &active);
  PetscErrorCode NewSteps(const std::vector<PetscInt> &active);

  ActivePhysics *phys_ = nullptr;
  std::unique_ptr<HydroActivePhysics> own_phys_;  // Setup(Hydro *)
  TimeBinOptions opts_;
  Vec y_ = nullptr;
  double t0_ = 0, dt_tick_ = 0, last_dt_ = 0;
  std::int64_t now_ = 0, end_ = 0;
  int dim_ = 0, bs_ = 0;
  std::vector<double> v_half_, acc_, state_, f_;
  std::vector<std::int64_t> begin_, finish_;
  std::vector<int> level_;
  std::vector<int> kicked_;  // the fields of a row that are kicked (all but the position)
  // The particles on each level (active lists per level, as SWIFT keeps): a step starts on its
  // level's grid, so a particle's step ends at the first multiple of its level's ticks after
  // the current tick, and at a tick every member of each level whose grid it is on is due.
  // Finding who is due and when costs O(due + levels), not O(N).
  std::vector<std::vector<PetscInt>> members_;
  std::vector<PetscInt> slot_;    // a's place in members_[listed_[a]], -1 while not listed
  std::vector<int> listed_;       // the level whose members a is among
  void Relist(PetscInt a);        // moves a into the members of level_[a]
  std::vector<PetscInt> active_;     // the particles due at the current tick, by index
  std::vector<int> demand_;          // the wake-up: the fastest active neighbour's level (INT_MIN: none)
  std::vector<int> floor_;           // the wake-up: the level a source must exceed to wake b (INT_MAX: none)
  std::vector<PetscInt> candidates_; // the limiter: the active ones it may raise (below L_max - delta)
  std::vector<PetscInt> limited_;    // the active ones the limiter or the wake-up still asks about
  LimiterScratch limiter_;           // the limiter's working arrays
  std::vector<PetscInt> touched_;    // the particles whose demand_ was set
  TimeBinStats stats_;
};

// The TS type "kdkbins" (registered by RegisterTSTypes; src/integrators/ts_kdkbins.cpp): one
// due tick of TimeBinKDK per TS step. SetMultirateHydro (include/sphark/multirate.hpp) hands it
// the physics on one rank, SetTimeBinPhysics on several (DistributedActivePhysics,
// include/sphark/distributed_hydro.hpp); GetTimeBinStats gives its counters summed over the ranks
// (*is_kdk false for other types; collective).
PetscErrorCode GetTimeBinStats(TS ts, TimeBinStats *stats, PetscBool *is_kdk);
PetscErrorCode SetTimeBinPhysics(TS ts, ActivePhysics *physics);

// Counters summed over the ranks of physics (ticks are every rank's already). Collective.
PetscErrorCode SumTimeBinStats(const ActivePhysics &physics, TimeBinStats *stats);

}  // namespace sphark
