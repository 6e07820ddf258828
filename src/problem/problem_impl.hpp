// What a sphark::Problem holds (include/sphark/problem.hpp): shared by problem.cpp (particles,
// set-up, views, snapshots, monitors) and problem_ts.cpp (the TS callbacks).
#pragma once

#include <petscts.h>

#include <memory>
#include <string>
#include <vector>

#include "sphark/distributed_hydro.hpp"
#include "sphark/distributed_implicit.hpp"
#include "sphark/implicit_physics.hpp"
#include "sphark/neighbour_jacobian.hpp"
#include "sphark/problem.hpp"

namespace sphark {

struct Problem::Impl {
  MPI_Comm comm = PETSC_COMM_WORLD;
  const Problem *self = nullptr;

  // Physics and particles.
  HydroOptions ho;
  UnitSystem units;
  std::unique_ptr<Scene> scene;
  HydroInitialState init;   // masses, IDs, box (positions and fields are refreshed from Y)
  std::string source = "the particles";  // where the particles came from, for messages
  bool have_particles = false, set_up = false;
  StateLayout layout;
  Hydro hydro;               // one rank: all particles; more: the local set (owned + ghosts)
  // More than one rank (include/sphark/distributed_hydro.hpp): the owned particles' global
  // indices (their place in the one-rank order) and the distributed right-hand side.
  std::vector<std::int64_t> gid;
  std::unique_ptr<DistributedHydro> dist;
  std::unique_ptr<DistributedActivePhysics> dist_active;  // -ts_type kdkbins on the ranks
  PetscInt migrations = 0;    // Problem::Migrate calls that moved particles
  double last_imbalance = 1;  // max / mean cost at the last Migrate
  PetscLogEvent ev_migrate = 0;
  PetscInt local_count() const { return init.parts.size(); }  // owned particles
  // F, the auxiliaries and the CFL limit at the local rows y, on one rank or many (collective).
  PetscErrorCode HydroRhs(const double *y, double *f) { return dist ? dist->Rhs(y, f) : hydro.Rhs(y, f); }
  PetscErrorCode HydroAuxiliaries(const double *y, HydroAuxiliaries *aux) {
    return dist ? dist->Auxiliaries(y, aux) : hydro.Auxiliaries(y, aux);
  }
  PetscErrorCode HydroCfl(const double *y, double *dt) { return dist ? dist->CflTimeStep(y, dt) : hydro.CflTimeStep(y, dt); }
  ImplicitPhysics implicit;  // conduction, viscosity, cooling (when on); on one rank the one used
  std::unique_ptr<DistributedImplicit> dimplicit;  // more than one rank, implicit physics on
  // The implicit physics at the local rows, on one rank or many (collective).
  PetscErrorCode ImplicitRhs(const double *y, double *f, bool add) {
    if (dimplicit) return dimplicit->Rhs(y, f, add);
    implicit.Rhs(y, f, add);
    return 0;
  }
  PetscErrorCode ImplicitJacobianTimes(const double *y, const double *x, double *out) {
    if (dimplicit) return dimplicit->JacobianTimes(y, x, out);
    implicit.JacobianTimes(y, x, out);
    return 0;
  }
  PetscErrorCode ImplicitDiagonal(const double *y, double *d) {
    if (dimplicit) return dimplicit->Diagonal(y, d);
    implicit.Diagonal(y, d);
    return 0;
  }
  PetscErrorCode ImplicitStabilityLimit(const double *y, double *dt) {
    if (dimplicit) return dimplicit->StabilityLimit(y, dt);
    *dt = implicit.StabilityLimit(y);
    return 0;
  }
  PetscErrorCode ImplicitDiffusionNumber(double dt, double *number) {
    if (dimplicit) return dimplicit->DiffusionNumber(dt, number);
    *number = implicit.DiffusionNumber(dt);
    return 0;
  }
  bool ImplicitFrozen() const { return dimplicit ? dimplicit->frozen() : implicit.frozen(); }

  // The problem's TS options (SetFromOptions).
  double atol[5] = {0, 0, 0, 0, 0};  // -sph_atol_r, _v, _rho, _e, _alpha
  PetscBool atol_set[5] = {PETSC_FALSE, PETSC_FALSE, PETSC_FALSE, PETSC_FALSE, PETSC_FALSE};  // else -ts_atol
  PetscInt implicit_jacobian = 0;  // -sph_implicit_jacobian mf|coloring

  // The caller's terms added to F.
  std::vector<std::pair<ProblemTermFn, void *>> terms;

  // The TS it is attached to and what the callbacks need.
  TS ts = nullptr;
  Vec templ = nullptr;        // a state-shaped Vec (duplicated for work vectors)
  bool split = false;         // IMEX: the RHS function is F_E, the IFunction y' - F_I
  bool completed = false;     // the type-dependent set-up ran (TSSetFromOptions)
  std::string completed_type;
  std::vector<double> geometry_positions;  // positions the implicit geometry was taken at
  NeighbourJacobian coloured_jacobian;     // -sph_implicit_jacobian coloring
  Mat jacobian = nullptr;     // shell: shift I - dF_I/dY at jac_state
  Vec jac_state = nullptr;
  PetscReal jac_shift = 0;
  Vec full = nullptr, full_rhs = nullptr;  // work vectors of the split right-hand sides
  IS is_position = nullptr, is_momentum = nullptr;
  Vec momentum_now = nullptr;              // the momentum split as the leapfrog updates it
  PetscInt momentum_step = -1;
  Rejection rejected;
  // PETSc's TSMPRK (problem_mprk.cpp): the particles of the "slow", "slowbuffer" and "fast"
  // splits (fixed over a run; this rank's), their index sets, a full-length scratch F, the rows
  // computed (info: counts summed over the ranks, classes this rank's particles').
  struct MprkSplit {
    std::vector<int> given;          // SetMprkClasses (0 slow, 1 fast); empty: from the CFL steps
    std::vector<PetscInt> rows[3];   // slow (no fast particle within two list hops), buffer, fast
    std::int64_t total[3] = {0, 0, 0};  // rows of each split on all ranks
    IS is[3] = {nullptr, nullptr, nullptr};
    std::vector<double> f;
    ProblemMprkSplit info;
  } mprk;

  // The monitor (SetMonitor).
  ProblemMonitorOptions monitor;
  PetscInt64 monitor_next_index = 0;
  double monitor_t0 = 0;

  ~Impl();
  PetscErrorCode FreeTSObjects();

  // The TS glue (problem_ts.cpp).
  PetscErrorCode SamePositions(const PetscScalar *y, bool *same) const;  // on every rank (collective)
  void RecordPositions(const PetscScalar *y);
  PetscErrorCode FreezeGeometry(const PetscScalar *y);
  PetscErrorCode EnsureGeometry(const PetscScalar *y);
  // Whether F_I is affine in Y as the implicit stage solves see it: ImplicitPhysics::linear()
  // holds for a fixed geometry, which the solves have only with -sph_implicit_geometry frozen or
  // in a static medium. With the current geometry in a moving medium F_I depends on the
  // positions through the pairs: a Newton predictor with other positions than the stage's makes
  // one "linear" iteration evaluate F_I at the wrong geometry (a first-order error), so the
  // solve must iterate.
  bool ImplicitLinearInState() const;
  PetscErrorCode SetImplicitPart();
  PetscErrorCode SetSplits();
  PetscErrorCode SetFieldTolerances();
  PetscErrorCode CompleteForType(TS ts);
  // -ts_type auto (problem_auto.cpp): the type from the stable steps at the state of the last
  // CFL evaluation, written back as -ts_type; *dt0 follows a changed CFL.
  PetscErrorCode ChooseTSType(TS ts, double *dt0);
  // -ts_type mprk (problem_mprk.cpp): the slow/fast splits from the stable steps at Y (or the
  // given classes), their right-hand sides, the fixed step. Refuses what it cannot run.
  PetscErrorCode SetMprkSplits(TS ts);
  PetscErrorCode MprkRhs(int split, Vec U, Vec F);
  // The splits' index sets over this rank's rows, their functions and the step (collective).
  PetscErrorCode InstallMprkSplits(TS ts);
  // Each owned particle's split (0 slow, 1 buffer, 2 fast) while -ts_type mprk runs, else
  // empty; RestoreMprkSplits sets the splits again from them after a migration (collective).
  std::vector<int> MprkRoles() const;
  PetscErrorCode RestoreMprkSplits(TS ts, const std::vector<int> &role);
  PetscErrorCode AnyRank(bool cond, bool *any) const;  // cond on some rank (collective)
  // The step limit of TSMPRK from the stable steps of the last CFL evaluation: the slow rows'
  // smallest, and ratio times the fast rows' smallest (their substeps).
  PetscErrorCode MprkStepLimit(double *dt);
  // More than one rank: keeps this rank's particles (DecomposeByOrb) and sets up dist.
  PetscErrorCode Distribute();
};

}  // namespace sphark
