// integrators/sundials_common.hpp — internals shared by the TS types "arkode" and "cvode" and
// the step-limit hook: the step-limit record composed on a TS, the exact-stop time of the coming
// step, SUNDIALS error-message capture and the error-weight function for vector rtol.
#pragma once

#include <petsc/private/tsimpl.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_nvector.h>
#include <sundials/sundials_types.h>

#include <cstddef>

#include "sphark/integrators.hpp"

namespace sphark::internal {

// Name of the TS types, and of the composed function they provide for GetIntegratorStats.
inline constexpr const char kTSARKode[] = "arkode";
inline constexpr const char kTSCVode[] = "cvode";
inline constexpr const char kGetStatsName[] = "SpharkTSGetIntegratorStats_C";
inline constexpr const char kUsesImexName[] = "SpharkTSUsesImplicitSplit_C";
inline constexpr const char kSetImplicitLinearName[] = "SpharkTSSetImplicitLinear_C";
inline constexpr const char kSetImexName[] = "SpharkTSSetIMEX_C";
inline constexpr const char kGetHistoryName[] = "SpharkTSGetIntegratorHistory_C";
inline constexpr const char kSetHistoryName[] = "SpharkTSSetIntegratorHistory_C";
using GetStatsFn = PetscErrorCode (*)(TS, IntegratorStats *);

// The record SetStepLimit composes on the TS (PetscContainer "SpharkStepLimit").
struct StepLimitData {
  StepLimitFn fn = nullptr;
  void *ctx = nullptr;
  PetscErrorCode (*user_prestep)(TS) = nullptr;  // chained TSPreStep set before SetStepLimit
  PetscBool captured = PETSC_FALSE;              // user's -ts_dt and adapt dt_max read
  PetscBool user_dt_set = PETSC_FALSE;
  PetscReal user_dt = 0;
  PetscReal user_adapt_dt_max = PETSC_MAX_REAL;
};

// The step-limit record of ts, or nullptr when no limit is set.
PetscErrorCode GetStepLimit(TS ts, StepLimitData **data);
// dt_max(t, Y) of the limit on ts; PETSC_INFINITY when there is none. Errors if fn fails or
// returns a non-positive or NaN value.
PetscErrorCode EvaluateStepLimit(TS ts, PetscReal t, Vec Y, PetscReal *dt_max);

// The time the coming step must end at exactly: the final time with MATCHSTEP, or the next
// TSSetTimeSpan time, whichever is first; PETSC_INFINITY if none.
PetscReal ExactStopTime(TS ts);

// Error weights w_i = 1 / (rtol_i |y_i| + atol_i) for a vector rtol (ARKODE/CVODE accept only a
// scalar rtol in their SS/SV tolerance calls, so a vector rtol goes through WFtolerances).
struct ErrorWeightData {
  Vec vrtol = nullptr, vatol = nullptr;  // borrowed from the TS
  PetscReal atol = 0;
};

// What both SUNDIALS types keep first in ts->data (which points to this base).
struct SundialsBase {
  MPI_Comm comm = MPI_COMM_NULL;  // SUNContext_Create keeps a pointer to it
  SUNContext sunctx = nullptr;
  TS ts = nullptr;
  char last_message[512] = "";        // last SUNDIALS error message
  PetscErrorCode callback_error = 0;  // PETSc error code of a failed RHS/limit callback
  ErrorWeightData ewt;
  // Counters of earlier (re)initialisations, added to the current SUNDIALS counters.
  long steps0 = 0, rhs0 = 0, netf0 = 0, ncfn0 = 0;
  // SUNDIALS steps from its own copy of the state: a change of ts->vec_sol between steps
  // (a post-step or event handler, TSSetSolution) must restart it, so the state after each
  // step is kept to detect that.
  Vec yprev = nullptr;  // the state at the start of the current step (for TSRollBack)
  Vec ylast = nullptr;  // the state at the end of the last step
  Vec work = nullptr;   // interpolation target (SUNDIALS may use ts->vec_sol as scratch)
  Vec last_sol = nullptr;
  PetscObjectState last_state = 0;
};

inline SundialsBase *Base(TS ts) {
  return static_cast<SundialsBase *>(ts->data);
}

// SUNDIALS error/warning sink (ARKErrHandlerFn/CVErrHandlerFn; user_data is a SundialsBase*):
// keeps the last error message, forwards everything to PetscInfo.
void SundialsErrHandler(int error_code, const char *module, const char *function, char *msg,
                        void *user_data);
// Error weights for a vector rtol (ARKEwtFn/CVEwtFn; user_data is the TS, as the integrators
// pass their user data, the TS, to it).
int ErrorWeights(N_Vector y, N_Vector ewt, void *user_data);
// Sets vrtol/vatol/atol of b->ewt from the TS.
PetscErrorCode SetUpErrorWeights(TS ts, SundialsBase *b);

// 1 if TSSetFunctionDomainError's test rejects y (SUNDIALS' "recoverable failure": it retries
// with a smaller step), 0 if y is accepted, -1 if the test failed.
int StateOutsideDomain(TS ts, realtype t, N_Vector y);

// The RHS y' = G(t, y) through TSComputeRHSFunction for ARKRhsFn/CVRhsFn (user_data is the TS);
// a PETSc error is kept in Base(ts)->callback_error and reported to SUNDIALS as unrecoverable (-1);
// a state outside the TS's function domain is a recoverable failure (1).
int ComputeRHS(realtype t, N_Vector y, N_Vector ydot, void *user_data);

// Errors if an IFunction is set (these types integrate y' = G(t, y) only).
PetscErrorCode CheckExplicitProblem(TS ts, const char *type);

// Creates b->sunctx on the TS communicator (kept in b->comm), the state copies; sets b->ts.
PetscErrorCode SetUpSundialsBase(TS ts, SundialsBase *b);
// Frees b->sunctx and the state copies, zeroes the accumulated counters.
PetscErrorCode DestroySundialsBase(SundialsBase *b);
// At the start of a step: whether ts->vec_sol differs from the state the last step ended
// with (then SUNDIALS must restart); keeps the start state in b->yprev.
PetscErrorCode BeginStep(TS ts, SundialsBase *b, PetscBool *changed);
// At the end of a successful step: keeps the state to compare with at the next BeginStep.
PetscErrorCode EndStep(TS ts, SundialsBase *b);

// -ts_adapt_monitor for the SUNDIALS types (TSAdapt is "none": SUNDIALS controls the step): one
// line per step in TSAdapt's format, with the step taken, the next step SUNDIALS chose, the
// trial steps it rejected within this step (error test or nonlinear solve) and, for CVODE, the
// order. A no-op without the option.
PetscErrorCode MonitorStep(TS ts, const char *integrator, PetscReal t_start, PetscReal h_taken,
                           PetscReal h_next, long rejected, int order);

// PETSc error code for a failed SUNDIALS step: the callback's own code if a callback failed,
// PETSC_ERR_NOT_CONVERGED for error-test/convergence failures and too much work, else _LIB.
PetscErrorCode FailureCode(const SundialsBase *b, int flag);
// Copies a *GetReturnFlagName result into buf and frees it.
void CopyFlagName(char *malloced, char *buf, size_t len);

// The type constructors registered by RegisterTSTypes.
PetscErrorCode TSCreate_ARKode(TS ts);
PetscErrorCode TSCreate_CVode(TS ts);
PetscErrorCode TSCreate_Mri(TS ts);  // src/integrators/ts_mri.cpp

// Checks the return flag of a SUNDIALS call (negative: error), adding SUNDIALS' message.
#define SPHARK_SUNCHECK(ts, call)                                                    \
  do {                                                                               \
    const int sphark_flag_ = (call);                                                 \
    PetscCheck(sphark_flag_ >= 0, PetscObjectComm((PetscObject)(ts)), PETSC_ERR_LIB, \
               "%s failed with flag %d%s%s", #call, sphark_flag_,                    \
               ::sphark::internal::Base(ts)->last_message[0] ? ": " : "",            \
               ::sphark::internal::Base(ts)->last_message);                          \
  } while (0)

}  // namespace sphark::internal
