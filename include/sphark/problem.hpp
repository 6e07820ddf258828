// sphark/problem.hpp — the SPH problem as one object that a program's own PETSc TS takes.
//
// A Problem owns the particles (from a scene, a snapshot, or arrays the caller fills), the
// physics (hydro and, when on, the implicit physics: conduction, viscosity, cooling), the state
// layout Y = (r, v, [rho], [e]) per particle, and writes snapshots. SetUpTS attaches to any TS:
//   - F(t, Y), the SPH right-hand side (TSSetRHSFunction), plus the caller's terms (AddTerm);
//   - with an IMEX method (arkode -arkode_imex, arkimex) the split: the RHS function the
//     explicit part, the implicit physics as IFunction Y' - F_I(Y) and IJacobian (a shell with
//     the analytic product and diagonal, so -pc_type jacobi works);
//   - the position/momentum splits basicsymplectic needs (TSRHSSplitSetIS/SetRHSFunction),
//     and its kick-drift-kick leapfrog (velocity Verlet) unless -ts_basicsymplectic_type;
//   - the CFL limit dt <= C h / v_sig for every TS type (SetStepLimit, include/sphark/integrators.hpp);
//   - the domain check (TSSetFunctionDomainError: non-finite positions, e <= 0, rho <= 0);
//   - per-field absolute tolerances (-sph_atol_r, _v, _rho, _e; default -ts_atol);
//   - for implicit types (beuler, bdf, ...): matrix-free Newton-Krylov, or with
//     -sph_implicit_jacobian coloring a Jacobian coloured from the neighbour lists.
// Monitors (SetMonitor): conservation and the scene's error norms, snapshots on a schedule.
//
// Why a C++ class and not a C-style SPHProblem handle: the library is C++20 (its headers use
// std::vector, std::span, classes: Hydro, Scene), so no C program could include it anyway; a
// class gives ownership and destruction without a Destroy call to forget, and Python bindings
// (pybind11) wrap it directly. The calls keep PETSc's names and conventions (SetFromOptions,
// SetUpTS, PetscErrorCode returns, options read by SetFromOptions and TSSetFromOptions).
//
// Use (examples/embed/custom_scene.cpp, src/app/cmd_run.cpp):
//   sphark::Problem problem;                        // on PETSC_COMM_WORLD
//   problem.SetPhysicsFromOptions();                 // -sph_* (or SetPhysics(options))
//   problem.SetScene("sod1d"); problem.SetParticlesFromScene();  // or SetParticles(state)
//   problem.SetUp();
//   Vec Y; problem.CreateState(&Y);
//   TS ts; TSCreate(PETSC_COMM_WORLD, &ts);
//   problem.SetUpTS(ts, Y);                          // before TSSetFromOptions
//   TSSetFromOptions(ts);                            // completes the set-up for the chosen type
//   TSSolve(ts, Y);
//
// Distributed state (include/sphark/distributed_hydro.hpp): on more than one rank SetUp keeps
// this rank's share of the particles (a box of a recursive bisection) and every Vec holds the owned
// particles' values; the callbacks see local arrays only, F imports ghosts itself. ViewState
// returns every particle (gathered, in the one-rank order); WriteSnapshot writes from rank 0.
#pragma once

#include <petscts.h>

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "sphark/hydro.hpp"
#include "sphark/scene.hpp"
#include "sphark/snapshot.hpp"
#include "sphark/state_layout.hpp"
#include "sphark/units.hpp"

namespace sphark {

class Problem;

// About the bytes a run allocates per particle (state, integrator vectors, hydro arrays,
// neighbour lists) in dim dimensions, for memory checks before anything is allocated.
double ProblemBytesPerParticle(const HydroOptions &options, int dim);

// A term the caller adds to F: f += term(t, y) for the local particles (n * bs values each, in
// the layout of Problem::layout()). It must be a pure function of (t, y). It is part of the
// explicit side of an IMEX split and of the momentum split of basicsymplectic.
typedef PetscErrorCode (*ProblemTermFn)(const Problem &problem, PetscReal t, const PetscScalar *y,
                                        PetscScalar *f, void *ctx);

// The state at Y as monitors see it: positions wrapped into the box, velocities (3 per
// particle), specific internal energies (empty if isothermal), the switches' coefficients
// (empty without the switch), and the auxiliaries h, rho, P, c of an evaluation at Y.
struct ProblemStateView {
  ParticleSet parts;
  std::vector<double> velocity, energy, alpha, alpha_u;
  HydroAuxiliaries aux;
};

// Totals over the particles (MPI sums).
struct ProblemTotals {
  double mass = 0, momentum[3] = {0, 0, 0}, kinetic = 0, internal = 0;
  double energy() const { return kinetic + internal; }
};

// The monitor SetMonitor attaches.
struct ProblemMonitorOptions {
  PetscInt every = 1;             // print totals (and the scene's errors) every this many steps; 0: never
  std::string snapshot_dir;       // write snapshots here (empty: none) ...
  double snapshot_dt = 0;         // ... at the first step end at or after each multiple of this
                                  // from the start (0: the first and the last step only)
};

// The two-level split -ts_type mprk (PETSc's TSMPRK) runs with (fixed over a run): particles per
// split, the method's step ratio, the step, and the rows of F computed so far.
struct ProblemMprkSplit {
  PetscInt slow = 0, buffer = 0, fast = 0;
  int ratio = 0;
  double dt = 0;
  std::int64_t updates = 0;
  std::vector<int> classes;  // per particle: 1 fast, 0 slow
};

class Problem {
 public:
  explicit Problem(MPI_Comm comm = PETSC_COMM_WORLD);
  ~Problem();
  Problem(const Problem &) = delete;
  Problem &operator=(const Problem &) = delete;

  // --- Physics ------------------------------------------------------------------------------
  // The hydro options (default HydroOptions{}); SetPhysicsFromOptions reads -sph_* as `sphark
  // run` does. A scene set afterwards may adjust them (Scene::SetPhysics sees them).
  PetscErrorCode SetPhysics(const HydroOptions &options);
  PetscErrorCode SetPhysicsFromOptions();
  // The problem's own TS options: -sph_atol_r/_v/_rho/_e and -sph_implicit_jacobian mf|coloring.
  PetscErrorCode SetFromOptions();

  // --- Particles (one of) -------------------------------------------------------------------
  // A registered scene (reads its -scene_* options), or one the caller made. It gives the
  // particles (SetParticlesFromScene), the end time, the name and parameters of snapshots, and
  // the error norms of monitors; it may also serve only for scoring particles from elsewhere.
  PetscErrorCode SetScene(const char *name);
  PetscErrorCode SetScene(std::unique_ptr<Scene> scene);
  PetscErrorCode SetParticlesFromScene();
  // A GADGET/SWIFT HDF5 snapshot (Coordinates, Velocities, Masses, InternalEnergy, ...).
  PetscErrorCode SetParticlesFromSnapshot(const char *path);
  // Arrays the caller fills: positions (parts.x, 3 per particle), masses, IDs, the box, the
  // time; velocities (3 per particle), specific internal energies (ideal gas), densities
  // (continuity equation; empty: the summation density at the start).
  // source names them in messages (e.g. "the scene", a file name).
  PetscErrorCode SetParticles(HydroInitialState state, const char *source = "the particles");

  // Checks the particles (a set the SPH sums can use), makes the state layout, sets up the
  // physics and, for the continuity equation without densities, the summation densities.
  PetscErrorCode SetUp();

  // --- State -----------------------------------------------------------------------------------
  // A new Vec with the initial state (the caller destroys it). Block size layout().bs.
  PetscErrorCode CreateState(Vec *Y) const;

  // --- Time integration ---------------------------------------------------------------------
  // Attaches everything listed above to ts, to be called before TSSetFromOptions(ts), which
  // completes the set-up for the TS type chosen (the IMEX parts, domain check, tolerances, Newton
  // default: an options handler). Also sets defaults the -ts_* options override: type arkode
  // (when ts has none), start time the particles', end time the scene's (start + 1 without a
  // scene), the first step the CFL limit at Y, tolerances 1e-6, exact final time MATCHSTEP,
  // max steps 1e7. Y is the state the solve starts from (TSSetSolution).
  PetscErrorCode SetUpTS(TS ts, Vec Y);
  // Adds f += fn(t, y, ctx) to F (call before the solve).
  PetscErrorCode AddTerm(ProblemTermFn fn, void *ctx);
  // More than one rank, between two TSSolve calls (a step boundary): new owners for the
  // particles, a recursive bisection of the current positions at equal shares of the measured
  // cost (Verlet-list lengths), applied when more than fraction x N particles would change
  // rank or the cost imbalance max/mean exceeds imbalance. Then the particles move, *Y is
  // replaced by a new Vec (the old one destroyed) and ts restarts cleanly on it at the same
  // time, step number and step size (TSReset, TSSetSolution; the splits and per-field
  // tolerances are set again): what the integrator keeps is docs/parallel.md's table.
  // Nothing on one rank. Collective.
  struct MigrateOptions {
    double fraction = 0.01;   // -parallel_migrate_fraction
    double imbalance = 1.1;   // -parallel_imbalance
  };
  PetscErrorCode Migrate(TS ts, Vec *Y, const MigrateOptions &options, PetscBool *migrated = nullptr);
  // A TSMonitor printing totals and errors and writing snapshots (see ProblemMonitorOptions).
  PetscErrorCode SetMonitor(TS ts, const ProblemMonitorOptions &options);

  // --- Reading the state --------------------------------------------------------------------
  // Evaluates the auxiliaries at Y (h solve, density, pressure) and returns the view of every
  // particle, on every rank (gathered in global order on more than one rank).
  PetscErrorCode ViewState(Vec Y, ProblemStateView *view);
  // The same for this rank's own particles only (with their IDs), no gather: what the
  // collective snapshot writers take (HydroSnapshotWrite(comm, ...), CheckpointWrite(comm, ...)).
  PetscErrorCode ViewLocalState(Vec Y, ProblemStateView *view);
  // Gathers a view of the local particles (ViewLocalState) into the view of every particle.
  PetscErrorCode GatherView(ProblemStateView *view);
  PetscErrorCode Totals(Vec Y, ProblemTotals *totals) const;
  // The scene's error norms at (Y, t) (none without a scene or exact solution).
  PetscErrorCode Errors(Vec Y, double t, std::vector<std::pair<std::string, double>> *errors);
  // A snapshot of (Y, t) in the GADGET/SWIFT layout with an XDMF sidecar; extra parameters
  // are stored beside the run's own (Parameters()).
  PetscErrorCode WriteSnapshot(const std::string &path, Vec Y, double t,
                               const SnapshotParameters &extra = {});
  // Prints the one-line summary of the implicit physics at Y (what is on, implicit or explicit
  // treatment, the diffusion number) after SetUpTS and TSSetFromOptions.
  PetscErrorCode PrintImplicitPhysics(Vec Y);
  // -ts_type mprk: fixes the classes (cls[a] 1: fast, 0: slow; this rank's particles) instead of
  // taking them from the stable steps at the start (before TSSetFromOptions); and the split used.
  PetscErrorCode SetMprkClasses(const std::vector<int> &cls);
  const ProblemMprkSplit &mprk_split() const;
  // On more than one rank: prints the decomposition and ghost statistics (DistributedHydro::View;
  // per_rank adds every rank's counts and box). Nothing on one rank. Collective.
  PetscErrorCode ViewParallel(bool per_rank) const;

  // --- Settings and counters ------------------------------------------------------------------
  MPI_Comm comm() const;
  const HydroOptions &physics() const;
  const StateLayout &layout() const;       // after SetUp
  PetscInt size() const;                   // local (owned) particles
  // The owned particles' global indices: their places in the one-rank order (0..N-1).
  const std::vector<std::int64_t> &global_indices() const;
  int dim() const;
  double start_time() const;               // the particles' time
  const HydroInitialState &initial() const;
  Scene *scene() const;                    // null without one
  const char *name() const;                // the scene's name, "run" without one
  Hydro &hydro();
  bool implicit_active() const;            // conduction, viscosity or cooling on
  bool split() const;                      // the TS integrates an IMEX split (after TSSetFromOptions)
  PetscInt implicit_rhs_calls() const;     // F_I evaluations
  // The coloured Jacobian's evaluations, colours, pattern rebuilds (zeros unless coloring).
  void ColouringStats(PetscInt *evaluations, PetscInt *colours, PetscInt *rebuilds) const;
  // The last state the domain check rejected (particle -1: none since ResetRejections).
  struct Rejection {
    PetscInt particle = -1;
    const char *quantity = "";
    double value = 0, time = 0;
    PetscInt count = 0;
  };
  const Rejection &rejection() const;
  void ResetRejections();
  // The settings stored in snapshots: the scene's parameters and the physics (kernel, eta,
  // gamma, density method, EOS), units; the units system (default: code units).
  SnapshotParameters Parameters() const;
  PetscErrorCode SetUnits(const UnitSystem &units);

  struct Impl;  // src/problem/problem_impl.hpp
  Impl *impl() const { return impl_.get(); }

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace sphark
