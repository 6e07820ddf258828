// integrators/sundials_common.cpp — shared pieces of the SUNDIALS TS types (SUNDIALS: Hindmarsh
// et al. 2005, ACM TOMS 31, 363): SUNContext, the RHS and error-weight callbacks on wrapped
// PETSc Vecs (N_VMake_Petsc), SUNDIALS message capture, type registration and the uniform
// integrator counters.
#include "integrators/sundials_common.hpp"

#include <nvector/nvector_petsc.h>

#include <cstdlib>
#include <utility>

namespace sphark {
namespace internal {

// --- Callbacks ----------------------------------------------------------------------------

int StateOutsideDomain(TS ts, realtype t, N_Vector y) {
  PetscBool accept = PETSC_TRUE;
  const PetscErrorCode ierr = TSFunctionDomainError(ts, t, N_VGetVector_Petsc(y), &accept);
  if (ierr) {
    Base(ts)->callback_error = ierr;
    return -1;
  }
  return accept ? 0 : 1;
}

int ComputeRHS(realtype t, N_Vector y, N_Vector ydot, void *user_data) {
  TS ts = static_cast<TS>(user_data);
  if (const int outside = StateOutsideDomain(ts, t, y)) return outside;
  const PetscErrorCode ierr =
      TSComputeRHSFunction(ts, t, N_VGetVector_Petsc(y), N_VGetVector_Petsc(ydot));
  if (ierr) {
    Base(ts)->callback_error = ierr;
    return -1;  // unrecoverable: a positive PETSc code would read as "recoverable" to SUNDIALS
  }
  return 0;
}

// w = 1 / (vrtol |y| + atol), failing if a weight is not positive (also for NaN in y).
static PetscErrorCode ErrorWeightsImpl(const ErrorWeightData &e, Vec Y, Vec W, PetscBool *ok) {
  PetscReal wmin;

  PetscFunctionBegin;
  PetscCall(VecCopy(Y, W));
  PetscCall(VecAbs(W));
  PetscCall(VecPointwiseMult(W, W, e.vrtol));
  if (e.vatol)
    PetscCall(VecAXPY(W, 1.0, e.vatol));
  else
    PetscCall(VecShift(W, e.atol));
  PetscCall(VecMin(W, nullptr, &wmin));
  *ok = (wmin > 0) ? PETSC_TRUE : PETSC_FALSE;  // false for NaN too
  if (*ok) PetscCall(VecReciprocal(W));
  PetscFunctionReturn(0);
}

int ErrorWeights(N_Vector y, N_Vector ewt, void *user_data) {
  TS ts = static_cast<TS>(user_data);
  PetscBool ok = PETSC_FALSE;
  const PetscErrorCode ierr =
      ErrorWeightsImpl(Base(ts)->ewt, N_VGetVector_Petsc(y), N_VGetVector_Petsc(ewt), &ok);
  if (ierr) Base(ts)->callback_error = ierr;
  return (ierr || !ok) ? -1 : 0;
}

PetscErrorCode SetUpErrorWeights(TS ts, SundialsBase *b) {
  PetscFunctionBegin;
  b->ewt.vrtol = ts->vrtol;
  b->ewt.vatol = ts->vatol;
  b->ewt.atol = ts->atol;
  PetscFunctionReturn(0);
}

void SundialsErrHandler(int error_code, const char *module, const char *function, char *msg,
                        void *user_data) {
  auto *b = static_cast<SundialsBase *>(user_data);
  const bool warning = (error_code > 0);  // ARK_WARNING / CV_WARNING = 99
  if (!warning) (void)PetscSNPrintf(b->last_message, sizeof(b->last_message), "%s", msg);
  (void)PetscInfo(b->ts, "%s %s in %s: %s\n", module, warning ? "warning" : "error", function, msg);
}

// --- Set-up helpers -------------------------------------------------------------------------

PetscErrorCode CheckExplicitProblem(TS ts, const char *type) {
  TSIFunction ifunction = nullptr;

  PetscFunctionBegin;
  PetscCall(TSGetIFunction(ts, nullptr, &ifunction, nullptr));
  PetscCheck(!ifunction, PetscObjectComm((PetscObject)ts), PETSC_ERR_SUP,
             "TS type %s integrates y' = G(t, y) given by TSSetRHSFunction; "
             "an IFunction is not supported",
             type);
  PetscFunctionReturn(0);
}

PetscErrorCode SetUpSundialsBase(TS ts, SundialsBase *b) {
  PetscFunctionBegin;
  b->ts = ts;
  if (!b->sunctx) {
    b->comm = PetscObjectComm((PetscObject)ts);
    // SUNContext_Create takes a pointer to the communicator and keeps it: b->comm lives on.
    PetscCheck(SUNContext_Create(static_cast<void *>(&b->comm), &b->sunctx) == 0, b->comm,
               PETSC_ERR_LIB, "SUNContext_Create failed");
  }
  PetscCall(VecDuplicate(ts->vec_sol, &b->yprev));
  PetscCall(VecDuplicate(ts->vec_sol, &b->ylast));
  PetscCall(VecDuplicate(ts->vec_sol, &b->work));
  b->last_sol = nullptr;
  PetscFunctionReturn(0);
}

PetscErrorCode DestroySundialsBase(SundialsBase *b) {
  PetscFunctionBegin;
  if (b->sunctx)
    PetscCheck(SUNContext_Free(&b->sunctx) == 0, b->comm, PETSC_ERR_LIB, "SUNContext_Free failed");
  b->sunctx = nullptr;
  PetscCall(VecDestroy(&b->yprev));
  PetscCall(VecDestroy(&b->ylast));
  PetscCall(VecDestroy(&b->work));
  b->last_sol = nullptr;
  b->ewt = ErrorWeightData{};
  b->steps0 = b->rhs0 = b->netf0 = b->ncfn0 = 0;
  PetscFunctionReturn(0);
}

PetscErrorCode BeginStep(TS ts, SundialsBase *b, PetscBool *changed) {
  PetscObjectState state;

  PetscFunctionBegin;
  PetscCall(PetscObjectStateGet((PetscObject)ts->vec_sol, &state));
  if (b->last_sol != ts->vec_sol) {
    *changed = PETSC_TRUE;
  } else if (state == b->last_state) {
    *changed = PETSC_FALSE;
  } else {  // written to (perhaps only through VecGetArray): compare the values
    PetscBool equal;
    PetscCall(VecEqual(ts->vec_sol, b->ylast, &equal));
    *changed = equal ? PETSC_FALSE : PETSC_TRUE;
  }
  std::swap(b->yprev, b->ylast);  // yprev now holds the state the last step ended with
  if (*changed) PetscCall(VecCopy(ts->vec_sol, b->yprev));
  PetscFunctionReturn(0);
}

PetscErrorCode EndStep(TS ts, SundialsBase *b) {
  PetscFunctionBegin;
  PetscCall(VecCopy(ts->vec_sol, b->ylast));
  PetscCall(PetscObjectStateGet((PetscObject)ts->vec_sol, &b->last_state));
  b->last_sol = ts->vec_sol;
  PetscFunctionReturn(0);
}

PetscErrorCode MonitorStep(TS ts, const char *integrator, PetscReal t_start, PetscReal h_taken,
                           PetscReal h_next, long rejected, int order) {
  PetscFunctionBegin;
  if (!ts->adapt || !ts->adapt->monitor) PetscFunctionReturn(0);
  PetscViewer v = ts->adapt->monitor;
  PetscCall(PetscViewerASCIIAddTab(v, ((PetscObject)ts)->tablevel));
  if (order > 0)
    PetscCall(PetscViewerASCIIPrintf(v,
                                     "    TSAdapt %s %s %3" PetscInt_FMT " accepted t=%-11g+%10.3e "
                                     "dt=%-10.3e order %d, %ld trial steps rejected\n",
                                     integrator, ((PetscObject)ts)->type_name, ts->steps,
                                     (double)t_start, (double)h_taken, (double)h_next, order,
                                     rejected));
  else
    PetscCall(PetscViewerASCIIPrintf(v,
                                     "    TSAdapt %s %s %3" PetscInt_FMT " accepted t=%-11g+%10.3e "
                                     "dt=%-10.3e %ld trial steps rejected\n",
                                     integrator, ((PetscObject)ts)->type_name, ts->steps,
                                     (double)t_start, (double)h_taken, (double)h_next, rejected));
  PetscCall(PetscViewerASCIISubtractTab(v, ((PetscObject)ts)->tablevel));
  PetscFunctionReturn(0);
}

PetscErrorCode FailureCode(const SundialsBase *b, int flag) {
  if (b->callback_error) return b->callback_error;
  // TOO_MUCH_WORK, TOO_MUCH_ACC, ERR_FAILURE, CONV_FAILURE (-1 .. -4, same in ARKODE and CVODE)
  if (flag >= -4 && flag <= -1) return PETSC_ERR_NOT_CONVERGED;
  return PETSC_ERR_LIB;
}

void CopyFlagName(char *malloced, char *buf, size_t len) {
  (void)PetscSNPrintf(buf, len, "%s", malloced ? malloced : "unknown flag");
  std::free(malloced);  // SUNDIALS' *GetReturnFlagName allocates the string with malloc
}

}  // namespace internal

// --- Public API -----------------------------------------------------------------------------

PetscErrorCode RegisterTSTypes() {
  PetscFunctionBegin;
  // TSRegister replaces an existing entry of the same name, so repeated calls are harmless.
  PetscCall(TSRegister(internal::kTSARKode, internal::TSCreate_ARKode));
  PetscCall(TSRegister(internal::kTSCVode, internal::TSCreate_CVode));
  PetscCall(TSRegister("mri", internal::TSCreate_Mri));
  PetscFunctionReturn(0);
}

PetscErrorCode GetIntegratorStats(TS ts, IntegratorStats *stats) {
  internal::GetStatsFn get = nullptr;

  PetscFunctionBegin;
  PetscValidHeaderSpecific(ts, TS_CLASSID, 1);
  PetscValidPointer(stats, 2);
  *stats = IntegratorStats{};
  PetscCall(PetscObjectQueryFunction((PetscObject)ts, internal::kGetStatsName, &get));
  if (get) {
    PetscCall((*get)(ts, stats));
    PetscFunctionReturn(0);
  }
  // Native PETSc types: steps and rejections from TS; RHS evaluations are the caller's count;
  // Newton and Krylov iterations for types with a SNES (e.g. arkimex).
  PetscCall(TSGetStepNumber(ts, &stats->steps));
  PetscCall(TSGetStepRejections(ts, &stats->rejected));
  PetscBool imex = PETSC_FALSE;
  PetscCall(UsesImplicitSplit(ts, &imex));
  if (imex) {
    PetscCall(TSGetSNESIterations(ts, &stats->nonlinear_iters));
    PetscCall(TSGetKSPIterations(ts, &stats->linear_iters));
    PetscCall(TSGetSNESFailures(ts, &stats->nonlinear_fails));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode UsesImplicitSplit(TS ts, PetscBool *imex) {
  PetscErrorCode (*query)(TS, PetscBool *) = nullptr;

  PetscFunctionBegin;
  PetscValidHeaderSpecific(ts, TS_CLASSID, 1);
  *imex = PETSC_FALSE;
  PetscCall(PetscObjectQueryFunction((PetscObject)ts, internal::kUsesImexName, &query));
  if (query) PetscCall((*query)(ts, imex));
  else PetscCall(PetscObjectTypeCompare((PetscObject)ts, TSARKIMEX, imex));
  PetscFunctionReturn(0);
}

PetscErrorCode SetIMEX(TS ts, PetscBool imex) {
  PetscFunctionBegin;
  PetscValidHeaderSpecific(ts, TS_CLASSID, 1);
  PetscTryMethod(ts, internal::kSetImexName, (TS, PetscBool), (ts, imex));
  PetscFunctionReturn(0);
}

PetscErrorCode SetImplicitLinear(TS ts, PetscBool linear) {
  PetscFunctionBegin;
  PetscValidHeaderSpecific(ts, TS_CLASSID, 1);
  PetscTryMethod(ts, internal::kSetImplicitLinearName, (TS, PetscBool), (ts, linear));
  PetscFunctionReturn(0);
}

}  // namespace sphark
