// integrators/step_limit.cpp — a step limit dt <= dt_max(t, Y) (e.g. the CFL condition of SPH,
// Monaghan 1992, ARA&A 30, 543) honoured by every TS type. The limit is a record composed on the
// TS; the SUNDIALS types read it in their step, native PETSc types get it from a TSPreStep hook
// that bounds TSAdapt (adaptive methods) or sets the step (fixed-step methods: the fixed-CFL
// leapfrog of GADGET, Springel 2005, and SWIFT, Schaller et al. 2024).
#include "integrators/sundials_common.hpp"

namespace sphark {
namespace internal {
namespace {

constexpr const char kStepLimitName[] = "SpharkStepLimit";
// Relative slack for ending a fixed-step run exactly on the final time: a remainder within
// this fraction above the step is taken whole instead of leaving a sliver step behind.
constexpr PetscReal kMatchSlack = 1e-8;

// The record on ts (also when fn is NULL), or nullptr.
PetscErrorCode QueryRecord(TS ts, StepLimitData **data) {
  PetscContainer container = nullptr;
  void *ptr = nullptr;

  PetscFunctionBegin;
  *data = nullptr;
  PetscCall(PetscObjectQuery((PetscObject)ts, kStepLimitName, (PetscObject *)&container));
  if (!container) PetscFunctionReturn(0);
  PetscCall(PetscContainerGetPointer(container, &ptr));
  *data = static_cast<StepLimitData *>(ptr);
  PetscFunctionReturn(0);
}

// Reads once what the user asked for: -ts_dt (explicit step for fixed-step methods) and the
// TSAdapt maximum step (kept as an upper bound for adaptive methods).
PetscErrorCode CaptureUserSettings(TS ts, TSAdapt adapt, StepLimitData *d) {
  PetscObject obj = (PetscObject)ts;

  PetscFunctionBegin;
  if (d->captured) PetscFunctionReturn(0);
  PetscCall(PetscOptionsGetReal(obj->options, obj->prefix, "-ts_dt", &d->user_dt, &d->user_dt_set));
  PetscCall(TSAdaptGetStepLimits(adapt, nullptr, &d->user_adapt_dt_max));
  d->captured = PETSC_TRUE;
  PetscFunctionReturn(0);
}

// TSPreStep hook: chains the user's pre-step, then applies the limit for native TS types.
PetscErrorCode StepLimitPreStep(TS ts) {
  StepLimitData *d = nullptr;
  PetscBool sundials = PETSC_FALSE, fixed = PETSC_FALSE;
  TSAdapt adapt = nullptr;
  PetscReal dt_max;

  PetscFunctionBegin;
  PetscCall(QueryRecord(ts, &d));
  if (!d) PetscFunctionReturn(0);
  if (d->user_prestep) PetscCall((*d->user_prestep)(ts));
  if (!d->fn) PetscFunctionReturn(0);
  // arkode and cvode apply the limit inside their step; mri takes its steps from the classes.
  PetscCall(PetscObjectTypeCompareAny((PetscObject)ts, &sundials, kTSARKode, kTSCVode, "mri", ""));
  if (sundials) PetscFunctionReturn(0);

  PetscCall(TSGetAdapt(ts, &adapt));
  PetscCall(PetscObjectTypeCompare((PetscObject)adapt, TSADAPTNONE, &fixed));
  PetscCall(CaptureUserSettings(ts, adapt, d));
  PetscCall(EvaluateStepLimit(ts, ts->ptime, ts->vec_sol, &dt_max));

  if (!fixed) {
    // Adaptive: bound TSAdapt's choice of the next steps, and clip the coming one.
    const PetscReal hmax = PetscMin(dt_max, d->user_adapt_dt_max);
    PetscCall(TSAdaptSetStepLimits(adapt, PETSC_DEFAULT, hmax));
    if (ts->time_step > hmax) PetscCall(TSSetTimeStep(ts, hmax));
    PetscFunctionReturn(0);
  }
  // Fixed step: the step is the limit (or the user's -ts_dt when smaller).
  PetscReal dt = dt_max;
  if (d->user_dt_set) dt = PetscMin(dt, d->user_dt);
  if (dt >= PETSC_INFINITY) PetscFunctionReturn(0);  // no bound now: keep PETSc's step
  const PetscReal tstop = ExactStopTime(ts);
  if (tstop < PETSC_INFINITY) {
    const PetscReal remaining = tstop - ts->ptime;
    if (remaining > 0 && remaining <= 64 * PETSC_MACHINE_EPSILON * PetscAbsReal(tstop)) {
      // A remainder of a few ulps, left by a scheme that sums its stage times (composition
      // methods with negative substeps): it cannot move ptime, so land on the stop time.
      PetscCall(TSSetTime(ts, tstop));
      dt = remaining;
    } else if (remaining > 0 && remaining <= dt * (1 + kMatchSlack)) {
      dt = remaining;
    }
  }
  PetscCall(TSSetTimeStep(ts, dt));
  PetscFunctionReturn(0);
}

}  // namespace

PetscErrorCode GetStepLimit(TS ts, StepLimitData **data) {
  PetscFunctionBegin;
  PetscCall(QueryRecord(ts, data));
  if (*data && !(*data)->fn) *data = nullptr;
  PetscFunctionReturn(0);
}

PetscErrorCode EvaluateStepLimit(TS ts, PetscReal t, Vec Y, PetscReal *dt_max) {
  StepLimitData *d = nullptr;
  PetscReal dt = PETSC_INFINITY;

  PetscFunctionBegin;
  *dt_max = PETSC_INFINITY;
  PetscCall(GetStepLimit(ts, &d));
  if (!d) PetscFunctionReturn(0);
  PetscCall((*d->fn)(ts, t, Y, &dt, d->ctx));
  PetscCheck(dt > 0, PetscObjectComm((PetscObject)ts), PETSC_ERR_FP,
             "The step limit returned dt_max = %g at t = %g; it must be > 0 "
             "(PETSC_INFINITY for no limit)",
             (double)dt, (double)t);
  *dt_max = (dt >= PETSC_INFINITY) ? PETSC_INFINITY : dt;
  PetscFunctionReturn(0);
}

PetscReal ExactStopTime(TS ts) {
  PetscReal tstop = PETSC_INFINITY;
  if (ts->exact_final_time == TS_EXACTFINALTIME_MATCHSTEP && ts->max_time < PETSC_INFINITY)
    tstop = ts->max_time;
  if (ts->tspan) {
    const TSTimeSpan span = ts->tspan;
    const PetscReal tol = span->reltol * PetscAbsReal(ts->time_step) + span->abstol;
    for (PetscInt i = span->spanctr; i < span->num_span_times; ++i) {
      const PetscReal ti = span->span_times[i];
      if (ti > ts->ptime && !PetscIsCloseAtTol(ti, ts->ptime, tol, 0)) {
        tstop = PetscMin(tstop, ti);
        break;
      }
    }
  }
  return tstop;
}

}  // namespace internal

PetscErrorCode SetStepLimit(TS ts, StepLimitFn fn, void *ctx) {
  internal::StepLimitData *d = nullptr;

  PetscFunctionBegin;
  PetscValidHeaderSpecific(ts, TS_CLASSID, 1);
  PetscCall(internal::QueryRecord(ts, &d));
  if (!d) {
    PetscContainer container;
    PetscCall(PetscNew(&d));
    *d = internal::StepLimitData{};
    PetscCall(PetscContainerCreate(PetscObjectComm((PetscObject)ts), &container));
    PetscCall(PetscContainerSetPointer(container, d));
    PetscCall(PetscContainerSetUserDestroy(container, PetscContainerUserDestroyDefault));
    PetscCall(
        PetscObjectCompose((PetscObject)ts, internal::kStepLimitName, (PetscObject)container));
    PetscCall(PetscContainerDestroy(&container));  // the TS holds the reference now
  }
  d->fn = fn;
  d->ctx = ctx;
  d->captured = PETSC_FALSE;
  // Install the hook once, chaining whatever pre-step was there (unless it is the hook itself).
  if (ts->prestep != internal::StepLimitPreStep) {
    d->user_prestep = ts->prestep;
    PetscCall(TSSetPreStep(ts, internal::StepLimitPreStep));
  }
  PetscFunctionReturn(0);
}

}  // namespace sphark
