// sphark/multirate.hpp — multirate integration of the SPH equations by rate class, with
// SUNDIALS ARKODE's MRIStep (multirate infinitesimal GARK methods: Sandu 2019, SIAM J. Numer.
// Anal. 57, 2300; the explicit tables of Chinomona & Reynolds 2021 and MIS, Knoth & Wolke 1998).
//
// Classes. At the start of every slow step of length H the particles' stable steps
// dt_a = C h_a / v_sig,a are put on power-of-two levels below H (include/sphark/rate_classes.hpp,
// with the Saitoh & Makino 2009 limiter), and the levels into K = -mr_classes classes: class c
// steps at H / R^c (R = -mr_ratio, or 2^-mr_levels), a particle of level L in the least class c
// with R^c >= 2^L. H = 2^j min_a dt_a (capped by the stop time and -mr_dt_max), 2^j <= R^(K-1),
// j chosen at every step by the least estimated cost per unit time, (N + sum_a w_a n_a) / H, with
// n_a the particle's evaluations per slow step, w_a = 2 for a row outside the slowest class (its
// neighbours' h solves) and N for the classification's full F; j = 0 is one class. The
// right-hand side splits by rows, y' = sum_c f_c(y), f_c = F on the rows of class c (0 on the
// others), each evaluated on its rows only (Hydro::RhsActive: pair work O(active x neighbours)).
//
// Nesting (K >= 2). The outer MRIStep takes f_0 as its slow function. Its inner stepper is a
// custom MRIStepInnerStepper for classes >= 1, which integrates y' = sum_{c>=1} f_c(y) + r_0(t)
// (r_0 the forcing polynomial of the outer MRIStep, MRIStepInnerStepper_GetForcingData) with an
// MRIStep of its own: slow function f_1(y) + r_0(t), inner stepper the custom stepper of classes
// >= 2, and so on; the fastest class in use is integrated by an explicit ERK (-mr_fast_table)
// with right-hand side f_{K-1}(y) + r_{K-2}(t). Each level takes equal steps no longer than its
// class's step over every stage interval it is given. During a fast integration the slower
// particles move along the forcing polynomials, so a class sees its slower neighbours
// interpolated (not frozen), and the densities of those neighbours are recomputed there.
//
// Wake-up (Durier & Dalla Vecchia 2012, MNRAS 419, 465). After a slow step the stable steps are
// evaluated at its end; a particle whose stable step there is below -mr_wake x the step it took
// (a shock reached it during the step) is woken: the step is taken again from its start with
// that particle at least one level deeper (and at the level of its new stable step), its
// limiter neighbours following: the step is shortened at once for them, not at their next
// step. A slow step that goes unstable (a pressure or density gone bad: a signal outran the
// limiter's buffer) is taken again with H halved.
//
// Order and conservation. The MRI-GARK coupling's order (3 for ERK33a and MIS-KW3, 4 for
// ERK45a) holds if the inner method has at least that order, at every level of the nesting;
// tested in tests/test_multirate.cpp (two and three fixed classes).
// Like every Runge-Kutta method applied to SPH, momentum is conserved to round-off only when
// every stage sums the pair forces antisymmetrically; with several classes the faster rows see
// pair forces from stages the slower rows never see, so momentum and energy are conserved to the
// method's truncation error, not to round-off (the bound is measured in the tests).
//
// Ranks. The physics is an ActivePhysics (include/sphark/active_physics.hpp): Hydro's on one
// rank, DistributedActivePhysics on several, each rank stepping the rows it owns. Every
// decision is a function of the state, not of the rank count: the smallest stable step and the
// cost estimate's level counts are reduced over the ranks (a min, integer sums), the limiter runs
// over the pairs of the classification's full F (r_ab < max(h_a, h_b); ActivePhysics::PartnerMax,
// the same pairs as Hydro::scatter's on one rank), the classes in use, the deepest forced level
// and the woken count are reduced, and a class's F is called on every rank when the class has
// rows on any (RhsActive is collective). So the classes, steps and particle updates are those of
// one rank, and the final state agrees with one rank's to the h solve's rounding
// (tests/test_parallel.cpp). IMEX-MRI (SetImplicit) runs on one rank only.
//
// Error control. In SUNDIALS 6.4.1 MRIStep has no adaptive slow step (it arrived in 7.x): the
// slow step is set here, from the CFL condition, and the inner integration is at fixed steps; the
// tolerances are not used for the step choice.
#pragma once

#include <petscts.h>
#include <sundials/sundials_types.h>  // before the N_Vector header (sunindextype)
#include <sundials/sundials_nvector.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "sphark/active_physics.hpp"
#include "sphark/hydro.hpp"

namespace sphark {

// The multirate settings (the -mr_* options).
struct MultirateOptions {
  // -mr_classes: rate classes, nested (at most kMaxClasses). 2: one MRIStep whose inner ERK
  // integrates the fast class. K > 2: MRIStep levels nested through custom inner steppers
  // (MRIStepInnerStepper), each class the slow part for the next faster one, the fastest
  // integrated by the inner ERK.
  PetscInt classes = 2;
  // -mr_levels: each class steps at most 2^levels times faster than the next slower one
  // (fast step >= slow step / 2^(levels (classes - 1)) in all).
  PetscInt levels = 2;
  // -mr_ratio: the ratio of a class's step to the next faster class's, any integer >= 2; 0:
  // 2^levels.
  PetscInt ratio = 0;
  // -mr_limiter: at most this many levels slower than a neighbour. 1 by measurement: on Sedov
  // 3-D at 32^3 it gives 2.7 M particle updates and no redone step, against 4.1 M and 7 of 11
  // redone with 2 (the neighbours of the fast class join it before the shock reaches them).
  PetscInt limiter = 1;
  char coupling[64] = "ARKODE_MRI_GARK_ERK33a";      // -mr_coupling: MRIStep coupling table
  char fast_table[64] = "ARKODE_BOGACKI_SHAMPINE_4_2_3";  // -mr_fast_table: inner ERK table
  // -mr_imex_coupling: the IMEX-MRI-GARK coupling of the slowest level when implicit physics is
  // on (SetImplicit): ARKODE_IMEX_MRI_GARK3a, _3b (order 3) or ARKODE_IMEX_MRI_GARK4 (4).
  char imex_coupling[64] = "ARKODE_IMEX_MRI_GARK3b";
  double dt_max = 0;            // -mr_dt_max: cap of the slow step (0: none)
  double wake_safety = 0.5;     // -mr_wake: a particle with dt_a < wake x its step at the step end wakes
  PetscInt max_redo = 4;        // retries of one slow step for wake-ups
};

constexpr int kMaxClasses = 8;

// Reads -mr_classes, -mr_levels, -mr_limiter, -mr_coupling, -mr_fast_table, -mr_wake,
// -mr_dt_max (listed by -help) in their own section, or inside an open options section (a TS
// type's setfromoptions); both check them (MultirateOptionsCheck: a one-line message per bad
// value).
PetscErrorCode MultirateOptionsFromCommandLine(MultirateOptions *opts);
PetscErrorCode MultirateOptionsRead(PetscOptionItems *PetscOptionsObject, MultirateOptions *opts);
PetscErrorCode MultirateOptionsCheck(const MultirateOptions &opts);

// Counters of a multirate run. MultirateMRI::stats() has this rank's particle counts
// (particle_updates, full_rhs_rows, fast_particle_steps, class_particles) and everyone's steps,
// evaluations and wake-ups; SumMultirateStats sums the former over the ranks.
struct MultirateStats {
  std::int64_t slow_steps = 0;       // accepted slow steps
  std::int64_t redone = 0;           // slow steps taken again after a wake-up
  std::int64_t woken = 0;            // particles woken (counted per wake-up)
  std::int64_t unstable = 0;         // of the redone steps, those that went unstable (H halved)
  std::int64_t fast_steps = 0;       // steps of the fastest class in use (redone steps included)
  std::int64_t slow_evals = 0, fast_evals = 0;  // right-hand-side evaluations: slowest class, others
  std::int64_t particle_updates = 0; // rows of F computed (sum over evaluations of active rows)
  std::int64_t full_rhs_rows = 0;    // of these, rows in the inner steppers' full right-hand sides
  std::int64_t fast_particle_steps = 0;  // sum over accepted slow steps of the non-slowest classes' size
  // Per class in use, counted from the slowest (0): steps taken, F evaluations, and the sum over
  // accepted slow steps of the class's size.
  std::int64_t class_steps[kMaxClasses] = {};
  std::int64_t class_evals[kMaxClasses] = {};
  std::int64_t class_particles[kMaxClasses] = {};
  // IMEX-MRI (SetImplicit): evaluations of the slow implicit part (every row), Newton and Krylov
  // iterations of its stage solves, and Newton convergence failures.
  std::int64_t implicit_evals = 0, newton_iters = 0, krylov_iters = 0, newton_fails = 0;
};

namespace internal {
struct ImplicitStages;  // src/integrators/implicit_stages.hpp
}

class MultirateMRI {
 public:
  MultirateMRI() = default;
  MultirateMRI(const MultirateMRI &) = delete;
  MultirateMRI &operator=(const MultirateMRI &) = delete;
  ~MultirateMRI();

  // physics: the physics (set up); y: the state (the owned rows of its layout, on its
  // communicator), stepped in place. The settings are fixed here. Collective over the
  // physics' ranks (every call below too).
  PetscErrorCode Setup(ActivePhysics *physics, const MultirateOptions &opts, Vec y, double t0);
  // One rank: the physics of hydro (HydroActivePhysics).
  PetscErrorCode Setup(Hydro *hydro, const MultirateOptions &opts, Vec y, double t0);
  // IMEX-MRI (before Setup; nullptr: explicit): the slowest level becomes an IMEX-MRI-GARK
  // MRIStep (opts.imex_coupling) whose slow implicit function is stages' f_I (every row: the
  // implicit physics of all particles), solved by its Newton-Krylov settings; rtol, atol and
  // vatol (may be null) are the Newton solves' tolerances. The hydro classes stay explicit.
  void SetImplicit(internal::ImplicitStages *stages, double rtol, double atol, Vec vatol) {
    implicit_ = stages;
    rtol_ = rtol;
    atol_ = atol;
    vatol_ = vatol;
  }
  internal::ImplicitStages *implicit() const { return implicit_; }

  // Fixes the classes for the whole run instead of choosing them at every step, and the slow
  // step H (> 0). For convergence studies: the splitting must not change as H is refined.
  // fast[a] true: the fast class (class 1, step H / 2^levels).
  void FixClasses(const std::vector<char> &fast, double H);
  // cls[a] in [0, classes): class c steps at H / R^c (R = -mr_ratio, or 2^levels). On several
  // ranks, one entry per owned particle.
  void FixClasses(const std::vector<int> &cls, double H);

  // One slow step (its end no later than t_stop). Returns the time reached in *t.
  PetscErrorCode Step(double t_stop, double *t);
  // Steps until t_stop.
  PetscErrorCode Evolve(double t_stop);

  double time() const { return t_; }
  // The state was changed from outside, or the time moved (a new solve, a rollback): the next
  // step classifies afresh at (t, the state).
  void Restart(double t) {
    t_ = t;
    dt_fresh_ = false;
  }
  const MultirateStats &stats() const { return stats_; }
  // The class of every particle in the last accepted step (1: not the slowest).
  const std::vector<char> &fast() const { return fast_; }
  // The class in use of every particle in the last accepted step (0: slowest), and their number.
  const std::vector<int> &classes() const { return class_; }
  int classes_in_use() const { return depth_; }
  double last_slow_step() const { return H_; }
  // The stable step of every particle at the end of the last accepted step (classes chosen
  // from the stable steps only; empty with FixClasses), and the step particle a took in it.
  const std::vector<double> &stable_steps() const { return dt_; }
  double particle_step(PetscInt a) const { return h_[class_[a]]; }
  // log2 of the last step's ratio of slow to fastest step (0: one class).
  int last_ratio() const { return ratio_; }

  // Internal (public for the C callbacks): the right-hand side of class d in use (F on its
  // rows, plus the forcing of the slower classes for d > 0), the integration of classes >= d
  // over [t0, tout] (the inner stepper of class d - 1), and the full right-hand side of
  // classes >= d.
  int ClassRhs(int d, double t, N_Vector y, N_Vector f);
  int EvolveClass(int d, double t0, double tout, N_Vector y);
  int InnerFullRhs(int d, double t, N_Vector y, N_Vector f);
  int ImplicitRhs(double t, N_Vector y, N_Vector f);  // f = f_I(y), every row

  struct Level {
    MultirateMRI *self;
    int d;
  };

 private:
  PetscErrorCode Classify(const double *y, double t_stop, int j_cap);
  double Ratio() const;
  int ClassOfLevel(int L) const;
  int DeepestLevel() const;
  PetscErrorCode GroupClasses(const std::vector<int> &cls, int step_levels);
  PetscErrorCode StableSteps(const double *y);
  PetscErrorCode LimitLevels();
  PetscErrorCode RhsRows(const double *y, const std::vector<PetscInt> &rows, std::int64_t rows_all, double *f);
  void Free();

  ActivePhysics *phys_ = nullptr;
  std::unique_ptr<HydroActivePhysics> own_phys_;  // Setup(Hydro *)
  MPI_Comm comm_ = MPI_COMM_SELF;  // the physics' (SUNContext_Create keeps a pointer to it)
  MultirateOptions opts_;
  Vec y_ = nullptr, y_start_ = nullptr;
  double t_ = 0, H_ = 0;
  int ratio_ = 0;                 // this step's fastest step is H / 2^ratio_
  int j_best_ = 0;                // this step's H is 2^j_best_ times the smallest stable step
  void *sunctx_ = nullptr;  // SUNContext
  N_Vector ny_ = nullptr;
  // Per nesting level d (0: the slowest class): the MRIStep of level d (d < classes - 1, inner
  // stepper stepper_[d + 1]), the ERK of level d when it is the fastest in use (d >= 1), and
  // the custom inner stepper that integrates levels >= d (d >= 1).
  std::vector<void *> mri_, erk_, stepper_;
  std::vector<Level> level_ctx_;
  bool fixed_ = false;
  double fixed_H_ = 0;
  std::vector<int> fixed_class_;
  std::vector<char> fast_;
  std::vector<int> class_;        // class in use per particle (0 .. depth_ - 1)
  int depth_ = 1;                 // classes in use this step
  std::vector<std::vector<PetscInt>> rows_;     // rows of each class in use
  std::vector<std::vector<PetscInt>> rows_ge_;  // rows of the classes in use >= d
  std::vector<std::int64_t> count_, count_ge_;  // the same counted over all ranks
  std::vector<PetscInt> candidates_;            // the limiter's: the particles it may raise
  LimiterScratch limiter_;                      // and its working arrays
  std::vector<double> h_;         // the step of each class in use
  std::vector<double> dt_;        // stable step per particle at the last classification
  std::vector<double> dt_start_;  // the same at the start of the current step (for a redo)
  bool dt_fresh_ = false;         // dt_ describes the current state (no F needed to classify)
  std::vector<int> level_;        // power-of-two level below H per particle
  std::vector<int> forced_;       // woken in a redo of this step: at least this level (-1: none)
  MultirateStats stats_;
  PetscErrorCode error_ = 0;      // the PETSc error a callback met
  internal::ImplicitStages *implicit_ = nullptr;  // IMEX-MRI: the slow implicit part's solves
  double rtol_ = 0, atol_ = 0;
  Vec vatol_ = nullptr;
};

// The TS type "mri" (registered by RegisterTSTypes; src/integrators/ts_mri.cpp): one slow step
// of MultirateMRI per TS step. SetMultirateHydro hands it the physics (a no-op for other
// types); GetMultirateStats gives its counters (*is_mri false for other types).
PetscErrorCode SetMultirateHydro(TS ts, Hydro *hydro);
// More than one rank: the distributed physics (DistributedActivePhysics,
// include/sphark/distributed_hydro.hpp), used instead of the Hydro; a no-op for other types.
PetscErrorCode SetMultiratePhysics(TS ts, ActivePhysics *physics);
// The counters summed over the ranks (collective).
PetscErrorCode GetMultirateStats(TS ts, MultirateStats *stats, PetscBool *is_mri);
// This rank's particle counts of stats summed over the ranks of physics (the other counters
// are every rank's already). Collective.
PetscErrorCode SumMultirateStats(const ActivePhysics &physics, MultirateStats *stats);
// Fixes the classes (cls[a] in [0, classes)) and the slow step H of the TS type "mri" for its
// next solves (MultirateMRI::FixClasses; for convergence studies); a no-op for other types.
PetscErrorCode FixMultirateClasses(TS ts, const std::vector<int> &cls, double H);

}  // namespace sphark
