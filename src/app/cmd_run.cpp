// `sphark run`: a hydrodynamics run as one TSSolve, a client of sphark::Problem.
//
//   options -> scene (or a snapshot) -> Problem (particles, physics, state Vec Y) -> TS set up by
//   Problem::SetUpTS (F, CFL limit, splits, IMEX parts, domain check) -> TSSolve from snapshot
//   time to snapshot time -> snapshots, conservation and error norms, checkpoints -> statistics.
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
#include "parallel/gather.hpp"
#include "sphark/checkpoint.hpp"
#include "sphark/hydro.hpp"
#include "sphark/hydro_snapshot.hpp"
#include "sphark/integrators.hpp"
#include "sphark/multirate.hpp"
#include "sphark/timebins.hpp"
#include "sphark/particle_checks.hpp"
#include "sphark/problem.hpp"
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
  double progress_s = 5;                         // -sph_progress: seconds between lines
  PetscBool snapshot_dt_set = PETSC_FALSE;
  char restart[PETSC_MAX_PATH_LEN] = "";         // -restart: resume from this checkpoint
  PetscBool snapshot_overwrite = PETSC_FALSE;    // -snapshot_overwrite: replace old snapshots
  double checkpoint_wall = 0;                    // -checkpoint_wall: seconds between checkpoints
  double energy_tolerance = 0.01;                // -sph_energy_tolerance: warn above this
  double jitter = 0;                             // -scene_jitter: noise on the scene's lattice
  PetscInt jitter_seed = 1;                      // -scene_jitter_seed
  PetscBool parallel_view_ranks = PETSC_FALSE;   // -parallel_view_ranks: every rank's counts
  double migrate_dt = 0;                         // -parallel_migrate_dt: 0 = at snapshots only
  Problem::MigrateOptions migrate;               // -parallel_migrate_fraction, -parallel_imbalance
};

// What the run's monitors, checkpoints and reports need (the TS callbacks are the Problem's).
struct RunContext {
  Problem problem;
  TS ts = nullptr;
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
};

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
                          (double)t, step, (double)dt, c->problem.hydro().rhs_calls(), now - c->start,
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
  PetscCall(PetscOptionsBool("-parallel_view_ranks", "On more than one MPI rank, print every rank's owned and ghost counts and bounding box at the end", "", o->parallel_view_ranks, &o->parallel_view_ranks, nullptr));
  PetscCall(PetscOptionsReal("-parallel_migrate_dt", "On more than one MPI rank, time between checks for migration and rebalancing (each a clean restart of the integrator); 0: at snapshot times only", "", o->migrate_dt, &o->migrate_dt, nullptr));
  PetscCall(PetscOptionsReal("-parallel_migrate_fraction", "Migrate when more than this fraction of the particles left their rank's range of the Morton curve", "", o->migrate.fraction, &o->migrate.fraction, nullptr));
  PetscCall(PetscOptionsReal("-parallel_imbalance", "Rebalance when the most loaded rank's measured cost exceeds this times the mean", "", o->migrate.imbalance, &o->migrate.imbalance, nullptr));
  PetscCall(PetscOptionsReal("-checkpoint_wall", "Seconds of wall time between checkpoints (0: only on SIGTERM/SIGINT)", "", o->checkpoint_wall, &o->checkpoint_wall, nullptr));
  PetscCall(PetscOptionsReal("-scene_jitter", "Noisy initial conditions: move each particle of the scene by up to +-F/2 of its nearest-neighbour distance per axis, F in [0, 0.5)", "", o->jitter, &o->jitter, nullptr));
  PetscCall(PetscOptionsInt("-scene_jitter_seed", "Random seed of -scene_jitter", "", o->jitter_seed, &o->jitter_seed, nullptr));
  PetscCall(PetscOptionsReal("-sph_energy_tolerance", "Warn when the total energy changes by more than this fraction (0: never)", "", o->energy_tolerance, &o->energy_tolerance, nullptr));
  PetscCall(PetscOptionsReal("-sph_progress", "Seconds of wall time between progress lines (0: none)", "", o->progress_s, &o->progress_s, nullptr));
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
  PetscFunctionReturn(0);
}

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
  ProblemStateView v;  // each rank's own particles and state rows, written collectively
  PetscCall(c.problem.ViewLocalState(Y, &v));
  RunPosition pos;
  PetscCall(Position(c, t, c.next_index, &pos));
  SnapshotParameters params = c.params;
  for (const auto &kv : RunPositionParameters(pos)) params.push_back(kv);
  HydroSnapshotView view{t, &v.parts, &v.velocity, &v.aux, &v.energy};
  const PetscScalar *y;
  PetscCall(VecGetArrayRead(Y, &y));
  PetscErrorCode ierr = CheckpointWrite(PETSC_COMM_WORLD, CheckpointPath(c.dir, c.name), view,
                                        params, c.info, y, c.problem.size(),
                                        c.problem.layout().bs);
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
  PetscLogDouble now;
  PetscCall(PetscTime(&now));
  // A signal may reach some ranks only, and the clocks differ: the ranks agree (the checkpoint
  // is written collectively).
  int flags[2] = {signals::Pending(), c->checkpoint_wall > 0 && now - c->last_checkpoint >= c->checkpoint_wall};
  PetscMPIInt size;
  PetscCallMPI(MPI_Comm_size(PETSC_COMM_WORLD, &size));
  if (size > 1) PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, flags, 2, MPI_INT, MPI_MAX, PETSC_COMM_WORLD));
  const int sig = flags[0];
  const bool due = flags[1];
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
  ProblemStateView local, v;  // this rank's particles (for the snapshot), and all of them
  PetscCall(c.problem.ViewLocalState(Y, &local));
  v = local;
  PetscCall(c.problem.GatherView(&v));
  double mass = 0, mom[3] = {0, 0, 0}, ekin = 0, eint = 0;
  for (PetscInt a = 0; a < v.parts.size(); ++a) {  // every particle (ViewState gathers them)
    const double m = v.parts.mass[a];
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
  if (c.problem.scene()) {
    std::vector<std::pair<std::string, double>> errors;
    PetscCall(c.problem.scene()->Errors(c.problem.hydro().options(), view, &errors));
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
  const HydroSnapshotView mine{t, &local.parts, &local.velocity, &local.aux, &local.energy,
                               &local.alpha, &local.alpha_u};
  PetscCall(HydroSnapshotWrite(PETSC_COMM_WORLD, name, mine, params, c.info, c.name));  // collective
  PetscCall(PetscPrintf(PETSC_COMM_WORLD, "           wrote %s\n", name.c_str()));
  PetscFunctionReturn(0);
}

}  // namespace

PetscErrorCode RunHydroChecked();

// TSSolve; if the integrator gives up, the error names the particle, the quantity, the likely
// cause and what to change, with the integrator's own message after it.
PetscErrorCode SolveWithDiagnosis(RunContext &c, const HydroOptions &ho, Vec Y) {
  PetscFunctionBeginUser;
  c.problem.ResetRejections();
  cli::BeginCapture();
  const PetscErrorCode ierr = TSSolve(c.ts, Y);
  const std::string what = cli::EndCapture();
  if (!ierr) PetscFunctionReturn(0);
  TSType type;
  PetscCall(TSGetType(c.ts, &type));
  std::string diagnosis;
  const Problem::Rejection &rejected = c.problem.rejection();
  if (rejected.count > 0 && (what.find("RHSFUNC") != std::string::npos ||
                               what.find("recoverable") != std::string::npos ||
                               what.find("DIVERGED") != std::string::npos)) {
    char text[900];
    std::snprintf(text, sizeof(text),
                  "at t = %.6g the integrator found no step that keeps the state valid: particle "
                  "%lld's %s became %.3g. The step is too large for the flow: lower -sph_cfl "
                  "(now %g; 0.3 is safe for shocks) or tighten -ts_rtol/-ts_atol; if the gas is "
                  "cold or strongly shocked, raise -sph_av_alpha",
                  rejected.time, (long long)rejected.particle, rejected.quantity,
                  rejected.value, ho.cfl);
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
  PetscCall(c.problem.SetFromOptions());  // -sph_atol_*, -sph_implicit_jacobian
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
  PetscCall(RegisterTSTypes());
  PetscCall(c.problem.SetUnits(units));
  PetscCall(c.problem.SetPhysics(ho));

  // Initial conditions: the scene's, or a snapshot's (with the scene, if named, for scoring).
  const char *input = ro.restart[0] ? ro.restart : ro.input;
  PetscBool scene_set;
  PetscCall(PetscOptionsHasName(nullptr, nullptr, "-scene", &scene_set));
  if (!input[0] || scene_set) {
    PetscCall(c.problem.SetScene(ro.scene));
    Scene *scene = c.problem.scene();
    if (!input[0] && scene->ExpectedParticles() > 0)  // before the scene allocates anything
      PetscCall(CheckMemory(scene->ExpectedParticles() * ProblemBytesPerParticle(ho, 1), (PetscInt64)scene->ExpectedParticles(), "sphark run"));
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
  if (input[0]) PetscCall(c.problem.SetParticlesFromSnapshot(input));
  else {
    HydroInitialState init;
    PetscCall(c.problem.scene()->Initialise(ho, &init));
    PetscCall(JitterParticles(ro.jitter, (std::uint64_t)ro.jitter_seed, &init.parts));
    PetscCall(c.problem.SetParticles(std::move(init), "the scene"));
  }
  if (input[0]) {
    PetscCall(RunPositionRead(input, &c.position, &found));
    resume = found && (ro.restart[0] || SameFolder(std::filesystem::path(input).parent_path().string(),
                                                   ro.snapshot_dir));
    PetscCheck(!found || c.position.time == c.problem.start_time(), PETSC_COMM_WORLD,
               PETSC_ERR_FILE_UNEXPECTED,
               "%s: Header/Time %.17g differs from its restart record's time %.17g: the file is "
               "damaged",
               input, c.problem.start_time(), c.position.time);
  }
  // Particle checks, state layout, physics set-up; the state vector, interleaved per particle.
  PetscCall(c.problem.SetUp());
  const int dim = c.problem.dim();
  const bool continuity = ho.density == DensityMethod::kContinuity;
  const PetscInt n = c.problem.size();
  Vec Y;
  PetscCall(c.problem.CreateState(&Y));
  if (resume) {  // a checkpoint holds the state exactly as the integrator had it
    // Read collectively, every rank every row (the particles were read so too, and SetUp's
    // decomposition took this rank's share of them: the same rows of the state).
    const int bs = c.problem.layout().bs;
    std::vector<double> state;
    bool exact;
    PetscInt64 total;
    PetscCall(SnapshotCount(PETSC_COMM_WORLD, input, &total));
    PetscCall(CheckpointReadState(PETSC_COMM_WORLD, input, RowRange{0, total}, bs, &state, &exact));
    if (exact) {
      const std::vector<std::int64_t> &gid = c.problem.global_indices();  // empty on one rank
      PetscCheck(gid.empty() ? total == n : (PetscInt64)gid.size() == n, PETSC_COMM_SELF,
                 PETSC_ERR_FILE_UNEXPECTED,
                 "%s: the checkpoint's state has %lld rows for %" PetscInt_FMT " particles here",
                 input, (long long)total, n);
      PetscScalar *y;
      PetscCall(VecGetArray(Y, &y));
      for (PetscInt a = 0; a < n; ++a) {
        const size_t row = gid.empty() ? (size_t)a : (size_t)gid[a];
        std::copy(&state[row * bs], &state[row * bs] + bs, &y[(size_t)a * bs]);
      }
      PetscCall(VecRestoreArray(Y, &y));
    }
  }

  // The integrator: any TS type; sphark's arkode by default. The Problem attaches F, the CFL
  // limit, the splits and (in TSSetFromOptions, once the type is known) the IMEX parts, the
  // domain check, the Newton default and the per-field tolerances.
  const double t0 = c.problem.start_time();
  PetscCall(TSCreate(PETSC_COMM_WORLD, &c.ts));
  PetscCall(TSSetType(c.ts, TSARKODE));
  PetscCall(c.problem.SetUpTS(c.ts, Y));
  PetscCall(TSSetApplicationContext(c.ts, &c));
  if (resume) {
    PetscCall(TSSetMaxTime(c.ts, c.position.end_time));
    PetscCall(TSSetTimeStep(c.ts, c.position.time_step));
    PetscCall(TSSetStepNumber(c.ts, (PetscInt)c.position.step));
  }
  PetscCall(TSMonitorSet(c.ts, ProgressMonitor, &c, nullptr));
  PetscCall(TSSetPostStep(c.ts, CheckpointPostStep));
  PetscCall(CheckUnsupportedViewers());
  PetscCall(TSSetFromOptions(c.ts));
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
    // tend == t0 is a run of no steps: the initial snapshot and its report only.
    PetscCheck(std::isfinite((double)tend) && tend >= t0, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
               "-ts_max_time %g is before the start time %g: give a later end time (or the "
               "start time itself for the initial snapshot only)",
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
  Scene *scene = c.problem.scene();
  const double eta = c.problem.hydro().eta();
  SnapshotParameters params = scene ? scene->Parameters() : SnapshotParameters{};
  params.push_back({"command", "run"});
  params.push_back({"sph_kernel", ho.kernel});
  params.push_back({"sph_eta", ExactText(eta)});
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
  c.info = HydroSnapshotInfo(ho, eta, units, c.problem.name());

  // Output: the folder, the snapshot schedule (continued when resuming), no file replaced.
  PetscCall(PrepareOutputFolder(ro.snapshot_dir, "-snapshot_dir"));
  c.dir = ro.snapshot_dir;
  c.name = c.problem.name();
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
                        scene ? scene->name() : input, n, dim, ho.kernel, eta,
                        continuity ? "continuity" : "summation", type, (double)rtol, (double)atol,
                        t0, (double)tmax));

  if (c.problem.implicit_active()) PetscCall(c.problem.PrintImplicitPhysics(Y));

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
    const double next_snapshot = c.position.output_interval > 0
                                     ? std::min((double)tmax, c.position.output_origin + index * c.position.output_interval)
                                     : tmax;
    // More than one rank: migration checks every -parallel_migrate_dt between snapshots.
    double next = ro.migrate_dt > 0 && size > 1 ? std::min(next_snapshot, t + ro.migrate_dt) : next_snapshot;
    if (next >= next_snapshot * (1 - 1e-9)) next = next_snapshot;  // no sliver of a segment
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
    if (t >= next_snapshot * (1 - 1e-12)) PetscCall(Report(c, Y, t, index++, ro, &e1));
    if (t < tmax * (1 - 1e-12)) PetscCall(c.problem.Migrate(c.ts, &Y, ro.migrate));  // more than one rank only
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
                        st.steps, st.rejected, c.problem.hydro().rhs_calls(), (e1 - e0) / std::fabs(e0),
                        end - c.start));
  PetscCall(c.problem.ViewParallel(ro.parallel_view_ranks));  // more than one rank only
  {
    MultirateStats ms;
    PetscBool mri;
    PetscCall(GetMultirateStats(c.ts, &ms, &mri));
    if (mri) {
      PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                            "Multirate: %lld particle updates, %lld slow steps (%lld redone), "
                            "%lld fast steps, mean fast class %.1f particles\n",
                            (long long)ms.particle_updates, (long long)ms.slow_steps,
                            (long long)ms.redone, (long long)ms.fast_steps,
                            ms.slow_steps ? (double)ms.fast_particle_steps / ms.slow_steps : 0.0));
      PetscCall(PetscPrintf(PETSC_COMM_WORLD, "Multirate classes (slowest first): steps"));
      for (int d = 0; d < kMaxClasses && ms.class_steps[d]; ++d)
        PetscCall(PetscPrintf(PETSC_COMM_WORLD, " %lld", (long long)ms.class_steps[d]));
      PetscCall(PetscPrintf(PETSC_COMM_WORLD, ", mean particles"));
      for (int d = 0; d < kMaxClasses && ms.class_steps[d]; ++d)
        PetscCall(PetscPrintf(PETSC_COMM_WORLD, " %.0f", ms.slow_steps ? (double)ms.class_particles[d] / ms.slow_steps : 0.0));
      PetscCall(PetscPrintf(PETSC_COMM_WORLD, ", F evaluations"));
      for (int d = 0; d < kMaxClasses && ms.class_steps[d]; ++d)
        PetscCall(PetscPrintf(PETSC_COMM_WORLD, " %lld", (long long)ms.class_evals[d]));
      PetscCall(PetscPrintf(PETSC_COMM_WORLD, "; %lld updates in full right-hand sides, %lld unstable steps redone\n",
                            (long long)ms.full_rhs_rows, (long long)ms.unstable));
    }
  }
  {
    TimeBinStats ks;
    PetscBool kdk;
    PetscCall(GetTimeBinStats(c.ts, &ks, &kdk));
    if (kdk) {
      PetscCall(PetscPrintf(PETSC_COMM_WORLD, "Time bins: %lld particle updates, %lld ticks, %lld wake-ups\n",
                            (long long)ks.particle_updates, (long long)ks.ticks, (long long)ks.woken));
      // The work behind the updates: h solves (the due particles and their neighbours) and the
      // list entries they and the force passes visited, and the list rebuilds of the run.
      PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                            "Time bins, work: %lld h solves (%.2f per update), %lld list entries (%.0f per update), %" PetscInt_FMT " list builds\n",
                            (long long)ks.solved, ks.particle_updates ? (double)ks.solved / ks.particle_updates : 0.0,
                            (long long)ks.pair_entries, ks.particle_updates ? (double)ks.pair_entries / ks.particle_updates : 0.0,
                            c.problem.hydro().rebuilds()));
      // Particle steps begun on each level (step T / 2^L of the run's span T), the used ones.
      PetscCall(PetscPrintf(PETSC_COMM_WORLD, "Time bins, particle steps per level (level:steps):"));
      for (size_t l = 0; l < ks.per_level.size(); ++l)
        if (ks.per_level[l]) PetscCall(PetscPrintf(PETSC_COMM_WORLD, " %zu:%lld", l, (long long)ks.per_level[l]));
      PetscCall(PetscPrintf(PETSC_COMM_WORLD, "\n"));
    }
  }
  if (const ProblemMprkSplit &mp = c.problem.mprk_split(); mp.ratio > 0)  // -ts_type mprk
    PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                          "MPRK: %lld particle updates (rows of the split functions, the start's full F "
                          "included), splits slow %" PetscInt_FMT " / buffer %" PetscInt_FMT " / fast %" PetscInt_FMT
                          ", ratio %d\n",
                          (long long)mp.updates, mp.slow, mp.buffer, mp.fast, mp.ratio));
  PetscInt jac_evaluations, jac_colours, jac_rebuilds;
  c.problem.ColouringStats(&jac_evaluations, &jac_colours, &jac_rebuilds);
  if (jac_evaluations > 0)
    PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                          "Coloured Jacobian: %" PetscInt_FMT " evaluations, %" PetscInt_FMT
                          " colours (the last pattern), %" PetscInt_FMT " pattern rebuilds\n",
                          jac_evaluations, jac_colours, jac_rebuilds));
  if (c.problem.split())
    PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                          "IMEX: %" PetscInt_FMT " F_I evaluations, %" PetscInt_FMT
                          " nonlinear iterations (%" PetscInt_FMT " convergence failures), %"
                          PetscInt_FMT " linear iterations\n",
                          c.problem.implicit_rhs_calls(), st.nonlinear_iters, st.nonlinear_fails,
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
  PetscCall(VecDestroy(&Y));
  PetscFunctionReturn(0);
}

}  // namespace sphark
