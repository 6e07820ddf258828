// integrators/ts_arkode_imex.cpp — the implicit stages of the TS type "arkode" in IMEX mode
// (-arkode_imex; ARKStep, Reynolds et al., ARKODE): f_I from the TS's IFunction, and the
// Newton-Krylov solve of integrators/implicit_stages.hpp (SPGMR, J_I v from the IJacobian, a
// PETSc PC) attached to ARKStep.
#include <nvector/nvector_petsc.h>

#include "integrators/ts_arkode.hpp"

namespace sphark::internal {

namespace {

ImplicitStages *StagesOfTS(void *user_data) { return &Data(static_cast<TS>(user_data))->stages; }

constexpr ImplicitModuleCalls kArkImplicitCalls = {
    "ARKStep",           ARKStepSetLinearSolver, ARKStepSetJacTimes,       ARKStepSetPreconditioner,
    ARKStepSetLinear,    ARKStepSetNonlinear,    ARKStepSetMaxNonlinIters, ARKStepSetMaxConvFails,
    ARKStepSetNonlinConvCoef, ARKStepSetEpsLin,  ARKStepSetPredictorMethod};

}  // namespace

int ComputeImplicitRHS(realtype t, N_Vector y, N_Vector fi, void *user_data) {
  TS ts = static_cast<TS>(user_data);
  if (const int outside = StateOutsideDomain(ts, t, y)) return outside;
  return ImplicitRhsOf(StagesOfTS(user_data), t, y, fi);
}

PetscErrorCode ApplyImplicitSettings(TS ts) {
  TSARKode *ark = Data(ts);

  PetscFunctionBegin;
  ark->stages.ts = ts;
  ark->stages.callback_error = &ark->callback_error;
  ark->stages.last_message = ark->last_message;
  PetscCall(ApplyImplicitStages<StagesOfTS>(&ark->stages, ark->mem, kArkImplicitCalls));
  PetscFunctionReturn(0);
}

PetscErrorCode GetPC(TS ts, PC *pc) {
  TSARKode *ark = Data(ts);

  PetscFunctionBegin;
  ark->stages.ts = ts;
  PetscCall(ImplicitStagesPC(&ark->stages, pc));
  PetscFunctionReturn(0);
}

}  // namespace sphark::internal
