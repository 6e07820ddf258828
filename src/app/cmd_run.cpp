// `sphark run`: a hydrodynamics run as one TSSolve.
//
//   options -> scene (or a snapshot) -> state Vec Y -> TS with F = the SPH right-hand side, the
//   CFL limit and the position/momentum splits -> TSSolve from snapshot time to snapshot time
//   -> snapshots, conservation and error norms -> integrator statistics.
#include <petscts.h>
#include <petsctime.h>
#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "app/cli.hpp"
#include "app/commands.hpp"
#include "app/resume.hpp"
#include "app/signals.hpp"
#include "sphark/checkpoint.hpp"
#include "sphark/hydro.hpp"
#include "sphark/hydro_snapshot.hpp"
#include "sphark/implicit_physics.hpp"
#include "sphark/integrators.hpp"
#include "sphark/multirate.hpp"
#include "sphark/neighbour_jacobian.hpp"
#include "sphark/particle_checks.hpp"
#include "sphark/progress.hpp"
#include "sphark/scene.hpp"

namespace sphark {
namespace {

// Settings of the run command that are not physics or integrator settings.
struct RunOptions {
  char scene[64] = "sod1d";                      // -scene
  char input[PETSC_MAX_PATH_LEN] = "";           // -i: start from this snapshot
  char snapshot_dir[PETSC_MAX_PATH_LEN] = "out"; // -snapshot_dir
  double snapshot_dt = 0;                        // -snapshot_dt: 0 = first and last only
  double atol[4] = {0, 0, 0, 0};                 // -sph_atol_r, _v, _rho, _e
  PetscBool atol_set[4] = {PETSC_FALSE, PETSC_FALSE, PETSC_FALSE, PETSC_FALSE};  // else -ts_atol
  double progress_s = 5;                         // -sph_progress: seconds between lines
  PetscInt implicit_jacobian = 0;                // -sph_implicit_jacobian mf|coloring
  PetscBool snapshot_dt_set = PETSC_FALSE;
  char restart[PETSC_MAX_PATH_LEN] = "";         // -restart: resume from this checkpoint
  PetscBool snapshot_overwrite = PETSC_FALSE;    // -snapshot_overwrite: replace old snapshots
  double checkpoint_wall = 0;                    // -checkpoint_wall: seconds between checkpoints
  double energy_tolerance = 0.01;                // -sph_energy_tolerance: warn above this
  double jitter = 0;                             // -scene_jitter: noise on the scene's lattice
  PetscInt jitter_seed = 1;                      // -scene_jitter_seed
};
const char *const kJacobianNames[] = {"mf", "coloring"};

// Everything the TS callbacks need.
struct RunContext {
  Hydro hydro;
  ImplicitPhysics implicit;  // conduction, viscosity, cooling (when on)
  bool split = false;        // IMEX: the RHS function is F_E, the IFunction y' - F_I
  std::vector<double> geometry_positions;  // positions the implicit geometry was taken at
  NeighbourJacobian coloured_jacobian;     // -sph_implicit_jacobian coloring
  Mat jacobian = nullptr;    // shell: shift I - dF_I/dY at jac_state
  Vec jac_state = nullptr;
  PetscReal jac_shift = 0;
  StateLayout layout;
  std::unique_ptr<Scene> scene;
  HydroInitialState init;  // masses, IDs, box (positions and fields are refreshed from Y)
  TS ts = nullptr;
  Vec full = nullptr, full_rhs = nullptr;  // work vectors of the split right-hand sides
  IS is_position = nullptr, is_momentum = nullptr;
  Vec momentum_now = nullptr;              // the momentum split as the leapfrog updates it
  PetscInt momentum_step = -1;
  PetscLogDouble start = 0, last_progress = 0;
  double progress_s = 5;
  double t_begin = 0, t_end = 0;           // the run's simulated time span (for the progress)
  // Snapshots and checkpoints (include/sphark/checkpoint.hpp).
  RunPosition position;           // output schedule, end time, energy at the start, TS type
  SnapshotParameters params;      // the run's settings, stored in every snapshot
  SnapshotInfo info;              // units and the scheme's record (SWIFT's groups)
  std::string dir, name;          // snapshot folder and base name
  PetscInt64 next_index = 0;      // the snapshot the integration is heading for
  double checkpoint_wall = 0;     // seconds of wall time between checkpoints (0: none)
  PetscLogDouble last_checkpoint = 0;
  int interrupted = 0;            // the signal that stopped the run
  // The last state the domain check rejected: which particle, which quantity (for a diagnosis).
  struct {
    PetscInt particle = -1;
    const char *quantity = "";
    double value = 0, time = 0;
    PetscInt count = 0;
  } rejected;
};

// Whether the positions in y are those the implicit physics' geometry was taken at.
bool SamePositions(const RunContext &c, const PetscScalar *y) {
  const StateLayout &L = c.layout;
  if (c.geometry_positions.size() != (size_t)c.hydro.size() * L.dim) return false;
  for (PetscInt a = 0; a < c.hydro.size(); ++a)
    for (int k = 0; k < L.dim; ++k)
      if (y[(size_t)a * L.bs + L.r + k] != c.geometry_positions[(size_t)a * L.dim + k]) return false;
  return true;
}

void RecordPositions(RunContext *c, const PetscScalar *y) {
  const StateLayout &L = c->layout;
  c->geometry_positions.resize((size_t)c->hydro.size() * L.dim);
  for (PetscInt a = 0; a < c->hydro.size(); ++a)
    for (int k = 0; k < L.dim; ++k)
      c->geometry_positions[(size_t)a * L.dim + k] = y[(size_t)a * L.bs + L.r + k];
}

// The implicit physics takes the geometry of the hydro's evaluation at y.
PetscErrorCode FreezeGeometry(RunContext *c, const PetscScalar *y) {
  PetscFunctionBeginUser;
  PetscCall(c->implicit.Freeze(c->hydro));
  RecordPositions(c, y);
  PetscFunctionReturn(0);
}

// F(t, Y): the SPH right-hand side; with an IMEX split only its explicit part F_E. Either way
// the implicit physics takes its geometry from this evaluation.
PetscErrorCode FormRhs(TS, PetscReal, Vec Y, Vec F, void *ctx) {
  PetscFunctionBeginUser;
  RunContext *c = (RunContext *)ctx;
  const PetscScalar *y;
  PetscScalar *f;
  PetscCall(VecGetArrayRead(Y, &y));
  PetscCall(VecGetArray(F, &f));
  PetscErrorCode ierr = c->hydro.Rhs(y, f);
  if (!ierr && c->implicit.active()) {
    ierr = FreezeGeometry(c, y);
    if (!ierr && !c->split) c->implicit.Rhs(y, f, true);
  }
  PetscCall(VecRestoreArray(F, &f));
  PetscCall(VecRestoreArrayRead(Y, &y));
  PetscCall(ierr);
  PetscFunctionReturn(0);
}

// The implicit physics' geometry for an evaluation at y: with -sph_implicit_geometry current
// (default) always that of y's positions (F_I is then a pure function of Y, at the cost of a
// density pass whenever the positions change); with frozen the last explicit evaluation's, from
// y itself if there was none yet.
PetscErrorCode EnsureGeometry(RunContext *c, const PetscScalar *y) {
  PetscFunctionBeginUser;
  const bool current = c->hydro.options().implicit_geometry_current;
  if (c->implicit.frozen() && (!current || SamePositions(*c, y))) PetscFunctionReturn(0);
  PetscCall(c->hydro.Auxiliaries(y, nullptr));
  PetscCall(FreezeGeometry(c, y));
  PetscFunctionReturn(0);
}

// IMEX: the implicit part as an IFunction, G(t, Y, Y') = Y' - F_I(Y).
PetscErrorCode FormIFunction(TS, PetscReal, Vec Y, Vec Ydot, Vec G, void *ctx) {
  PetscFunctionBeginUser;
  RunContext *c = (RunContext *)ctx;
  const PetscScalar *y;
  PetscScalar *g;
  PetscCall(VecGetArrayRead(Y, &y));
  PetscErrorCode ierr = EnsureGeometry(c, y);
  PetscCall(VecGetArray(G, &g));
  if (!ierr) c->implicit.Rhs(y, g, false);
  PetscCall(VecRestoreArray(G, &g));
  PetscCall(VecRestoreArrayRead(Y, &y));
  PetscCall(ierr);
  PetscCall(VecAYPX(G, -1, Ydot));
  PetscFunctionReturn(0);
}

// IMEX: dG/dY + shift dG/dY' = shift I - dF_I/dY, as a shell matrix applied at the stored Y.
PetscErrorCode FormIJacobian(TS, PetscReal, Vec Y, Vec, PetscReal shift, Mat A, Mat, void *ctx) {
  PetscFunctionBeginUser;
  RunContext *c = (RunContext *)ctx;
  const PetscScalar *y;
  PetscCall(VecCopy(Y, c->jac_state));
  PetscCall(VecGetArrayRead(Y, &y));
  PetscErrorCode ierr = EnsureGeometry(c, y);
  PetscCall(VecRestoreArrayRead(Y, &y));
  PetscCall(ierr);
  c->jac_shift = shift;
  PetscCall(MatAssemblyBegin(A, MAT_FINAL_ASSEMBLY));  // a new state for PC set-up
  PetscCall(MatAssemblyEnd(A, MAT_FINAL_ASSEMBLY));
  PetscFunctionReturn(0);
}

PetscErrorCode JacobianMult(Mat A, Vec X, Vec Out) {
  PetscFunctionBeginUser;
  RunContext *c;
  PetscCall(MatShellGetContext(A, &c));
  const PetscScalar *y, *x;
  PetscScalar *out;
  PetscCall(VecGetArrayRead(c->jac_state, &y));
  PetscCall(VecGetArrayRead(X, &x));
  PetscCall(VecGetArray(Out, &out));
  c->implicit.JacobianTimes(y, x, out);
  PetscCall(VecRestoreArray(Out, &out));
  PetscCall(VecRestoreArrayRead(X, &x));
  PetscCall(VecRestoreArrayRead(c->jac_state, &y));
  PetscCall(VecAYPX(Out, -1, X));       // X - J X ...
  PetscCall(VecAXPY(Out, c->jac_shift - 1, X));  // ... + (shift - 1) X = shift X - J X
  PetscFunctionReturn(0);
}

PetscErrorCode JacobianDiagonal(Mat A, Vec D) {
  PetscFunctionBeginUser;
  RunContext *c;
  PetscCall(MatShellGetContext(A, &c));
  const PetscScalar *y;
  PetscScalar *d;
  PetscCall(VecGetArrayRead(c->jac_state, &y));
  PetscCall(VecGetArray(D, &d));
  c->implicit.Diagonal(y, d);
  const PetscInt len = c->hydro.size() * c->layout.bs;
  for (PetscInt i = 0; i < len; ++i) d[i] = c->jac_shift - d[i];
  PetscCall(VecRestoreArray(D, &d));
  PetscCall(VecRestoreArrayRead(c->jac_state, &y));
  PetscFunctionReturn(0);
}

// With an IMEX method: the implicit part as IFunction + IJacobian (a shell with the analytic
// product and diagonal, so -pc_type jacobi works). Errors if nothing implicit is on.
PetscErrorCode SetImplicitPart(RunContext &c, Vec Y) {
  PetscFunctionBeginUser;
  PetscBool imex;
  TSType type;
  PetscCall(UsesImplicitSplit(c.ts, &imex));
  PetscCall(TSGetType(c.ts, &type));
  c.split = imex;
  if (!imex) PetscFunctionReturn(0);
  PetscCheck(c.implicit.active(), PETSC_COMM_WORLD, PETSC_ERR_ARG_INCOMP,
             "TS %s%s is an IMEX method, but no implicit physics is on: give -sph_conductivity, "
             "-sph_viscosity or -sph_cooling_rate, or choose an explicit method",
             type, std::string(type) == "arkode" ? " -arkode_imex" : "");
  PetscInt local;
  PetscCall(VecGetLocalSize(Y, &local));
  PetscCall(VecDuplicate(Y, &c.jac_state));
  PetscCall(MatCreateShell(PETSC_COMM_WORLD, local, local, PETSC_DETERMINE, PETSC_DETERMINE, &c,
                           &c.jacobian));
  PetscCall(MatShellSetOperation(c.jacobian, MATOP_MULT, (void (*)(void))JacobianMult));
  PetscCall(MatShellSetOperation(c.jacobian, MATOP_GET_DIAGONAL, (void (*)(void))JacobianDiagonal));
  PetscCall(TSSetIFunction(c.ts, nullptr, FormIFunction, &c));
  PetscCall(TSSetIJacobian(c.ts, c.jacobian, c.jacobian, FormIJacobian, &c));
  PetscBool arkimex;
  PetscCall(PetscObjectTypeCompare((PetscObject)c.ts, TSARKIMEX, &arkimex));
  if (arkimex) {  // PETSc's Newton-Krylov: Jacobi-preconditioned GMRES, one linear solve when
                  // the implicit part is linear; the -snes_*/-ksp_*/-pc_* options still win
    SNES snes;
    KSP ksp;
    PC pc;
    PetscCall(TSGetSNES(c.ts, &snes));
    if (c.implicit.linear()) PetscCall(SNESSetType(snes, SNESKSPONLY));
    PetscCall(SNESGetKSP(snes, &ksp));
    PetscCall(KSPSetType(ksp, KSPGMRES));
    PetscCall(KSPGetPC(ksp, &pc));
    PetscCall(PCSetType(pc, PCJACOBI));
    PetscCall(SNESSetFromOptions(snes));
  }
  PetscFunctionReturn(0);
}

// Position split of the leapfrog (basicsymplectic): dr/dt = v, from the momentum split p.
PetscErrorCode FormPositionRhs(TS, PetscReal, Vec p, Vec rdot, void *ctx) {
  PetscFunctionBeginUser;
  RunContext *c = (RunContext *)ctx;
  // The integrator updates p in place during a step: the momentum RHS of the next stage reads it.
  PetscCall(TSGetStepNumber(c->ts, &c->momentum_step));
  c->momentum_now = p;
  const StateLayout &L = c->layout;
  const int np = L.bs - L.dim;  // values per particle in the momentum split: v, [rho], [e]
  const PetscScalar *pv;
  PetscScalar *out;
  PetscCall(VecGetArrayRead(p, &pv));
  PetscCall(VecGetArray(rdot, &out));
  for (PetscInt a = 0; a < c->hydro.size(); ++a)
    for (int k = 0; k < L.dim; ++k) out[(size_t)a * L.dim + k] = pv[(size_t)a * np + k];
  PetscCall(VecRestoreArray(rdot, &out));
  PetscCall(VecRestoreArrayRead(p, &pv));
  PetscFunctionReturn(0);
}

// Momentum split: dv/dt, [drho/dt], [de/dt] at the positions q and the current momentum split.
PetscErrorCode FormMomentumRhs(TS, PetscReal t, Vec q, Vec pdot, void *ctx) {
  PetscFunctionBeginUser;
  RunContext *c = (RunContext *)ctx;
  Vec sol;
  PetscInt step;
  PetscCall(TSGetSolution(c->ts, &sol));
  PetscCall(TSGetStepNumber(c->ts, &step));
  PetscCall(VecCopy(sol, c->full));
  PetscCall(VecISCopy(c->full, c->is_position, SCATTER_FORWARD, q));
  if (c->momentum_now && c->momentum_step == step)
    PetscCall(VecISCopy(c->full, c->is_momentum, SCATTER_FORWARD, c->momentum_now));
  PetscCall(FormRhs(c->ts, t, c->full, c->full_rhs, ctx));
  PetscCall(VecISCopy(c->full_rhs, c->is_momentum, SCATTER_REVERSE, pdot));
  PetscFunctionReturn(0);
}

// Whether Y is a state F can be evaluated at (positive internal energies and, with the
// continuity equation, densities; finite positions): integrators retry a rejected stage with a
// smaller step (TSSetFunctionDomainError; the SUNDIALS types treat it as a recoverable failure)
// instead of failing on the negative pressure an overshooting stage would give.
PetscErrorCode StateInDomain(TS ts, PetscReal t, Vec Y, PetscBool *accept) {
  PetscFunctionBeginUser;
  void *ctx;
  PetscCall(TSGetApplicationContext(ts, &ctx));
  RunContext *c = (RunContext *)ctx;
  const StateLayout &L = c->layout;
  const PetscScalar *y;
  PetscCall(VecGetArrayRead(Y, &y));
  bool ok = true;
  for (PetscInt a = 0; a < c->hydro.size() && ok; ++a) {
    const PetscScalar *ya = &y[(size_t)a * L.bs];
    const char *bad = nullptr;
    double value = 0;
    for (int k = 0; k < L.dim; ++k)
      if (!std::isfinite(ya[L.r + k])) bad = "position", value = ya[L.r + k];
    if (L.HasEnergy() && !(ya[L.e] > 0)) bad = "internal energy", value = ya[L.e];
    if (L.HasDensity() && !(ya[L.rho] > 0)) bad = "density", value = ya[L.rho];
    if (bad) {  // kept for the diagnosis if the integrator gives up
      ok = false;
      c->rejected.particle = a, c->rejected.quantity = bad, c->rejected.value = value;
      c->rejected.time = t, ++c->rejected.count;
    }
  }
  *accept = ok ? PETSC_TRUE : PETSC_FALSE;
  PetscCall(VecRestoreArrayRead(Y, &y));
  PetscFunctionReturn(0);
}

// The CFL limit for every integrator.
PetscErrorCode CflLimit(TS, PetscReal, Vec Y, PetscReal *dt_max, void *ctx) {
  PetscFunctionBeginUser;
  RunContext *c = (RunContext *)ctx;
  const PetscScalar *y;
  PetscCall(VecGetArrayRead(Y, &y));
  double dt;
  PetscErrorCode ierr = c->hydro.CflTimeStep(y, &dt);
  if (!ierr && c->implicit.active() && !c->split) {  // explicit diffusion/cooling limit too
    ierr = FreezeGeometry(c, y);
    if (!ierr) dt = std::min(dt, c->implicit.StabilityLimit(y));
  }
  PetscCall(VecRestoreArrayRead(Y, &y));
  PetscCall(ierr);
  *dt_max = dt;
  PetscFunctionReturn(0);
}

// A line every few seconds of wall time, so long runs show where they are.
PetscErrorCode ProgressMonitor(TS ts, PetscInt step, PetscReal t, Vec, void *ctx) {
  PetscFunctionBeginUser;
  RunContext *c = (RunContext *)ctx;
  PetscLogDouble now;
  PetscCall(PetscTime(&now));
  if (c->progress_s > 0 && now - c->last_progress >= c->progress_s) {
    PetscReal dt;
    PetscCall(TSGetTimeStep(ts, &dt));
    PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                          "  ... t = %.6g, step %" PetscInt_FMT ", next dt %.3g, %" PetscInt_FMT
                          " F evaluations, %.1f s: %s\n",
                          (double)t, step, (double)dt, c->hydro.rhs_calls(), now - c->start,
                          ProgressText(c->t_begin, t, c->t_end, now - c->start).c_str()));
    c->last_progress = now;
  }
  PetscFunctionReturn(0);
}

PetscErrorCode ReadRunOptions(RunOptions *o) {
  PetscFunctionBeginUser;
  const std::string scene_help = "Scene (" + SceneNames() + ")";
  PetscOptionsBegin(PETSC_COMM_WORLD, nullptr, "sphark run: SPH hydrodynamics through PETSc TS", "run");
  PetscCall(PetscOptionsString("-scene", scene_help.c_str(), "", o->scene, o->scene, sizeof(o->scene), nullptr));
  PetscCall(PetscOptionsString("-i", "Start from this snapshot (GADGET/SWIFT HDF5 with Velocities, InternalEnergy) instead of the scene's initial conditions", "", o->input, o->input, sizeof(o->input), nullptr));
  PetscCall(PetscOptionsString("-snapshot_dir", "Folder for snapshots (created if missing)", "", o->snapshot_dir, o->snapshot_dir, sizeof(o->snapshot_dir), nullptr));
  PetscCall(PetscOptionsReal("-snapshot_dt", "Time between snapshots; 0: first and last only", "", o->snapshot_dt, &o->snapshot_dt, &o->snapshot_dt_set));
  PetscCall(PetscOptionsBool("-snapshot_overwrite", "Replace snapshots an earlier run left in -snapshot_dir (otherwise refused)", "", o->snapshot_overwrite, &o->snapshot_overwrite, nullptr));
  PetscCall(PetscOptionsString("-restart", "Resume from this checkpoint (NAME_restart.hdf5) or snapshot of sphark run: numbering, output times and integrator state continue", "", o->restart, o->restart, sizeof(o->restart), nullptr));
  PetscCall(PetscOptionsReal("-checkpoint_wall", "Seconds of wall time between checkpoints (0: only on SIGTERM/SIGINT)", "", o->checkpoint_wall, &o->checkpoint_wall, nullptr));
  PetscCall(PetscOptionsReal("-scene_jitter", "Noisy initial conditions: move each particle of the scene by up to +-F/2 of its nearest-neighbour distance per axis, F in [0, 0.5)", "", o->jitter, &o->jitter, nullptr));
  PetscCall(PetscOptionsInt("-scene_jitter_seed", "Random seed of -scene_jitter", "", o->jitter_seed, &o->jitter_seed, nullptr));
  PetscCall(PetscOptionsReal("-sph_energy_tolerance", "Warn when the total energy changes by more than this fraction (0: never)", "", o->energy_tolerance, &o->energy_tolerance, nullptr));
  PetscCall(PetscOptionsReal("-sph_atol_r", "Absolute tolerance of positions (default -ts_atol)", "", o->atol[0], &o->atol[0], &o->atol_set[0]));
  PetscCall(PetscOptionsReal("-sph_atol_v", "Absolute tolerance of velocities (default -ts_atol)", "", o->atol[1], &o->atol[1], &o->atol_set[1]));
  PetscCall(PetscOptionsReal("-sph_atol_rho", "Absolute tolerance of densities, continuity equation (default -ts_atol)", "", o->atol[2], &o->atol[2], &o->atol_set[2]));
  PetscCall(PetscOptionsReal("-sph_atol_e", "Absolute tolerance of internal energies (default -ts_atol)", "", o->atol[3], &o->atol[3], &o->atol_set[3]));
  PetscCall(PetscOptionsReal("-sph_progress", "Seconds of wall time between progress lines (0: none)", "", o->progress_s, &o->progress_s, nullptr));
  PetscCall(PetscOptionsEList("-sph_implicit_jacobian", "Jacobian of the implicit TS types (beuler, bdf, ...): mf (matrix-free Newton-Krylov) or coloring (assembled from the neighbour lists, coloured finite differences)", "", kJacobianNames, 2, kJacobianNames[o->implicit_jacobian], &o->implicit_jacobian, nullptr));
  PetscOptionsEnd();
  PetscCheck(std::isfinite(o->snapshot_dt) && o->snapshot_dt >= 0, PETSC_COMM_WORLD,
             PETSC_ERR_ARG_OUTOFRANGE, "-snapshot_dt %g must be finite and not negative",
             o->snapshot_dt);
  PetscCheck(o->snapshot_dir[0], PETSC_COMM_WORLD, PETSC_ERR_ARG_WRONG,
             "-snapshot_dir is empty: give the folder for the snapshots (e.g. -snapshot_dir out)");
  PetscCheck(std::isfinite(o->checkpoint_wall) && o->checkpoint_wall >= 0, PETSC_COMM_WORLD,
             PETSC_ERR_ARG_OUTOFRANGE, "-checkpoint_wall %g must be a number of seconds >= 0",
             o->checkpoint_wall);
  PetscCheck(std::isfinite(o->energy_tolerance) && o->energy_tolerance >= 0, PETSC_COMM_WORLD,
             PETSC_ERR_ARG_OUTOFRANGE, "-sph_energy_tolerance %g must be >= 0 (0: no warning)",
             o->energy_tolerance);
  PetscCheck(!(o->restart[0] && o->input[0]), PETSC_COMM_WORLD, PETSC_ERR_ARG_INCOMP,
             "Give -restart (resume a run) or -i (start from a snapshot), not both");
  PetscCheck(std::isfinite(o->progress_s) && o->progress_s >= 0, PETSC_COMM_WORLD,
             PETSC_ERR_ARG_OUTOFRANGE, "-sph_progress %g must be a number of seconds >= 0",
             o->progress_s);
  for (double a : o->atol)
    PetscCheck(a >= 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
               "A -sph_atol_* tolerance is negative (%g): tolerances must be >= 0", a);
  PetscFunctionReturn(0);
}

// Packs the initial state into Y.
PetscErrorCode PackState(const RunContext &c, Vec Y) {
  PetscFunctionBeginUser;
  const StateLayout &L = c.layout;
  PetscScalar *y;
  PetscCall(VecGetArray(Y, &y));
  for (PetscInt a = 0; a < c.init.parts.size(); ++a) {
    PetscScalar *ya = &y[(size_t)a * L.bs];
    for (int k = 0; k < L.dim; ++k) {
      ya[L.r + k] = c.init.parts.x[3 * (size_t)a + k];
      ya[L.v + k] = c.init.velocity[3 * (size_t)a + k];
    }
    if (L.HasDensity()) ya[L.rho] = c.init.density[a];
    if (L.HasEnergy()) ya[L.e] = c.init.energy[a];
  }
  PetscCall(VecRestoreArray(Y, &y));
  PetscFunctionReturn(0);
}

// The state at Y as monitors see it: wrapped positions, velocities, energies and auxiliaries.
struct StateView {
  ParticleSet parts;
  std::vector<double> velocity, energy;
  HydroAuxiliaries aux;
};

PetscErrorCode ViewState(RunContext &c, Vec Y, StateView *v) {
  PetscFunctionBeginUser;
  const StateLayout &L = c.layout;
  const PetscScalar *y;
  PetscCall(VecGetArrayRead(Y, &y));
  PetscErrorCode ierr = c.hydro.Auxiliaries(y, &v->aux);
  const PetscInt n = c.hydro.size();
  v->parts = c.init.parts;
  v->velocity.assign(3 * (size_t)n, 0.0);
  v->energy.assign(L.HasEnergy() ? n : 0, 0.0);
  for (PetscInt a = 0; a < n && !ierr; ++a) {
    const PetscScalar *ya = &y[(size_t)a * L.bs];
    for (int k = 0; k < L.dim; ++k) {
      v->parts.x[3 * (size_t)a + k] = v->parts.box.wrap(k, ya[L.r + k]);
      v->velocity[3 * (size_t)a + k] = ya[L.v + k];
    }
    if (L.HasEnergy()) v->energy[a] = ya[L.e];
  }
  PetscCall(VecRestoreArrayRead(Y, &y));
  PetscCall(ierr);
  PetscFunctionReturn(0);
}

// Prints mass, momentum, energy and the scene's error norms; writes the snapshot.
// Where the run stands at Y, time t, heading for snapshot `next` (stored in every snapshot).
PetscErrorCode Position(RunContext &c, double t, PetscInt64 next, RunPosition *p) {
  PetscFunctionBeginUser;
  *p = c.position;
  p->time = t;
  p->next_snapshot = next;
  PetscReal dt;
  PetscInt step;
  PetscCall(TSGetTimeStep(c.ts, &dt));
  PetscCall(TSGetStepNumber(c.ts, &step));
  p->time_step = dt;
  p->step = step;
  PetscCall(GetIntegratorHistory(c.ts, &p->history));
  PetscFunctionReturn(0);
}

// Writes the checkpoint of the state Y at time t (DIR/NAME_restart.hdf5, replacing the last).
PetscErrorCode WriteCheckpoint(RunContext &c, Vec Y, double t) {
  PetscFunctionBeginUser;
  StateView v;
  PetscCall(ViewState(c, Y, &v));
  RunPosition pos;
  PetscCall(Position(c, t, c.next_index, &pos));
  SnapshotParameters params = c.params;
  for (const auto &kv : RunPositionParameters(pos)) params.push_back(kv);
  HydroSnapshotView view{t, &v.parts, &v.velocity, &v.aux, &v.energy};
  const PetscScalar *y;
  PetscCall(VecGetArrayRead(Y, &y));
  PetscErrorCode ierr = CheckpointWrite(CheckpointPath(c.dir, c.name), view, params, c.info, y,
                                        c.hydro.size(), c.layout.bs);
  PetscCall(VecRestoreArrayRead(Y, &y));
  PetscCall(ierr);
  PetscCall(PetscPrintf(PETSC_COMM_WORLD, "           checkpoint at t = %.9g (step %lld): wrote %s\n",
                        t, (long long)pos.step, CheckpointPath(c.dir, c.name).c_str()));
  PetscCall(PetscTime(&c.last_checkpoint));
  PetscFunctionReturn(0);
}

// After every step: a checkpoint when a signal came (then the solve stops) or when
// -checkpoint_wall seconds have passed since the last one.
PetscErrorCode CheckpointPostStep(TS ts) {
  PetscFunctionBeginUser;
  void *ctx;
  PetscCall(TSGetApplicationContext(ts, &ctx));
  RunContext *c = (RunContext *)ctx;
  const int sig = signals::Pending();
  PetscLogDouble now;
  PetscCall(PetscTime(&now));
  const bool due = c->checkpoint_wall > 0 && now - c->last_checkpoint >= c->checkpoint_wall;
  if (!sig && !due) PetscFunctionReturn(0);
  Vec Y;
  PetscReal t, dt, t_end;
  PetscCall(TSGetSolution(ts, &Y));
  PetscCall(TSGetTime(ts, &t));
  // Not at the end of this segment (a snapshot time), nor one step before it: there the step
  // size the TS reports is the one cut short to land on the segment's end, not the one the
  // integrator will take next, and a run resumed from it would not continue exactly as the
  // uninterrupted one. The checkpoint waits for the next step that is neither (the first step
  // of the next segment at the latest).
  PetscCall(TSGetTimeStep(ts, &dt));
  PetscCall(TSGetMaxTime(ts, &t_end));
  if (t + dt >= t_end * (1 - 1e-12)) PetscFunctionReturn(0);
  PetscCall(WriteCheckpoint(*c, Y, t));
  if (sig) {
    c->interrupted = sig;
    PetscCall(TSSetConvergedReason(ts, TS_CONVERGED_USER));
  }
  PetscFunctionReturn(0);
}

// Prints mass, momentum, energy and the scene's error norms; writes snapshot `index`, refusing
// to replace an existing file unless -snapshot_overwrite.
PetscErrorCode Report(RunContext &c, Vec Y, double t, PetscInt64 index, const RunOptions &ro,
                      double *energy_out) {
  PetscFunctionBeginUser;
  StateView v;
  PetscCall(ViewState(c, Y, &v));
  double mass = 0, mom[3] = {0, 0, 0}, ekin = 0, eint = 0;
  for (PetscInt a = 0; a < c.hydro.size(); ++a) {
    const double m = c.hydro.mass()[a];
    mass += m;
    for (int k = 0; k < 3; ++k) {
      mom[k] += m * v.velocity[3 * (size_t)a + k];
      ekin += 0.5 * m * v.velocity[3 * (size_t)a + k] * v.velocity[3 * (size_t)a + k];
    }
    if (!v.energy.empty()) eint += m * v.energy[a];
  }
  PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                        "t = %-10.6g mass %.15g  momentum (%.3e, %.3e, %.3e)  energy %.15g "
                        "(kinetic %.6g, internal %.6g)\n",
                        t, mass, mom[0], mom[1], mom[2], ekin + eint, ekin, eint));
  if (energy_out) *energy_out = ekin + eint;
  if (index == 0) c.position.energy_start = ekin + eint;
  HydroSnapshotView view{t, &v.parts, &v.velocity, &v.aux, &v.energy};
  if (c.scene) {
    std::vector<std::pair<std::string, double>> errors;
    PetscCall(c.scene->Errors(c.hydro.options(), view, &errors));
    if (!errors.empty()) {
      PetscCall(PetscPrintf(PETSC_COMM_WORLD, "           errors against the exact solution:"));
      for (const auto &[name, value] : errors)
        PetscCall(PetscPrintf(PETSC_COMM_WORLD, "  %s %.5g", name.c_str(), value));
      PetscCall(PetscPrintf(PETSC_COMM_WORLD, "\n"));
    }
  }
  if (index < 0) PetscFunctionReturn(0);  // a resumed run's start: on disk already
  const std::string name = SnapshotPath(c.dir, c.name, index);
  std::error_code ec;
  PetscCheck(ro.snapshot_overwrite || !std::filesystem::exists(name, ec), PETSC_COMM_WORLD,
             PETSC_ERR_FILE_OPEN,
             "%s appeared while the run was going (another run writing into %s?); not replaced: "
             "give -snapshot_overwrite to replace it",
             name.c_str(), c.dir.c_str());
  RunPosition pos;
  PetscCall(Position(c, t, index + 1, &pos));
  SnapshotParameters params = c.params;
  for (const auto &kv : RunPositionParameters(pos)) params.push_back(kv);
  PetscCall(HydroSnapshotWrite(name, view, params, c.info, c.name));
  PetscCall(PetscPrintf(PETSC_COMM_WORLD, "           wrote %s\n", name.c_str()));
  PetscFunctionReturn(0);
}

// Per-field absolute tolerances as a vector, when any -sph_atol_* is given.
PetscErrorCode SetFieldTolerances(RunContext &c, const RunOptions &ro, Vec Y) {
  PetscFunctionBeginUser;
  PetscReal atol, rtol;
  PetscCall(TSGetTolerances(c.ts, &atol, nullptr, &rtol, nullptr));
  PetscCheck(atol >= 0 && rtol >= 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-ts_atol %g and -ts_rtol %g must not be negative", (double)atol, (double)rtol);
  PetscCheck(atol > 0 || rtol > 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-ts_atol and -ts_rtol are both zero: give at least one positive tolerance");
  bool any = false;
  for (PetscBool set : ro.atol_set) any = any || set;
  if (!any) PetscFunctionReturn(0);
  const StateLayout &L = c.layout;
  Vec vatol;
  PetscCall(VecDuplicate(Y, &vatol));
  PetscScalar *v;
  PetscCall(VecGetArray(vatol, &v));
  auto pick = [&](int i) { return ro.atol_set[i] ? ro.atol[i] : atol; };
  for (PetscInt a = 0; a < c.hydro.size(); ++a) {
    for (int k = 0; k < L.dim; ++k) {
      v[(size_t)a * L.bs + L.r + k] = pick(0);
      v[(size_t)a * L.bs + L.v + k] = pick(1);
    }
    if (L.HasDensity()) v[(size_t)a * L.bs + L.rho] = pick(2);
    if (L.HasEnergy()) v[(size_t)a * L.bs + L.e] = pick(3);
  }
  PetscCall(VecRestoreArray(vatol, &v));
  PetscCall(TSSetTolerances(c.ts, atol, vatol, rtol, nullptr));
  PetscCall(VecDestroy(&vatol));
  PetscFunctionReturn(0);
}

// The position/momentum splits that basicsymplectic (leapfrog) needs.
PetscErrorCode SetSplits(RunContext &c, Vec Y) {
  PetscFunctionBeginUser;
  const StateLayout &L = c.layout;
  const PetscInt n = c.hydro.size();
  std::vector<PetscInt> pos, mom;
  for (PetscInt a = 0; a < n; ++a)
    for (int j = 0; j < L.bs; ++j) (j < L.dim ? pos : mom).push_back(a * L.bs + j);
  PetscCall(ISCreateGeneral(PETSC_COMM_WORLD, (PetscInt)pos.size(), pos.data(), PETSC_COPY_VALUES, &c.is_position));
  PetscCall(ISCreateGeneral(PETSC_COMM_WORLD, (PetscInt)mom.size(), mom.data(), PETSC_COPY_VALUES, &c.is_momentum));
  PetscCall(TSRHSSplitSetIS(c.ts, "position", c.is_position));
  PetscCall(TSRHSSplitSetIS(c.ts, "momentum", c.is_momentum));
  PetscCall(TSRHSSplitSetRHSFunction(c.ts, "position", nullptr, FormPositionRhs, &c));
  PetscCall(TSRHSSplitSetRHSFunction(c.ts, "momentum", nullptr, FormMomentumRhs, &c));
  PetscCall(VecDuplicate(Y, &c.full));
  PetscCall(VecDuplicate(Y, &c.full_rhs));
  PetscFunctionReturn(0);
}

// basicsymplectic means the kick-drift-kick leapfrog (velocity Verlet, 2nd order) unless the
// user picks another scheme: PETSc's own default is the 1st-order symplectic Euler.
PetscErrorCode DefaultToLeapfrog(TS ts) {
  PetscFunctionBeginUser;
  PetscBool is_bs, chosen;
  PetscCall(PetscObjectTypeCompare((PetscObject)ts, TSBASICSYMPLECTIC, &is_bs));
  PetscCall(PetscOptionsHasName(nullptr, nullptr, "-ts_basicsymplectic_type", &chosen));
  if (is_bs && !chosen) PetscCall(TSBasicSymplecticSetType(ts, TSBASICSYMPLECTICVELVERLET));
  PetscFunctionReturn(0);
}

// One line on the implicit physics: what is on, how it is treated, and the diffusion number
// chi dt_CFL / h^2 (h the support radius) against the explicit stability limit.
PetscErrorCode ReportImplicitPhysics(RunContext &c, const HydroOptions &ho, Vec Y) {
  PetscFunctionBeginUser;
  const PetscScalar *y;
  double dt_cfl;
  PetscCall(VecGetArrayRead(Y, &y));
  PetscErrorCode ierr = c.hydro.CflTimeStep(y, &dt_cfl);
  if (!ierr) ierr = FreezeGeometry(&c, y);
  const double dt_explicit = ierr ? 0 : c.implicit.StabilityLimit(y);
  PetscCall(VecRestoreArrayRead(Y, &y));
  PetscCall(ierr);
  std::string terms;
  char buf[128];
  if (ho.conductivity > 0) {
    PetscCall(PetscSNPrintf(buf, sizeof(buf), "conduction kappa %g", ho.conductivity));
    terms += buf;
  }
  if (ho.viscosity > 0) {
    PetscCall(PetscSNPrintf(buf, sizeof(buf), "%sviscosity nu %g", terms.empty() ? "" : ", ", ho.viscosity));
    terms += buf;
  }
  if (ho.cooling_rate > 0) {
    PetscCall(PetscSNPrintf(buf, sizeof(buf), "%scooling lambda %g beta %g floor %g", terms.empty() ? "" : ", ",
                            ho.cooling_rate, ho.cooling_beta, ho.cooling_floor));
    terms += buf;
  }
  PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                        "implicit physics: %s, treated %s; diffusion number chi dt_CFL/h^2 = %.3g, "
                        "dt_CFL = %.3g is %.3g x the explicit limit %.3g\n",
                        terms.c_str(), c.split ? "implicitly (IMEX)" : "explicitly",
                        c.implicit.DiffusionNumber(dt_cfl), dt_cfl, dt_cfl / dt_explicit,
                        dt_explicit));
  PetscFunctionReturn(0);
}

}  // namespace

// About what a run allocates per particle: the state and ~12 integrator vectors of it, the
// hydro's ~40 per-particle values, and the Verlet lists (gather + scatter, index and distance,
// radius (1 + skin) h; the kernel's neighbour number in dim dimensions).
double RunBytesPerParticle(const HydroOptions &ho, int dim) {
  Kernel kernel;
  const double eta = ho.eta > 0 ? ho.eta : Kernel::Create(ho.kernel, dim, &kernel) ? 2.3 : DefaultEta(kernel);
  const double ngb = dim == 1 ? 2 * eta : dim == 2 ? M_PI * eta * eta : 4.0 / 3 * M_PI * eta * eta * eta;
  const int bs = 2 * dim + 2;
  return 13 * 8.0 * bs + 40 * 8.0 + 2 * 12.0 * ngb * std::pow(1 + ho.neighbour_skin, dim);
}

PetscErrorCode RunHydroChecked();

// TSSolve; if the integrator gives up, the error names the particle, the quantity, the likely
// cause and what to change, with the integrator's own message after it.
PetscErrorCode SolveWithDiagnosis(RunContext &c, const HydroOptions &ho, Vec Y) {
  PetscFunctionBeginUser;
  c.rejected.count = 0;
  cli::BeginCapture();
  const PetscErrorCode ierr = TSSolve(c.ts, Y);
  const std::string what = cli::EndCapture();
  if (!ierr) PetscFunctionReturn(0);
  TSType type;
  PetscCall(TSGetType(c.ts, &type));
  std::string diagnosis;
  if (c.rejected.count > 0 && (what.find("RHSFUNC") != std::string::npos ||
                               what.find("recoverable") != std::string::npos ||
                               what.find("DIVERGED") != std::string::npos)) {
    char text[900];
    std::snprintf(text, sizeof(text),
                  "at t = %.6g the integrator found no step that keeps the state valid: particle "
                  "%lld's %s became %.3g. The step is too large for the flow: lower -sph_cfl "
                  "(now %g; 0.3 is safe for shocks) or tighten -ts_rtol/-ts_atol; if the gas is "
                  "cold or strongly shocked, raise -sph_av_alpha",
                  c.rejected.time, (long long)c.rejected.particle, c.rejected.quantity,
                  c.rejected.value, ho.cfl);
    diagnosis = text;
  }
  if (diagnosis.empty())
    SETERRQ(PETSC_COMM_WORLD, ierr, "%s", what.c_str());
  SETERRQ(PETSC_COMM_WORLD, ierr, "%s [%s: %s]", diagnosis.c_str(), type, what.c_str());
}

// Out of memory is an error message, not an abort.
PetscErrorCode RunHydro() {
  try {
    return RunHydroChecked();
  } catch (const std::bad_alloc &) {
    std::fprintf(stderr, "sphark: error: out of memory: the run does not fit in this machine's "
                         "memory; use fewer particles (-scene_n, -scene_nl)\n");
    return PETSC_ERR_MEM;
  }
}

PetscErrorCode RunHydroChecked() {
  PetscFunctionBeginUser;
  RunOptions ro;
  HydroOptions ho;
  RunContext c;
  PetscCall(cli::CheckIntegerOptions());
  PetscCall(ReadRunOptions(&ro));
  PetscCall(HydroOptionsFromCommandLine(&ho));
  PetscCheck(std::string(ho.kernel) != "tophat", PETSC_COMM_WORLD, PETSC_ERR_ARG_INCOMP,
             "-sph_kernel tophat has no gradient inside its support (dW/dr = 0), so it gives no "
             "pressure forces: sphark run needs a smooth kernel (cubic, quintic, wendland2, "
             "wendland4, wendland6); the top-hat is for sphark density");
  UnitSystem units;
  PetscCall(UnitSystemFromOptions(&units));
  c.progress_s = ro.progress_s;
  PetscMPIInt size;
  PetscCallMPI(MPI_Comm_size(PETSC_COMM_WORLD, &size));
  PetscCheck(size == 1, PETSC_COMM_WORLD, PETSC_ERR_SUP,
             "sphark run uses one MPI rank for now (threads: OMP_NUM_THREADS); got %d", size);
  PetscCall(RegisterTSTypes());

  // Initial conditions: the scene's, or a snapshot's (with the scene, if named, for scoring).
  const char *input = ro.restart[0] ? ro.restart : ro.input;
  PetscBool scene_set;
  PetscCall(PetscOptionsHasName(nullptr, nullptr, "-scene", &scene_set));
  if (!input[0] || scene_set) {
    PetscCall(SceneCreate(ro.scene, &c.scene));
    PetscCall(c.scene->SetFromOptions());
    PetscCall(c.scene->SetPhysics(ho));
    if (!input[0] && c.scene->ExpectedParticles() > 0)  // before the scene allocates anything
      PetscCall(CheckMemory(c.scene->ExpectedParticles() * RunBytesPerParticle(ho, 1), (PetscInt64)c.scene->ExpectedParticles(), "sphark run"));
  }
  // Resuming (-restart, or -i of a snapshot of sphark run in its own folder): where it stood.
  bool resume = false, found = false;
  if (ro.restart[0]) {
    PetscCall(SnapshotCheckReadable(input));
    PetscCall(RunPositionRead(input, &c.position, &found));
    PetscCheck(found, PETSC_COMM_WORLD, PETSC_ERR_FILE_UNEXPECTED,
               "-restart %s: the file has no restart record (it was not written by sphark run); "
               "start a new run from it with -i %s",
               input, input);
  }
  PetscCheck(!(input[0] && ro.jitter > 0), PETSC_COMM_WORLD, PETSC_ERR_ARG_INCOMP,
             "-scene_jitter perturbs a scene's initial conditions, not a file's: drop it with -i/-restart");
  if (input[0]) PetscCall(HydroInitialStateRead(input, ho, &c.init));
  else PetscCall(c.scene->Initialise(ho, &c.init));
  if (!input[0]) PetscCall(JitterParticles(ro.jitter, (std::uint64_t)ro.jitter_seed, &c.init.parts));
  if (input[0]) {
    PetscCall(RunPositionRead(input, &c.position, &found));
    resume = found && (ro.restart[0] || SameFolder(std::filesystem::path(input).parent_path().string(),
                                                   ro.snapshot_dir));
    PetscCheck(!found || c.position.time == c.init.parts.time, PETSC_COMM_WORLD,
               PETSC_ERR_FILE_UNEXPECTED,
               "%s: Header/Time %.17g differs from its restart record's time %.17g: the file is "
               "damaged",
               input, c.init.parts.time, c.position.time);
  }
  const int dim = c.init.parts.box.dim;
  const bool continuity = ho.density == DensityMethod::kContinuity;
  {  // a set the SPH sums can use, and memory for it
    Kernel kernel;
    PetscCall(Kernel::Create(ho.kernel, dim, &kernel));
    const double eta = ho.eta > 0 ? ho.eta : DefaultEta(kernel);
    const double ngb = dim == 1 ? 2 * eta : dim == 2 ? M_PI * eta * eta : 4.0 / 3 * M_PI * eta * eta * eta;
    const PetscInt64 n = c.init.parts.size();
    PetscCall(CheckParticleSet(c.init.parts, (PetscInt64)std::ceil(ngb), input[0] ? input : "the scene"));
    PetscCall(CheckMemory((double)n * RunBytesPerParticle(ho, dim), n, "sphark run"));
  }
  c.layout = StateLayout::Make(dim, continuity, ho.eos == EquationOfState::kIdealGas);
  PetscCall(c.hydro.Setup(ho, c.init.parts.box, c.init.parts.mass, c.layout));
  PetscCall(c.implicit.Setup(ho, c.layout, c.init.parts.size()));
  if (continuity && c.init.density.empty()) {
    // No initial densities given: start the continuity equation from the summation density.
    HydroOptions summation = ho;
    summation.density = DensityMethod::kSummation;
    Hydro h;
    PetscCall(h.Setup(summation, c.init.parts.box, c.init.parts.mass, StateLayout::Make(dim, false, false)));
    std::vector<double> y(2 * dim * (size_t)c.init.parts.size(), 0.0);
    for (PetscInt a = 0; a < c.init.parts.size(); ++a)
      for (int k = 0; k < dim; ++k) y[(size_t)a * 2 * dim + k] = c.init.parts.x[3 * (size_t)a + k];
    HydroAuxiliaries aux;
    PetscCall(h.Auxiliaries(y.data(), &aux));
    c.init.density = aux.rho;
  }

  // The state vector, interleaved per particle.
  const PetscInt n = c.init.parts.size();
  Vec Y;
  PetscCall(VecCreate(PETSC_COMM_WORLD, &Y));
  PetscCall(VecSetSizes(Y, n * c.layout.bs, PETSC_DECIDE));
  PetscCall(VecSetBlockSize(Y, c.layout.bs));
  PetscCall(VecSetFromOptions(Y));
  PetscCall(PackState(c, Y));
  if (resume) {  // a checkpoint holds the state exactly as the integrator had it
    std::vector<double> state;
    bool exact;
    PetscCall(CheckpointReadState(input, n, c.layout.bs, &state, &exact));
    if (exact) {
      PetscScalar *y;
      PetscCall(VecGetArray(Y, &y));
      std::copy(state.begin(), state.end(), y);
      PetscCall(VecRestoreArray(Y, &y));
    }
  }

  // The integrator: any TS type; sphark's arkode by default.
  const double t0 = c.init.parts.time;
  PetscCall(TSCreate(PETSC_COMM_WORLD, &c.ts));
  PetscCall(TSSetProblemType(c.ts, TS_NONLINEAR));
  PetscCall(TSSetType(c.ts, "arkode"));
  // Stiff physics on: the default arkode integrates it implicitly (-arkode_imex 0: explicitly).
  PetscCall(SetIMEX(c.ts, c.implicit.active() ? PETSC_TRUE : PETSC_FALSE));
  PetscCall(SetImplicitLinear(c.ts, c.implicit.linear() ? PETSC_TRUE : PETSC_FALSE));
  PetscCall(TSSetRHSFunction(c.ts, nullptr, FormRhs, &c));
  PetscCall(TSSetApplicationContext(c.ts, &c));
  PetscCall(TSSetTime(c.ts, t0));
  PetscCall(TSSetMaxTime(c.ts, resume ? c.position.end_time : c.scene ? c.scene->EndTime() : t0 + 1));
  PetscCall(TSSetMaxSteps(c.ts, 10000000));
  PetscCall(TSSetExactFinalTime(c.ts, TS_EXACTFINALTIME_MATCHSTEP));
  PetscCall(TSSetTolerances(c.ts, 1e-6, nullptr, 1e-6, nullptr));
  double dt0 = 1e-3;
  {
    const PetscScalar *y;
    PetscCall(VecGetArrayRead(Y, &y));
    PetscErrorCode ierr = c.hydro.CflTimeStep(y, &dt0);
    PetscCall(VecRestoreArrayRead(Y, &y));
    PetscCall(ierr);
  }
  PetscCall(TSSetTimeStep(c.ts, resume ? c.position.time_step : dt0));
  if (resume) PetscCall(TSSetStepNumber(c.ts, (PetscInt)c.position.step));
  PetscCall(SetSplits(c, Y));
  PetscCall(SetStepLimit(c.ts, CflLimit, &c));
  PetscCall(TSMonitorSet(c.ts, ProgressMonitor, &c, nullptr));
  PetscCall(TSSetPostStep(c.ts, CheckpointPostStep));
  PetscCall(CheckUnsupportedViewers());
  PetscCall(TSSetFromOptions(c.ts));
  PetscCall(CheckTSTypeSupported(c.ts));
  PetscCall(SetMultirateHydro(c.ts, &c.hydro));  // -ts_type mri steps the physics itself
  PetscCall(DefaultToLeapfrog(c.ts));
  {  // PETSc 3.18's basicsymplectic hands its increment, not the state, to the domain check
    PetscBool leapfrog;
    PetscCall(PetscObjectTypeCompare((PetscObject)c.ts, TSBASICSYMPLECTIC, &leapfrog));
    if (!leapfrog) PetscCall(TSSetFunctionDomainError(c.ts, StateInDomain));
  }
  PetscCall(SetImplicitPart(c, Y));
  {
    PetscBool newton;
    PetscCall(UsesNewton(c.ts, &newton));
    if (newton && ro.implicit_jacobian == 1) PetscCall(c.coloured_jacobian.Attach(c.ts, &c.hydro));
    else PetscCall(DefaultMatrixFreeNewton(c.ts));
  }
  PetscCall(SetFieldTolerances(c, ro, Y));
  PetscCall(TSSetSolution(c.ts, Y));
  {  // the start time is the initial conditions'; the end after it
    PetscReal tinit, tend;
    PetscCall(TSGetTime(c.ts, &tinit));
    PetscCall(TSGetMaxTime(c.ts, &tend));
    PetscCheck(tinit == t0, PETSC_COMM_WORLD, PETSC_ERR_ARG_INCOMP,
               "-ts_init_time %g differs from the time of the initial conditions, %g: drop "
               "-ts_init_time (a snapshot's Header/Time sets the start)",
               (double)tinit, t0);
    PetscCheck(!(resume && tend == t0), PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
               "%s is at the run's end time %g: nothing to resume; give a later -ts_max_time to "
               "continue the run",
               input, t0);
    PetscCheck(std::isfinite((double)tend) && tend > t0, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
               "-ts_max_time %g is not after the start time %g: give a later end time",
               (double)tend, t0);
  }
  PetscCall(TSSetUp(c.ts));
  if (cli::HelpRequested()) {
    PetscCall(TSDestroy(&c.ts));
    PetscCall(VecDestroy(&Y));
    PetscFunctionReturn(0);
  }
  PetscCall(cli::CheckUnusedOptions());

  TSType type;
  PetscReal tmax, rtol, atol;
  PetscCall(TSGetType(c.ts, &type));
  PetscCall(TSGetMaxTime(c.ts, &tmax));
  PetscCall(TSGetTolerances(c.ts, &atol, nullptr, &rtol, nullptr));
  SnapshotParameters params = c.scene ? c.scene->Parameters() : SnapshotParameters{};
  params.push_back({"command", "run"});
  params.push_back({"sph_kernel", ho.kernel});
  params.push_back({"sph_eta", ExactText(c.hydro.eta())});
  params.push_back({"sph_gamma", ExactText(ho.gamma)});
  params.push_back({"sph_density", continuity ? "continuity" : "summation"});
  params.push_back({"sph_eos", ho.eos == EquationOfState::kIdealGas ? "ideal" : "isothermal"});
  params.push_back({"ts_type", type});
  params.push_back({"ts_rtol", ExactText(rtol)});
  params.push_back({"ts_atol", ExactText(atol)});
  if (input[0]) params.push_back({"input", input});
  if (ro.jitter > 0) {
    params.push_back({"scene_jitter", ExactText(ro.jitter)});
    params.push_back({"scene_jitter_seed", std::to_string(ro.jitter_seed)});
  }
  params.push_back({"units", units.name});
  c.params = params;
  c.info = HydroSnapshotInfo(ho, c.hydro.eta(), units, c.scene ? c.scene->name() : "run");

  // Output: the folder, the snapshot schedule (continued when resuming), no file replaced.
  PetscCall(PrepareOutputFolder(ro.snapshot_dir, "-snapshot_dir"));
  c.dir = ro.snapshot_dir;
  c.name = c.scene ? c.scene->name() : "run";
  c.checkpoint_wall = ro.checkpoint_wall;
  if (resume) {
    PetscCheck(!ro.snapshot_dt_set || ro.snapshot_dt == c.position.output_interval,
               PETSC_COMM_WORLD, PETSC_ERR_ARG_INCOMP,
               "%s continues a run with snapshots every %g (from t = %g), not -snapshot_dt %g: "
               "drop -snapshot_dt, or start a new run from it in another -snapshot_dir",
               input, c.position.output_interval, c.position.output_origin, ro.snapshot_dt);
    std::string diff;
    PetscCall(CompareParameters(input, params, &diff));
    PetscCheck(diff.empty(), PETSC_COMM_WORLD, PETSC_ERR_ARG_INCOMP,
               "%s was written with other settings (%s): resume with the command it was started "
               "with, or start a new run from it with -i in another -snapshot_dir",
               input, diff.c_str());
    PetscCheck(c.position.ts_type == type, PETSC_COMM_WORLD, PETSC_ERR_ARG_INCOMP,
               "%s was written by -ts_type %s; resume it with the same -ts_type (or start a new "
               "run from it with -i in another -snapshot_dir)",
               input, c.position.ts_type.c_str());
    PetscCall(SetIntegratorHistory(c.ts, c.position.history));
  } else {
    c.position = RunPosition{};
    c.position.output_origin = t0;
    c.position.output_interval = ro.snapshot_dt;
    c.position.ts_type = type;
  }
  c.position.end_time = tmax;
  const PetscInt64 first = resume ? c.position.next_snapshot : 0;
  {  // every snapshot this run will write, and (new runs) the checkpoint, must not exist yet
    std::vector<std::string> planned;
    if (!resume) planned.push_back(CheckpointPath(c.dir, c.name));
    PetscInt64 k = first;
    double tt = t0;
    if (!resume) planned.push_back(SnapshotPath(c.dir, c.name, k++));
    while (tt < tmax && planned.size() < 100000) {  // the times of the loop below
      tt = c.position.output_interval > 0
               ? std::min((double)tmax, c.position.output_origin + k * c.position.output_interval)
               : tmax;
      planned.push_back(SnapshotPath(c.dir, c.name, k++));
    }
    for (const std::string &f : planned) {
      std::error_code ec;
      const std::string xmf = f.substr(0, f.rfind('.')) + ".xmf";
      const bool exists = std::filesystem::exists(f, ec) || std::filesystem::exists(xmf, ec);
      PetscCheck(!exists || ro.snapshot_overwrite, PETSC_COMM_WORLD, PETSC_ERR_FILE_OPEN,
                 "%s exists (an earlier run's output): resume that run with -restart %s, write "
                 "into another -snapshot_dir, or give -snapshot_overwrite to replace its files",
                 std::filesystem::exists(f, ec) ? f.c_str() : xmf.c_str(),
                 LatestRestartPoint(c.dir, c.name).c_str());
    }
  }
  PetscCall(RemoveStaleTemporaries(c.dir));
  PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                        "sphark run: %s, %" PetscInt_FMT " particles, %d-D, kernel %s (eta %.4g), "
                        "%s density, TS %s (rtol %g, atol %g), t = %g to %g\n",
                        c.scene ? c.scene->name() : input, n, dim, ho.kernel, c.hydro.eta(),
                        continuity ? "continuity" : "summation", type, (double)rtol, (double)atol,
                        t0, (double)tmax));

  if (c.implicit.active()) PetscCall(ReportImplicitPhysics(c, ho, Y));

  // Solve from snapshot time to snapshot time; SIGTERM/SIGINT stop after a step with a
  // checkpoint, as do -checkpoint_wall's checkpoints without stopping.
  PetscCall(PetscTime(&c.start));
  c.last_progress = c.last_checkpoint = c.start;
  c.t_begin = t0;
  c.t_end = tmax;
  signals::Install();
  double e0 = 0, e1 = 0;
  PetscInt64 index = first;
  if (resume) {
    e0 = c.position.energy_start;
    PetscCall(PetscPrintf(PETSC_COMM_WORLD, "resuming at t = %.9g (step %lld) from %s%s; next snapshot %s\n",
                          t0, (long long)c.position.step, input,
                          c.position.history.empty() ? "" : " with the integrator's history",
                          SnapshotPath(c.dir, c.name, index).c_str()));
    PetscCall(Report(c, Y, t0, -1, ro, &e1));  // print only
  } else {
    PetscCall(Report(c, Y, t0, index++, ro, &e0));
    e1 = e0;
  }
  double t = t0;
  while (t < tmax && !c.interrupted) {
    const double next = c.position.output_interval > 0
                            ? std::min((double)tmax, c.position.output_origin + index * c.position.output_interval)
                            : tmax;
    c.next_index = index;
    PetscCall(TSSetMaxTime(c.ts, next));
    PetscCall(SolveWithDiagnosis(c, ho, Y));
    PetscReal tr;
    PetscCall(TSGetSolveTime(c.ts, &tr));
    TSConvergedReason reason;
    PetscCall(TSGetConvergedReason(c.ts, &reason));
    if (c.interrupted) break;
    if (reason == TS_CONVERGED_ITS && tr < next * (1 - 1e-12)) {  // -ts_max_steps: a normal stop
      PetscInt steps, max_steps;
      PetscCall(TSGetStepNumber(c.ts, &steps));
      PetscCall(TSGetMaxSteps(c.ts, &max_steps));
      const bool written = tr <= t;  // the limit was reached exactly at the last snapshot
      PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                            "Stopped at step %" PetscInt_FMT " (-ts_max_steps %" PetscInt_FMT
                            "), t = %.10g of %g%s\n",
                            steps, max_steps, (double)tr, (double)tmax,
                            written ? " (at the last snapshot)" : ": writing the last snapshot"));
      if (!written) PetscCall(Report(c, Y, tr, index++, ro, &e1));
      t = tr;
      break;
    }
    PetscCheck(reason >= 0, PETSC_COMM_WORLD, PETSC_ERR_NOT_CONVERGED,
               "The integration stopped at t = %g: %s", (double)tr, TSConvergedReasons[reason]);
    PetscCheck(tr >= next * (1 - 1e-12), PETSC_COMM_WORLD, PETSC_ERR_NOT_CONVERGED,
               "The integration stopped at t = %g before %g: %s (raise -ts_max_steps?)",
               (double)tr, next, TSConvergedReasons[reason]);
    t = tr;
    PetscCall(Report(c, Y, t, index++, ro, &e1));
    PetscCall(TSSetMaxTime(c.ts, tmax));
  }
  if (signals::Pending() && !c.interrupted)  // in the run's last step: nothing is left to resume
    PetscCall(PetscPrintf(PETSC_COMM_WORLD, "%s received in the last step: the run is complete\n",
                          signals::Name(signals::Pending())));
  signals::Restore();
  if (c.interrupted) {
    PetscReal tnow;
    PetscCall(TSGetTime(c.ts, &tnow));
    SETERRQ(PETSC_COMM_WORLD, PETSC_ERR_SIG,
            "Interrupted by %s at t = %.9g: the state is in the checkpoint %s. Resume with: %s",
            signals::Name(c.interrupted), (double)tnow, CheckpointPath(c.dir, c.name).c_str(),
            cli::ResumeCommand(CheckpointPath(c.dir, c.name)).c_str());
  }
  PetscCall(VecViewFromOptions(Y, nullptr, "-vec_view"));  // the final state, as PETSc users expect
  PetscLogDouble end;
  PetscCall(PetscTime(&end));
  IntegratorStats st;
  PetscCall(GetIntegratorStats(c.ts, &st));
  PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                        "Done: %" PetscInt_FMT " steps, %" PetscInt_FMT " rejected, %" PetscInt_FMT
                        " F evaluations, relative energy change %.3e, wall time %.3f s\n",
                        st.steps, st.rejected, c.hydro.rhs_calls(), (e1 - e0) / std::fabs(e0),
                        end - c.start));
  {
    MultirateStats ms;
    PetscBool mri;
    PetscCall(GetMultirateStats(c.ts, &ms, &mri));
    if (mri)
      PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                            "Multirate: %lld particle updates, %lld slow steps (%lld redone), "
                            "%lld fast steps, mean fast class %.1f particles\n",
                            (long long)ms.particle_updates, (long long)ms.slow_steps,
                            (long long)ms.redone, (long long)ms.fast_steps,
                            ms.slow_steps ? (double)ms.fast_particle_steps / ms.slow_steps : 0.0));
  }
  if (c.coloured_jacobian.evaluations() > 0)
    PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                          "Coloured Jacobian: %" PetscInt_FMT " evaluations, %" PetscInt_FMT
                          " colours (the last pattern), %" PetscInt_FMT " pattern rebuilds\n",
                          c.coloured_jacobian.evaluations(), c.coloured_jacobian.colours(),
                          c.coloured_jacobian.rebuilds()));
  if (c.split)
    PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                          "IMEX: %" PetscInt_FMT " F_I evaluations, %" PetscInt_FMT
                          " nonlinear iterations (%" PetscInt_FMT " convergence failures), %"
                          PetscInt_FMT " linear iterations\n",
                          c.implicit.rhs_calls(), st.nonlinear_iters, st.nonlinear_fails,
                          st.linear_iters));
  {  // the energy error, where the physics conserves energy (an ideal gas without cooling)
    const double rel = (e1 - e0) / std::fabs(e0);
    const bool conserving = ho.eos == EquationOfState::kIdealGas && ho.cooling_rate == 0;
    if (conserving && ro.energy_tolerance > 0 && !(std::fabs(rel) <= ro.energy_tolerance)) {
      char line[320];
      std::snprintf(line, sizeof(line),
                    "WARNING: the total energy changed by %.3g %% (more than -sph_energy_tolerance "
                    "%g, i.e. %g %%): the time integration is inaccurate; lower -sph_cfl or "
                    "tighten -ts_rtol/-ts_atol\n",
                    100 * rel, ro.energy_tolerance, 100 * ro.energy_tolerance);
      PetscCall(PetscPrintf(PETSC_COMM_WORLD, "%s", line));
    }
  }
  PetscCall(TSDestroy(&c.ts));
  PetscCall(MatDestroy(&c.jacobian));
  PetscCall(VecDestroy(&c.jac_state));
  PetscCall(VecDestroy(&Y));
  PetscCall(VecDestroy(&c.full));
  PetscCall(VecDestroy(&c.full_rhs));
  PetscCall(ISDestroy(&c.is_position));
  PetscCall(ISDestroy(&c.is_momentum));
  PetscFunctionReturn(0);
}

}  // namespace sphark
