// integrators/ts_cvode.cpp — PETSc TS type "cvode": CVODE's variable-order, variable-step
// Adams-Moulton method (orders 1-12) in Nordsieck form (Cohen & Hindmarsh 1996, Comput. Phys.
// 10, 138; Hindmarsh et al. 2005, ACM TOMS 31, 363; Byrne & Hindmarsh 1975) with the
// fixed-point corrector, optionally Anderson-accelerated (Walker & Ni 2011), so no Jacobian and
// no linear solver: a non-stiff integrator. One internal CVODE step per TS step.
//
// Options (in -help under "CVODE options"):
//   -cvode_max_order N   maximum Adams order, 1 .. 12 (CVodeSetMaxOrd; default 12)
//   -cvode_fp_m M        Anderson acceleration depth of the fixed-point solver (default 0)
//   -cvode_max_steps N   error after N CVODE steps in total (-1: no limit)
// Tolerances: -ts_rtol/-ts_atol, or TSSetTolerances (vector atol -> CVodeSVtolerances, vector
// rtol -> CVodeWFtolerances). Default exact final time: MATCHSTEP (CVodeSetStopTime).
#include <cvode/cvode.h>
#include <nvector/nvector_petsc.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <new>

#include "integrators/nvector_threads.hpp"
#include "integrators/sundials_common.hpp"

namespace sphark::internal {
namespace {

constexpr PetscInt kAdamsMaxOrder = 12;

struct TSCVode : SundialsBase {
  void *mem = nullptr;
  N_Vector y = nullptr;  // wraps ts->vec_sol
  N_Vector w = nullptr;  // wraps the interpolation work vector
  SUNNonlinearSolver nls = nullptr;
  PetscBool started = PETSC_FALSE;
  // Options.
  PetscInt max_order = kAdamsMaxOrder;
  PetscInt fp_m = 0;
  PetscInt max_steps = -1;
};

TSCVode *Data(TS ts) {
  return static_cast<TSCVode *>(Base(ts));
}

// Order and tolerances: after CVodeInit and every ReInit.
PetscErrorCode ApplySettings(TS ts) {
  TSCVode *cv = Data(ts);

  PetscFunctionBegin;
  SPHARK_SUNCHECK(ts, CVodeSetMaxOrd(cv->mem, (int)cv->max_order));
  if (cv->max_steps > 0) SPHARK_SUNCHECK(ts, CVodeSetMaxNumSteps(cv->mem, cv->max_steps));
  if (ts->vrtol) {
    PetscCall(SetUpErrorWeights(ts, cv));
    SPHARK_SUNCHECK(ts, CVodeWFtolerances(cv->mem, ErrorWeights));
  } else if (ts->vatol) {
    N_Vector vatol = N_VMake_Petsc(ts->vatol, cv->sunctx);  // copied by CVODE
    const int flag = CVodeSVtolerances(cv->mem, ts->rtol, vatol);
    N_VDestroy(vatol);
    SPHARK_SUNCHECK(ts, flag);
  } else {
    SPHARK_SUNCHECK(ts, CVodeSStolerances(cv->mem, ts->rtol, ts->atol));
  }
  PetscFunctionReturn(0);
}

// (Re)starts CVODE at (ptime, vec_sol), at order 1: first step, after rollback, new TSSolve.
PetscErrorCode Restart(TS ts) {
  TSCVode *cv = Data(ts);
  PetscReal dt_max, h0 = ts->time_step;

  PetscFunctionBegin;
  if (cv->started) {  // ReInit zeroes CVODE's counters: keep the totals
    long nst = 0, nfe = 0, netf = 0, ncfn = 0;
    SPHARK_SUNCHECK(ts, CVodeGetNumSteps(cv->mem, &nst));
    SPHARK_SUNCHECK(ts, CVodeGetNumRhsEvals(cv->mem, &nfe));
    SPHARK_SUNCHECK(ts, CVodeGetNumErrTestFails(cv->mem, &netf));
    SPHARK_SUNCHECK(ts, CVodeGetNumNonlinSolvConvFails(cv->mem, &ncfn));
    cv->steps0 += nst;
    cv->rhs0 += nfe;
    cv->netf0 += netf;
    cv->ncfn0 += ncfn;
  }
  SPHARK_SUNCHECK(ts, CVodeReInit(cv->mem, ts->ptime, cv->y));
  PetscCall(ApplySettings(ts));
  PetscCall(EvaluateStepLimit(ts, ts->ptime, ts->vec_sol, &dt_max));
  if (dt_max < PETSC_INFINITY) h0 = PetscMin(h0, dt_max);
  SPHARK_SUNCHECK(ts, CVodeSetInitStep(cv->mem, h0));
  cv->started = PETSC_TRUE;
  PetscFunctionReturn(0);
}

PetscErrorCode TSStep_CVode(TS ts) {
  TSCVode *cv = Data(ts);
  realtype tret = ts->ptime, hnext = 0;
  PetscBool changed = PETSC_FALSE;
  PetscReal tstop, dt_max;

  PetscFunctionBegin;
  N_VSetVector_Petsc(cv->y, ts->vec_sol);
  PetscCall(BeginStep(ts, cv, &changed));
  if (changed && cv->started && !ts->steprestart && !ts->steprollback)
    PetscCall(PetscInfo(ts, "The solution changed between steps: restarting CVODE\n"));
  if (!cv->started || changed || ts->steprestart || ts->steprollback) PetscCall(Restart(ts));

  // Stop time: final/span time, the time TSEvent asks for after a rollback.
  tstop = ExactStopTime(ts);
  if (ts->steprollback) tstop = PetscMin(tstop, ts->ptime + ts->time_step);
  // Step limit at the step start: CVODE's hmax bounds the steps it plans from now on; a step it
  // has already planned longer than that (hmax is applied when a step is chosen) is cut by tstop.
  PetscCall(EvaluateStepLimit(ts, ts->ptime, ts->vec_sol, &dt_max));
  if (dt_max < PETSC_INFINITY) {
    SPHARK_SUNCHECK(ts, CVodeSetMaxStep(cv->mem, dt_max));
    SPHARK_SUNCHECK(ts, CVodeGetCurrentStep(cv->mem, &hnext));
    if (hnext > dt_max) tstop = PetscMin(tstop, ts->ptime + dt_max);
  } else {
    SPHARK_SUNCHECK(ts, CVodeSetMaxStep(cv->mem, 0));  // 0: no bound
  }
  if (tstop < PETSC_INFINITY) SPHARK_SUNCHECK(ts, CVodeSetStopTime(cv->mem, tstop));

  // One internal step (tout only gives the direction in CV_ONE_STEP mode).
  const PetscReal t_start = ts->ptime;
  long netf_before = 0, ncfn_before = 0;
  if (ts->adapt && ts->adapt->monitor) {
    SPHARK_SUNCHECK(ts, CVodeGetNumErrTestFails(cv->mem, &netf_before));
    SPHARK_SUNCHECK(ts, CVodeGetNumNonlinSolvConvFails(cv->mem, &ncfn_before));
  }
  cv->callback_error = 0;
  cv->last_message[0] = '\0';
  const realtype tout = (tstop < PETSC_INFINITY) ? tstop : ts->max_time;
  const int flag = CVode(cv->mem, tout, cv->y, &tret, CV_ONE_STEP);
  if (flag < 0) {
    char name[64];
    realtype tcur = ts->ptime;
    (void)CVodeGetCurrentTime(cv->mem, &tcur);
    CopyFlagName(CVodeGetReturnFlagName(flag), name, sizeof(name));
    ts->reason = TS_DIVERGED_STEP_REJECTED;
    SETERRQ(PetscObjectComm((PetscObject)ts), FailureCode(cv, flag),
            "CVODE failed at t = %g: %s%s%s%s", (double)tcur, name, cv->last_message[0] ? ": " : "",
            cv->last_message, cv->callback_error ? " (a PETSc callback failed, see above)" : "");
  }
  SPHARK_SUNCHECK(ts, CVodeGetCurrentStep(cv->mem, &hnext));
  if (ts->adapt && ts->adapt->monitor) {
    long netf = 0, ncfn = 0;
    int q = 0;
    SPHARK_SUNCHECK(ts, CVodeGetNumErrTestFails(cv->mem, &netf));
    SPHARK_SUNCHECK(ts, CVodeGetNumNonlinSolvConvFails(cv->mem, &ncfn));
    SPHARK_SUNCHECK(ts, CVodeGetLastOrder(cv->mem, &q));
    PetscCall(MonitorStep(ts, "cvode", t_start, tret - t_start, hnext,
                          netf - netf_before + ncfn - ncfn_before, q));
  }
  ts->ptime = tret;
  ts->time_step = hnext;  // the next step, as TSRK reports it
  PetscCall(EndStep(ts, cv));
  if (cv->max_steps > 0) {
    long nst = 0;
    SPHARK_SUNCHECK(ts, CVodeGetNumSteps(cv->mem, &nst));
    PetscCheck(cv->steps0 + nst <= cv->max_steps, PetscObjectComm((PetscObject)ts),
               PETSC_ERR_NOT_CONVERGED,
               "CVODE took more than -cvode_max_steps %" PetscInt_FMT " steps, at t = %g",
               cv->max_steps, (double)tret);
  }
  PetscFunctionReturn(0);
}

PetscErrorCode TSInterpolate_CVode(TS ts, PetscReal t, Vec X) {
  TSCVode *cv = Data(ts);

  PetscFunctionBegin;
  PetscCheck(cv->mem && cv->started, PetscObjectComm((PetscObject)ts), PETSC_ERR_ORDER,
             "No CVODE step taken yet");
  PetscCheck(X, PetscObjectComm((PetscObject)ts), PETSC_ERR_ARG_NULL,
             "No vector to interpolate into (with -ts_exact_final_time interpolate, give TSSolve "
             "a Vec)");
  N_VSetVector_Petsc(cv->w, cv->work);  // not X: X may be ts->vec_sol, SUNDIALS' scratch
  SPHARK_SUNCHECK(ts, CVodeGetDky(cv->mem, t, 0, cv->w));
  PetscCall(VecCopy(cv->work, X));
  PetscFunctionReturn(0);
}

PetscErrorCode TSRollBack_CVode(TS ts) {
  PetscFunctionBegin;
  PetscCall(VecCopy(Data(ts)->yprev, ts->vec_sol));  // TSRollBack resets the times
  PetscFunctionReturn(0);
}

PetscErrorCode TSSetUp_CVode(TS ts) {
  TSCVode *cv = Data(ts);

  PetscFunctionBegin;
  PetscCall(CheckExplicitProblem(ts, kTSCVode));
  PetscCall(SetUpSundialsBase(ts, cv));
  cv->y = N_VMake_Petsc(ts->vec_sol, cv->sunctx);
  cv->w = N_VMake_Petsc(ts->vec_sol, cv->sunctx);
  PetscCheck(cv->y && cv->w, PetscObjectComm((PetscObject)ts), PETSC_ERR_LIB,
             "N_VMake_Petsc failed");
  PetscCall(UseThreadedVectorOps(cv->y));  // threaded; clones inherit them
  PetscCall(UseThreadedVectorOps(cv->w));
  cv->mem = CVodeCreate(CV_ADAMS, cv->sunctx);
  PetscCheck(cv->mem, PetscObjectComm((PetscObject)ts), PETSC_ERR_LIB, "CVodeCreate failed");
  SPHARK_SUNCHECK(
      ts, CVodeSetErrHandlerFn(cv->mem, SundialsErrHandler, static_cast<SundialsBase *>(cv)));
  SPHARK_SUNCHECK(ts, CVodeInit(cv->mem, ComputeRHS, ts->ptime, cv->y));
  SPHARK_SUNCHECK(ts, CVodeSetUserData(cv->mem, ts));
  // Fixed-point (functional) iteration for the Adams corrector, Anderson depth fp_m.
  cv->nls = SUNNonlinSol_FixedPoint(cv->y, (int)cv->fp_m, cv->sunctx);
  PetscCheck(cv->nls, PetscObjectComm((PetscObject)ts), PETSC_ERR_LIB,
             "SUNNonlinSol_FixedPoint failed");
  SPHARK_SUNCHECK(ts, CVodeSetNonlinearSolver(cv->mem, cv->nls));
  PetscCall(ApplySettings(ts));  // reports bad settings at set-up already
  cv->started = PETSC_FALSE;
  PetscFunctionReturn(0);
}

PetscErrorCode TSReset_CVode(TS ts) {
  TSCVode *cv = Data(ts);

  PetscFunctionBegin;
  if (cv->mem) CVodeFree(&cv->mem);
  cv->mem = nullptr;
  if (cv->nls) SUNNonlinSolFree(cv->nls);
  cv->nls = nullptr;
  if (cv->y) N_VDestroy(cv->y);  // the wrappers do not own their Vecs
  if (cv->w) N_VDestroy(cv->w);
  cv->y = cv->w = nullptr;
  PetscCall(DestroySundialsBase(cv));
  cv->started = PETSC_FALSE;
  PetscFunctionReturn(0);
}

PetscErrorCode TSDestroy_CVode(TS ts) {
  PetscFunctionBegin;
  PetscCall(TSReset_CVode(ts));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kGetStatsName, nullptr));
  delete Data(ts);
  ts->data = nullptr;
  PetscFunctionReturn(0);
}

PetscErrorCode TSSetFromOptions_CVode(TS ts, PetscOptionItems *PetscOptionsObject) {
  TSCVode *cv = Data(ts);
  MPI_Comm comm = PetscObjectComm((PetscObject)ts);

  PetscFunctionBegin;
  PetscOptionsHeadBegin(PetscOptionsObject, "CVODE options");
  PetscCall(PetscOptionsInt("-cvode_max_order", "Maximum Adams order (1-12)", "CVodeSetMaxOrd",
                            cv->max_order, &cv->max_order, nullptr));
  PetscCheck(cv->max_order >= 1 && cv->max_order <= kAdamsMaxOrder, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-cvode_max_order must be in 1 .. 12");
  PetscCall(PetscOptionsInt("-cvode_fp_m", "Anderson acceleration depth of the fixed point",
                            "SUNNonlinSol_FixedPoint", cv->fp_m, &cv->fp_m, nullptr));
  PetscCheck(cv->fp_m >= 0, comm, PETSC_ERR_ARG_OUTOFRANGE, "-cvode_fp_m must be >= 0");
  PetscCall(PetscOptionsInt("-cvode_max_steps", "Error after this many CVODE steps (-1: none)",
                            "CVodeSetMaxNumSteps", cv->max_steps, &cv->max_steps, nullptr));
  PetscOptionsHeadEnd();
  PetscFunctionReturn(0);
}

PetscErrorCode TSView_CVode(TS ts, PetscViewer viewer) {
  TSCVode *cv = Data(ts);
  PetscBool ascii = PETSC_FALSE;
  StepLimitData *limit = nullptr;

  PetscFunctionBegin;
  PetscCall(PetscObjectTypeCompare((PetscObject)viewer, PETSCVIEWERASCII, &ascii));
  if (!ascii) PetscFunctionReturn(0);
  PetscCall(PetscViewerASCIIPrintf(viewer,
                                   "  CVODE Adams, max order %" PetscInt_FMT
                                   ", fixed-point corrector (Anderson depth %" PetscInt_FMT ")\n",
                                   cv->max_order, cv->fp_m));
  PetscCall(PetscViewerASCIIPrintf(viewer, "  tolerances: rtol %g%s, atol %g%s\n", (double)ts->rtol,
                                   ts->vrtol ? " (a vector is set)" : "", (double)ts->atol,
                                   ts->vatol ? " (a vector is set)" : ""));
  PetscCall(GetStepLimit(ts, &limit));
  if (limit) PetscCall(PetscViewerASCIIPrintf(viewer, "  step limit set (CVodeSetMaxStep)\n"));
  if (cv->mem && cv->started) {
    long nst = 0, nfe = 0, netf = 0, ncfn = 0;
    int q = 0;
    (void)CVodeGetNumSteps(cv->mem, &nst);
    (void)CVodeGetNumRhsEvals(cv->mem, &nfe);
    (void)CVodeGetNumErrTestFails(cv->mem, &netf);
    (void)CVodeGetNumNonlinSolvConvFails(cv->mem, &ncfn);
    (void)CVodeGetLastOrder(cv->mem, &q);
    PetscCall(PetscViewerASCIIPrintf(viewer,
                                     "  CVODE steps %ld, RHS evaluations %ld, error-test "
                                     "failures %ld, corrector failures %ld, last order %d\n",
                                     cv->steps0 + nst, cv->rhs0 + nfe, cv->netf0 + netf,
                                     cv->ncfn0 + ncfn, q));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode TSGetIntegratorStats_CVode(TS ts, IntegratorStats *stats) {
  TSCVode *cv = Data(ts);
  long nfe = 0, netf = 0, ncfn = 0;

  PetscFunctionBegin;
  if (cv->mem && cv->started) {
    SPHARK_SUNCHECK(ts, CVodeGetNumRhsEvals(cv->mem, &nfe));
    SPHARK_SUNCHECK(ts, CVodeGetNumErrTestFails(cv->mem, &netf));
    SPHARK_SUNCHECK(ts, CVodeGetNumNonlinSolvConvFails(cv->mem, &ncfn));
  }
  stats->steps = ts->steps;
  stats->rejected = (PetscInt)(cv->netf0 + netf + cv->ncfn0 + ncfn);
  stats->rhs_evals = (PetscInt)(cv->rhs0 + nfe);
  PetscFunctionReturn(0);
}

}  // namespace

PetscErrorCode TSCreate_CVode(TS ts) {
  PetscFunctionBegin;
  auto *cv = new (std::nothrow) TSCVode();
  PetscCheck(cv, PETSC_COMM_SELF, PETSC_ERR_MEM, "Out of memory");
  cv->ts = ts;
  ts->data = static_cast<SundialsBase *>(cv);
  ts->ops->setup = TSSetUp_CVode;
  ts->ops->step = TSStep_CVode;
  ts->ops->interpolate = TSInterpolate_CVode;
  ts->ops->rollback = TSRollBack_CVode;
  ts->ops->reset = TSReset_CVode;
  ts->ops->destroy = TSDestroy_CVode;
  ts->ops->view = TSView_CVode;
  ts->ops->setfromoptions = TSSetFromOptions_CVode;
  ts->default_adapt_type = TSADAPTNONE;  // CVODE adapts step and order itself
  ts->usessnes = PETSC_FALSE;
  if (ts->exact_final_time == TS_EXACTFINALTIME_UNSPECIFIED)
    ts->exact_final_time = TS_EXACTFINALTIME_MATCHSTEP;
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kGetStatsName, TSGetIntegratorStats_CVode));
  PetscFunctionReturn(0);
}

}  // namespace sphark::internal
