// integrators/ts_mri.cpp — PETSc TS type "mri": the multirate integration of the SPH equations
// by rate class with ARKODE MRIStep (two classes, or more nested through custom inner steppers) (include/sphark/multirate.hpp), one slow step per
// TS step, so that TSSolve's monitors, post-steps and final-time handling work as for the other
// types. It needs the physics itself, not only a right-hand side: SetMultirateHydro(ts, hydro)
// on one rank, SetMultiratePhysics(ts, physics) on several (sphark::Problem does both); the TS
// RHS function is not called. On several ranks the state is the owned rows, the classes and
// steps those of one rank (include/sphark/multirate.hpp); a migration (TSReset) sets it up
// again; IMEX-MRI's implicit stages run on the distributed Vec through the TS's IFunction. Exact final time MATCHSTEP (the slow
// steps land on the end time); no interpolation, no rollback (TSEvent), no IFunction.
//
// Options (in -help under "Multirate (MRIStep) options"): -mr_classes, -mr_levels, -mr_ratio, -mr_limiter,
// -mr_coupling, -mr_fast_table, -mr_wake, -mr_dt_max. -ts_view prints the counters: slow and
// fast steps, redone steps and woken particles, F evaluations per class, particle updates.
#include <petsc/private/tsimpl.h>

#include <cmath>
#include <cstdint>
#include <new>
#include <vector>

#include "integrators/implicit_stages.hpp"
#include "integrators/sundials_common.hpp"
#include "sphark/integrators.hpp"
#include "sphark/multirate.hpp"

namespace sphark {

namespace {

constexpr char kSetHydroName[] = "SpharkTSSetMultirateHydro_C";
constexpr char kGetStatsMriName[] = "SpharkTSGetMultirateStats_C";
constexpr char kFixClassesName[] = "SpharkTSFixMultirateClasses_C";
constexpr char kSetPhysicsName[] = "SpharkTSSetMultiratePhysics_C";

struct TSMri {
  internal::ImplicitStages stages;   // IMEX-MRI: the slow implicit part's solves (before mri:
                                     // destroyed after it)
  MultirateMRI mri;
  MultirateOptions opts;
  Hydro *hydro = nullptr;
  ActivePhysics *physics = nullptr;  // more than one rank: the distributed physics (else hydro's)
  Vec wrapped = nullptr;             // the Vec the integrator steps (ts->vec_sol at set-up)
  PetscObjectState last_state = 0;   // its state after the last step
  bool ready = false;
  bool started = false;              // mri has been set up (its counters are this TS's)
  MultirateStats total;              // the counters of the set-ups before the current one
  std::vector<int> fixed_classes;    // FixMultirateClasses (empty: chosen at every step)
  double fixed_H = 0;
};

TSMri *Data(TS ts) { return static_cast<TSMri *>(ts->data); }

// Implicit physics on: the slow level is IMEX-MRI-GARK, with the TS's IFunction as f_I.
bool ImplicitOn(const TSMri *m) {
  if (!m->hydro) return false;
  const HydroOptions &o = m->hydro->options();
  return o.conductivity != 0 || o.viscosity != 0 || o.cooling_rate != 0;
}

// Adds every counter of s to *to.
void Accumulate(MultirateStats *to, const MultirateStats &s) {
  std::int64_t *t = &to->slow_steps;
  const std::int64_t *f = &s.slow_steps;
  static_assert(sizeof(MultirateStats) % sizeof(std::int64_t) == 0, "MultirateStats holds counters only");
  for (size_t i = 0; i < sizeof(MultirateStats) / sizeof(std::int64_t); ++i) t[i] += f[i];
}

// This rank's counters over every set-up so far (a migration's TSReset sets up again: the
// counters are kept across it).
MultirateStats Total(const TSMri *m) {
  MultirateStats t = m->total;
  if (m->started) Accumulate(&t, m->mri.stats());
  return t;
}

// The same with the particle counts summed over the ranks. Collective.
PetscErrorCode GlobalStats(TSMri *m, MultirateStats *s) {
  PetscFunctionBegin;
  *s = Total(m);
  if (m->physics) PetscCall(SumMultirateStats(*m->physics, s));
  PetscFunctionReturn(0);
}

PetscErrorCode TSStep_Mri(TS ts) {
  TSMri *m = Data(ts);
  PetscFunctionBegin;
  PetscCheck(m->hydro || m->physics, PetscObjectComm((PetscObject)ts), PETSC_ERR_ORDER,
             "-ts_type mri steps sphark's hydrodynamics: call SetMultirateHydro(ts, hydro) first");
  PetscObjectState state;
  PetscCall(PetscObjectStateGet((PetscObject)ts->vec_sol, &state));
  if (!m->ready || m->wrapped != ts->vec_sol) {
    if (ImplicitOn(m)) {
      TSIFunction ifunction = nullptr;
      PetscCall(TSGetIFunction(ts, nullptr, &ifunction, nullptr));
      PetscCheck(ifunction, PetscObjectComm((PetscObject)ts), PETSC_ERR_ORDER,
                 "-ts_type mri with implicit physics (-sph_conductivity, -sph_viscosity, "
                 "-sph_cooling_rate) takes it from the TS's IFunction: set the TS up with "
                 "sphark::Problem::SetUpTS and TSSetFromOptions");
      PetscCheck(m->hydro->options().implicit_geometry_current, PetscObjectComm((PetscObject)ts),
                 PETSC_ERR_SUP,
                 "-ts_type mri with implicit physics needs -sph_implicit_geometry current: F on "
                 "an active subset leaves no full explicit evaluation to take a frozen geometry from");
      m->stages.ts = ts;
      m->mri.SetImplicit(&m->stages, ts->rtol, ts->atol, ts->vatol);
    } else {
      m->mri.SetImplicit(nullptr, 0, 0, nullptr);
    }
    if (m->started) Accumulate(&m->total, m->mri.stats());
    m->started = true;
    if (m->physics) PetscCall(m->mri.Setup(m->physics, m->opts, ts->vec_sol, ts->ptime));
    else PetscCall(m->mri.Setup(m->hydro, m->opts, ts->vec_sol, ts->ptime));
    if (!m->fixed_classes.empty()) m->mri.FixClasses(m->fixed_classes, m->fixed_H);
    m->wrapped = ts->vec_sol;
    m->ready = true;
  } else if (ts->steprestart || state != m->last_state || m->mri.time() != ts->ptime) {
    m->mri.Restart(ts->ptime);
  }
  PetscCheck(ts->max_time > ts->ptime, PetscObjectComm((PetscObject)ts), PETSC_ERR_ARG_OUTOFRANGE,
             "-ts_type mri: the end time %g is not after the time %g", (double)ts->max_time,
             (double)ts->ptime);
  double t;
  PetscCall(m->mri.Step(ts->max_time, &t));
  ts->ptime = t;
  ts->time_step = m->mri.last_slow_step();
  PetscCall(PetscObjectStateGet((PetscObject)ts->vec_sol, &m->last_state));
  PetscFunctionReturn(0);
}

PetscErrorCode TSSetUp_Mri(TS ts) {
  PetscFunctionBegin;
  if (!ImplicitOn(Data(ts))) PetscCall(internal::CheckExplicitProblem(ts, "mri"));
  Data(ts)->ready = false;
  PetscFunctionReturn(0);
}

PetscErrorCode TSReset_Mri(TS ts) {
  PetscFunctionBegin;
  Data(ts)->ready = false;
  PetscFunctionReturn(0);
}

PetscErrorCode TSDestroy_Mri(TS ts) {
  PetscFunctionBegin;
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kSetHydroName, nullptr));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kGetStatsMriName, nullptr));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, internal::kGetStatsName, nullptr));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, internal::kUsesImexName, nullptr));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, internal::kSetImplicitLinearName, nullptr));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kFixClassesName, nullptr));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kSetPhysicsName, nullptr));
  internal::ImplicitStages stages = Data(ts)->stages;  // freed after the MRIStep that uses it
  delete Data(ts);
  PetscCall(internal::ImplicitStagesDestroy(&stages));
  ts->data = nullptr;
  PetscFunctionReturn(0);
}

PetscErrorCode TSSetFromOptions_Mri(TS ts, PetscOptionItems *PetscOptionsObject) {
  PetscFunctionBegin;
  PetscOptionsHeadBegin(PetscOptionsObject, "Multirate (MRIStep) options");
  PetscCall(MultirateOptionsRead(PetscOptionsObject, &Data(ts)->opts));
  // IMEX-MRI: the Newton-Krylov settings of the implicit stages, as for -ts_type arkode.
  PetscCall(internal::ImplicitStagesOptionsRead(PetscOptionsObject, &Data(ts)->stages,
                                                PetscObjectComm((PetscObject)ts)));
  PetscOptionsHeadEnd();
  Data(ts)->stages.ts = ts;
  PetscCall(internal::ImplicitStagesPCFromOptions(&Data(ts)->stages));  // -arkode_pc_type ...
  PetscFunctionReturn(0);
}

PetscErrorCode TSView_Mri(TS ts, PetscViewer viewer) {
  TSMri *m = Data(ts);
  PetscBool ascii = PETSC_FALSE;
  PetscFunctionBegin;
  PetscCall(PetscObjectTypeCompare((PetscObject)viewer, PETSCVIEWERASCII, &ascii));
  if (!ascii) PetscFunctionReturn(0);
  PetscCall(PetscViewerASCIIPrintf(viewer,
                                   "  MRIStep, %" PetscInt_FMT " classes: coupling %s, inner %s at fixed steps, "
                                   "ratio per class %g, limiter %" PetscInt_FMT
                                   " levels, wake-up below %g of the step\n",
                                   m->opts.classes, m->opts.coupling, m->opts.fast_table,
                                   m->opts.ratio ? (double)m->opts.ratio : std::ldexp(1.0, (int)m->opts.levels),
                                   m->opts.limiter, m->opts.wake_safety));
  if (ImplicitOn(m)) {
    PetscCall(PetscViewerASCIIPrintf(viewer,
                                     "  IMEX-MRI: slowest class by %s, the implicit physics (every "
                                     "particle) as its slow implicit part\n",
                                     m->opts.imex_coupling));
    PetscCall(internal::ImplicitStagesView(&m->stages, viewer));
    if (m->ready) {
      const MultirateStats s = Total(m);
      PetscCall(PetscViewerASCIIPrintf(viewer,
                                       "  implicit part: %lld evaluations, %lld Newton and %lld "
                                       "Krylov iterations, %lld Newton failures\n",
                                       (long long)s.implicit_evals, (long long)s.newton_iters,
                                       (long long)s.krylov_iters, (long long)s.newton_fails));
    }
  }
  if (m->ready) {
    MultirateStats s;
    PetscCall(GlobalStats(m, &s));
    PetscCall(PetscViewerASCIIPrintf(
        viewer,
        "  multirate: %lld slow steps (%lld redone, %lld particles woken), %lld fast steps, "
        "%lld slow and %lld fast F evaluations, %lld particle updates, mean fast class %.1f\n",
        (long long)s.slow_steps, (long long)s.redone, (long long)s.woken, (long long)s.fast_steps,
        (long long)s.slow_evals, (long long)s.fast_evals, (long long)s.particle_updates,
        s.slow_steps ? (double)s.fast_particle_steps / s.slow_steps : 0.0));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode TSGetIntegratorStats_Mri(TS ts, IntegratorStats *stats) {
  TSMri *m = Data(ts);
  PetscFunctionBegin;
  const MultirateStats s = Total(m);  // (steps, evaluations, iterations: every rank's)
  stats->steps = ts->steps;
  stats->rejected = m->ready ? (PetscInt)s.redone : 0;
  stats->rhs_evals = m->ready ? (PetscInt)(s.slow_evals + s.fast_evals) : 0;
  if (m->ready) {
    stats->nonlinear_iters = (PetscInt)s.newton_iters;
    stats->linear_iters = (PetscInt)s.krylov_iters;
    stats->nonlinear_fails = (PetscInt)s.newton_fails;
  }
  PetscFunctionReturn(0);
}

PetscErrorCode TSSetMultirateHydro_Mri(TS ts, Hydro *hydro) {
  PetscFunctionBegin;
  Data(ts)->hydro = hydro;
  Data(ts)->ready = false;
  PetscFunctionReturn(0);
}

PetscErrorCode TSUsesImex_Mri(TS ts, PetscBool *imex) {
  PetscFunctionBegin;
  *imex = ImplicitOn(Data(ts)) ? PETSC_TRUE : PETSC_FALSE;
  PetscFunctionReturn(0);
}

PetscErrorCode TSSetImplicitLinear_Mri(TS ts, PetscBool linear) {
  PetscFunctionBegin;
  Data(ts)->stages.implicit_linear = linear;
  PetscFunctionReturn(0);
}

PetscErrorCode TSFixClasses_Mri(TS ts, const std::vector<int> *cls, double H) {
  PetscFunctionBegin;
  Data(ts)->fixed_classes = *cls;
  Data(ts)->fixed_H = H;
  Data(ts)->ready = false;
  PetscFunctionReturn(0);
}

PetscErrorCode TSGetMultirateStats_Mri(TS ts, MultirateStats *stats) {
  PetscFunctionBegin;
  PetscCall(GlobalStats(Data(ts), stats));
  PetscFunctionReturn(0);
}

PetscErrorCode TSSetMultiratePhysics_Mri(TS ts, ActivePhysics *physics) {
  PetscFunctionBegin;
  Data(ts)->physics = physics;
  Data(ts)->ready = false;
  PetscFunctionReturn(0);
}

}  // namespace

namespace internal {

PetscErrorCode TSCreate_Mri(TS ts) {
  PetscFunctionBegin;
  auto *m = new (std::nothrow) TSMri();
  PetscCheck(m, PETSC_COMM_SELF, PETSC_ERR_MEM, "Out of memory");
  ts->data = m;
  ts->ops->setup = TSSetUp_Mri;
  ts->ops->step = TSStep_Mri;
  ts->ops->reset = TSReset_Mri;
  ts->ops->destroy = TSDestroy_Mri;
  ts->ops->view = TSView_Mri;
  ts->ops->setfromoptions = TSSetFromOptions_Mri;
  ts->default_adapt_type = TSADAPTNONE;  // the slow step comes from the rate classes
  ts->usessnes = PETSC_FALSE;
  if (ts->exact_final_time == TS_EXACTFINALTIME_UNSPECIFIED)
    ts->exact_final_time = TS_EXACTFINALTIME_MATCHSTEP;
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kSetHydroName, TSSetMultirateHydro_Mri));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kGetStatsMriName, TSGetMultirateStats_Mri));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kGetStatsName, TSGetIntegratorStats_Mri));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kUsesImexName, TSUsesImex_Mri));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kSetImplicitLinearName, TSSetImplicitLinear_Mri));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kFixClassesName, TSFixClasses_Mri));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kSetPhysicsName, TSSetMultiratePhysics_Mri));
  PetscFunctionReturn(0);
}

}  // namespace internal

PetscErrorCode SetMultirateHydro(TS ts, Hydro *hydro) {
  PetscFunctionBegin;
  PetscTryMethod(ts, kSetHydroName, (TS, Hydro *), (ts, hydro));
  PetscFunctionReturn(0);
}

PetscErrorCode SetMultiratePhysics(TS ts, ActivePhysics *physics) {
  PetscFunctionBegin;
  PetscTryMethod(ts, kSetPhysicsName, (TS, ActivePhysics *), (ts, physics));
  PetscFunctionReturn(0);
}

PetscErrorCode FixMultirateClasses(TS ts, const std::vector<int> &cls, double H) {
  PetscFunctionBegin;
  PetscTryMethod(ts, kFixClassesName, (TS, const std::vector<int> *, double), (ts, &cls, H));
  PetscFunctionReturn(0);
}

PetscErrorCode GetMultirateStats(TS ts, MultirateStats *stats, PetscBool *is_mri) {
  PetscErrorCode (*fn)(TS, MultirateStats *) = nullptr;
  PetscFunctionBegin;
  PetscCall(PetscObjectQueryFunction((PetscObject)ts, kGetStatsMriName, &fn));
  if (is_mri) *is_mri = fn ? PETSC_TRUE : PETSC_FALSE;
  if (fn) PetscCall((*fn)(ts, stats));
  PetscFunctionReturn(0);
}

}  // namespace sphark
