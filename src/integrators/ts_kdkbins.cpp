// integrators/ts_kdkbins.cpp — PETSc TS type "kdkbins": the SWIFT-style KDK leapfrog on time
// bins (include/sphark/timebins.hpp), one due tick per TS step, the baseline of -ts_type mri.
// It needs the physics itself: SetMultirateHydro(ts, hydro) on one rank, SetTimeBinPhysics(ts,
// physics) on several (sphark::Problem does it); the TS RHS function is not called. On several
// ranks the time line restarts where the particles migrate: at the end of a TSSolve, where
// every bin is synchronised (docs/parallel.md). The time line spans [the time at set-up, the TS end time]; a new
// end time (the next snapshot segment) starts a new time line from the synchronised state.
// Exact final time MATCHSTEP; no interpolation, no rollback (TSEvent), no IFunction.
//
// Options (in -help under "Time-bin KDK options"): -kdk_limiter, -kdk_wake, -kdk_max_level,
// -kdk_fine_start.
#include <petsc/private/tsimpl.h>

#include <new>

#include "integrators/sundials_common.hpp"
#include "sphark/integrators.hpp"
#include "sphark/multirate.hpp"
#include "sphark/timebins.hpp"

namespace sphark {

namespace {

constexpr char kSetHydroName[] = "SpharkTSSetMultirateHydro_C";
constexpr char kGetStatsKdkName[] = "SpharkTSGetTimeBinStats_C";
constexpr char kSetPhysicsName[] = "SpharkTSSetTimeBinPhysics_C";

struct TSKdk {
  TimeBinKDK kdk;
  TimeBinOptions opts;
  Hydro *hydro = nullptr;
  ActivePhysics *physics = nullptr;  // more than one rank: the distributed physics (else hydro's)
  Vec wrapped = nullptr;             // the Vec the integrator steps (ts->vec_sol at set-up)
  PetscObjectState last_state = 0;   // its state after the last step
  double t_end = 0;                  // the end of the current time line
  bool ready = false;
  TimeBinStats total;                // counters of earlier time lines
};

TSKdk *Data(TS ts) { return static_cast<TSKdk *>(ts->data); }

void Accumulate(TimeBinStats *to, const TimeBinStats &s) {
  to->ticks += s.ticks;
  to->particle_updates += s.particle_updates;
  to->woken += s.woken;
  to->solved += s.solved;
  to->pair_entries += s.pair_entries;
  if (to->per_level.size() < s.per_level.size()) to->per_level.resize(s.per_level.size(), 0);
  for (size_t l = 0; l < s.per_level.size(); ++l) to->per_level[l] += s.per_level[l];
}

// This rank's counters over every time line so far.
TimeBinStats Total(TSKdk *m) {
  TimeBinStats t = m->total;
  if (m->ready) Accumulate(&t, m->kdk.stats());
  return t;
}

// The same summed over the ranks. Collective.
PetscErrorCode GlobalTotal(TSKdk *m, TimeBinStats *t) {
  PetscFunctionBegin;
  *t = Total(m);
  if (m->physics) PetscCall(SumTimeBinStats(*m->physics, t));
  PetscFunctionReturn(0);
}

PetscErrorCode TSStep_Kdk(TS ts) {
  TSKdk *m = Data(ts);
  PetscFunctionBegin;
  PetscCheck(m->hydro || m->physics, PetscObjectComm((PetscObject)ts), PETSC_ERR_ORDER,
             "-ts_type kdkbins steps sphark's hydrodynamics: call SetMultirateHydro(ts, hydro) first");
  PetscObjectState state;
  PetscCall(PetscObjectStateGet((PetscObject)ts->vec_sol, &state));
  const bool moved = m->ready && (m->wrapped != ts->vec_sol || state != m->last_state ||
                                  m->kdk.time() != ts->ptime || m->t_end != ts->max_time ||
                                  m->kdk.done());
  PetscCheck(!(moved && !m->kdk.done() && m->kdk.time() != ts->ptime), PetscObjectComm((PetscObject)ts),
             PETSC_ERR_SUP, "-ts_type kdkbins: the time line was left in the middle (no rollback)");
  if (!m->ready || moved) {
    const HydroOptions &o = m->physics ? m->physics->options() : m->hydro->options();
    PetscCheck(o.conductivity == 0 && o.viscosity == 0 && o.cooling_rate == 0,
               PetscObjectComm((PetscObject)ts), PETSC_ERR_SUP,
               "-ts_type kdkbins integrates the hydrodynamics only: drop -sph_conductivity, "
               "-sph_viscosity and -sph_cooling_rate, or use -ts_type arkode");
    if (m->ready) Accumulate(&m->total, m->kdk.stats());
    if (m->physics) PetscCall(m->kdk.Setup(m->physics, m->opts, ts->vec_sol, ts->ptime, ts->max_time));
    else PetscCall(m->kdk.Setup(m->hydro, m->opts, ts->vec_sol, ts->ptime, ts->max_time));
    m->wrapped = ts->vec_sol;
    m->t_end = ts->max_time;
    m->ready = true;
  }
  double t;
  PetscCall(m->kdk.Step(&t));
  ts->ptime = m->kdk.done() ? ts->max_time : t;
  ts->time_step = m->kdk.last_step();
  PetscCall(PetscObjectStateGet((PetscObject)ts->vec_sol, &m->last_state));
  PetscFunctionReturn(0);
}

PetscErrorCode TSSetUp_Kdk(TS ts) {
  PetscFunctionBegin;
  PetscCall(internal::CheckExplicitProblem(ts, "kdkbins"));
  Data(ts)->ready = false;
  PetscFunctionReturn(0);
}

PetscErrorCode TSReset_Kdk(TS ts) {
  PetscFunctionBegin;
  Data(ts)->ready = false;
  PetscFunctionReturn(0);
}

PetscErrorCode TSDestroy_Kdk(TS ts) {
  PetscFunctionBegin;
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kSetHydroName, nullptr));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kGetStatsKdkName, nullptr));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kSetPhysicsName, nullptr));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, internal::kGetStatsName, nullptr));
  delete Data(ts);
  ts->data = nullptr;
  PetscFunctionReturn(0);
}

PetscErrorCode TSSetFromOptions_Kdk(TS ts, PetscOptionItems *PetscOptionsObject) {
  TimeBinOptions &o = Data(ts)->opts;
  MPI_Comm comm = PetscObjectComm((PetscObject)ts);
  PetscFunctionBegin;
  PetscOptionsHeadBegin(PetscOptionsObject, "Time-bin KDK options");
  PetscCall(PetscOptionsInt("-kdk_limiter", "Time-step limiter: at most this many levels slower than any neighbour", nullptr, o.limiter, &o.limiter, nullptr));
  PetscCall(PetscOptionsBool("-kdk_wake", "Wake-up of inactive particles (Durier & Dalla Vecchia 2012)", nullptr, o.wake, &o.wake, nullptr));
  PetscCall(PetscOptionsInt("-kdk_max_level", "Deepest time bin below the run's step (steps down to T / 2^level)", nullptr, o.max_level, &o.max_level, nullptr));
  PetscCall(PetscOptionsBool("-kdk_fine_start", "Every particle starts on the finest level in use (the initial levels know nothing of the forces to come)", nullptr, o.fine_start, &o.fine_start, nullptr));
  PetscOptionsHeadEnd();
  PetscCheck(o.limiter >= 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-kdk_limiter %" PetscInt_FMT " is negative: give 0 or more levels", o.limiter);
  PetscCheck(o.max_level >= 1 && o.max_level <= 60, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-kdk_max_level %" PetscInt_FMT " is out of range: give 1 to 60", o.max_level);
  PetscFunctionReturn(0);
}

PetscErrorCode TSView_Kdk(TS ts, PetscViewer viewer) {
  TSKdk *m = Data(ts);
  PetscBool ascii = PETSC_FALSE;
  PetscFunctionBegin;
  PetscCall(PetscObjectTypeCompare((PetscObject)viewer, PETSCVIEWERASCII, &ascii));
  if (!ascii) PetscFunctionReturn(0);
  PetscCall(PetscViewerASCIIPrintf(viewer, "  KDK leapfrog on time bins: limiter %" PetscInt_FMT " levels, wake-up %s\n",
                                   m->opts.limiter, m->opts.wake ? "on" : "off"));
  TimeBinStats s;
  PetscCall(GlobalTotal(m, &s));
  PetscCall(PetscViewerASCIIPrintf(viewer, "  time bins: %lld ticks, %lld particle updates, %lld wake-ups\n",
                                   (long long)s.ticks, (long long)s.particle_updates, (long long)s.woken));
  PetscFunctionReturn(0);
}

PetscErrorCode TSGetIntegratorStats_Kdk(TS ts, IntegratorStats *stats) {
  PetscFunctionBegin;
  stats->steps = ts->steps;
  stats->rejected = 0;
  stats->rhs_evals = (PetscInt)Total(Data(ts)).ticks;
  PetscFunctionReturn(0);
}

PetscErrorCode TSSetMultirateHydro_Kdk(TS ts, Hydro *hydro) {
  PetscFunctionBegin;
  Data(ts)->hydro = hydro;
  Data(ts)->ready = false;
  PetscFunctionReturn(0);
}

PetscErrorCode TSGetTimeBinStats_Kdk(TS ts, TimeBinStats *stats) {
  PetscFunctionBegin;
  PetscCall(GlobalTotal(Data(ts), stats));
  PetscFunctionReturn(0);
}

PetscErrorCode TSSetTimeBinPhysics_Kdk(TS ts, ActivePhysics *physics) {
  PetscFunctionBegin;
  Data(ts)->physics = physics;
  Data(ts)->ready = false;
  PetscFunctionReturn(0);
}

}  // namespace

namespace internal {

PetscErrorCode TSCreate_Kdk(TS ts) {
  PetscFunctionBegin;
  auto *m = new (std::nothrow) TSKdk();
  PetscCheck(m, PETSC_COMM_SELF, PETSC_ERR_MEM, "Out of memory");
  ts->data = m;
  ts->ops->setup = TSSetUp_Kdk;
  ts->ops->step = TSStep_Kdk;
  ts->ops->reset = TSReset_Kdk;
  ts->ops->destroy = TSDestroy_Kdk;
  ts->ops->view = TSView_Kdk;
  ts->ops->setfromoptions = TSSetFromOptions_Kdk;
  ts->default_adapt_type = TSADAPTNONE;  // the steps come from the time bins
  ts->usessnes = PETSC_FALSE;
  if (ts->exact_final_time == TS_EXACTFINALTIME_UNSPECIFIED)
    ts->exact_final_time = TS_EXACTFINALTIME_MATCHSTEP;
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kSetHydroName, TSSetMultirateHydro_Kdk));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kGetStatsKdkName, TSGetTimeBinStats_Kdk));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kSetPhysicsName, TSSetTimeBinPhysics_Kdk));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kGetStatsName, TSGetIntegratorStats_Kdk));
  PetscFunctionReturn(0);
}

}  // namespace internal

PetscErrorCode GetTimeBinStats(TS ts, TimeBinStats *stats, PetscBool *is_kdk) {
  PetscErrorCode (*fn)(TS, TimeBinStats *) = nullptr;
  PetscFunctionBegin;
  PetscCall(PetscObjectQueryFunction((PetscObject)ts, kGetStatsKdkName, &fn));
  if (is_kdk) *is_kdk = fn ? PETSC_TRUE : PETSC_FALSE;
  if (fn) PetscCall((*fn)(ts, stats));
  PetscFunctionReturn(0);
}

PetscErrorCode SetTimeBinPhysics(TS ts, ActivePhysics *physics) {
  PetscFunctionBegin;
  PetscTryMethod(ts, kSetPhysicsName, (TS, ActivePhysics *), (ts, physics));
  PetscFunctionReturn(0);
}

}  // namespace sphark
