// integrators/implicit_stages.cpp — the implicit stage solves from a TS's IFunction / IJacobian
// (integrators/implicit_stages.hpp): f_I, J_I v at the Newton iterate, the PC at s = 1/gamma, the
// Newton-Krylov options and settings, shared by ARKStep (IMEX) and MRIStep (IMEX-MRI-GARK).
#include "integrators/implicit_stages.hpp"

#include <nvector/nvector_petsc.h>
#include <petsc/private/petscimpl.h>  // PetscObjectStateGet
#include <sunlinsol/sunlinsol_spgmr.h>

namespace sphark::internal {

namespace {

int Fail(ImplicitStages *s, PetscErrorCode ierr) {
  if (s->callback_error) *s->callback_error = ierr;
  return -1;
}

// Forms the IJacobian A = shift I - J_I at (t, y) (and its preconditioning matrix).
PetscErrorCode FormIJacobian(ImplicitStages *s, PetscReal t, Vec Y, PetscReal shift) {
  Mat A = nullptr, P = nullptr;

  PetscFunctionBegin;
  PetscCall(TSGetIJacobian(s->ts, &A, &P, nullptr, nullptr));
  PetscCall(TSComputeIJacobian(s->ts, t, Y, s->zero, shift, A, P, PETSC_TRUE));
  s->jac_shift = shift;
  s->jac_vec = Y;
  PetscCall(PetscObjectStateGet((PetscObject)Y, &s->jac_vec_state));
  PetscFunctionReturn(0);
}

// The IJacobian at y unless it was formed there already: J_I v at the Newton iterate itself
// (ARKODE passes it), so the Newton iteration is not slowed by a lagged Jacobian.
PetscErrorCode UpdateIJacobian(ImplicitStages *s, PetscReal t, Vec Y) {
  PetscObjectState state;

  PetscFunctionBegin;
  PetscCall(PetscObjectStateGet((PetscObject)Y, &state));
  if (Y != s->jac_vec || state != s->jac_vec_state) PetscCall(FormIJacobian(s, t, Y, s->jac_shift));
  PetscFunctionReturn(0);
}

}  // namespace

int ImplicitRhsOf(ImplicitStages *s, realtype t, N_Vector y, N_Vector fi) {
  Vec F = N_VGetVector_Petsc(fi);
  PetscErrorCode ierr = TSComputeIFunction(s->ts, t, N_VGetVector_Petsc(y), s->zero, F, PETSC_TRUE);
  if (!ierr) ierr = VecScale(F, -1);
  return ierr ? Fail(s, ierr) : 0;
}

// ARKLsJacTimesSetupFn: the IJacobian at the Newton iterate (shift 0: A = -J_I).
int JacTimesSetupOf(ImplicitStages *s, realtype t, N_Vector y) {
  const PetscErrorCode ierr = FormIJacobian(s, t, N_VGetVector_Petsc(y), 0);
  return ierr ? Fail(s, ierr) : 0;
}

// ARKLsJacTimesVecFn: J_I(y) v = shift v - A v, A formed at y with the last shift.
int JacTimesOf(ImplicitStages *s, N_Vector v, N_Vector Jv, realtype t, N_Vector y) {
  Mat A = nullptr;
  Vec V = N_VGetVector_Petsc(v), JV = N_VGetVector_Petsc(Jv);
  PetscErrorCode ierr = UpdateIJacobian(s, t, N_VGetVector_Petsc(y));
  if (!ierr) ierr = TSGetIJacobian(s->ts, &A, nullptr, nullptr, nullptr);
  if (!ierr) ierr = MatMult(A, V, JV);
  if (!ierr) ierr = VecAXPBY(JV, s->jac_shift, -1, V);
  return ierr ? Fail(s, ierr) : 0;
}

// ARKLsPrecSetupFn: the PC on the IJacobian at shift 1/gamma, (1/gamma) (I - gamma J_I).
int PrecSetupOf(ImplicitStages *s, realtype t, N_Vector y, booleantype *jcur, realtype gamma) {
  Mat A = nullptr, P = nullptr;
  PetscErrorCode ierr = FormIJacobian(s, t, N_VGetVector_Petsc(y), 1 / gamma);
  if (!ierr) ierr = TSGetIJacobian(s->ts, &A, &P, nullptr, nullptr);
  if (!ierr) ierr = PCSetOperators(s->pc, A, P);
  if (!ierr) ierr = PCSetUp(s->pc);
  if (ierr) return Fail(s, ierr);
  s->pc_gamma = gamma;
  *jcur = SUNTRUE;
  return 0;
}

// ARKLsPrecSolveFn: z = (I - gamma J_I)^-1 r approximately, = gamma^-1 PC(r) for the PC of
// (1/gamma)(I - gamma J_I).
int PrecSolveOf(ImplicitStages *s, N_Vector r, N_Vector z) {
  Vec Z = N_VGetVector_Petsc(z);
  PetscErrorCode ierr = PCApply(s->pc, N_VGetVector_Petsc(r), Z);
  if (!ierr) ierr = VecScale(Z, 1 / s->pc_gamma);
  return ierr ? Fail(s, ierr) : 0;
}

PetscErrorCode ImplicitStagesOptionsRead(PetscOptionItems *PetscOptionsObject, ImplicitStages *s,
                                         MPI_Comm comm) {
  PetscFunctionBegin;
  PetscCall(PetscOptionsBool("-arkode_implicit_linear",
                             "The implicit part is linear in y: one Newton iteration per stage",
                             "ARKStepSetLinear", s->implicit_linear, &s->implicit_linear, nullptr));
  PetscCall(PetscOptionsBool("-arkode_dq_jtimes",
                             "Jacobian-vector products by ARKODE's difference quotient of f_I "
                             "instead of the IJacobian",
                             "ARKStepSetJacTimes", s->dq_jtimes, &s->dq_jtimes, nullptr));
  PetscCall(PetscOptionsInt("-arkode_max_nonlin_iters", "Newton iterations per implicit stage "
                            "(0: ARKODE's default 3)", "ARKStepSetMaxNonlinIters",
                            s->max_nonlin_iters, &s->max_nonlin_iters, nullptr));
  PetscCall(PetscOptionsInt("-arkode_max_conv_fails", "Nonlinear convergence failures allowed "
                            "per step (0: ARKODE's default 10; not with -ts_type mri)",
                            "ARKStepSetMaxConvFails", s->max_conv_fails, &s->max_conv_fails, nullptr));
  PetscCall(PetscOptionsReal("-arkode_nonlin_conv_coef", "Newton convergence coefficient "
                             "(0: ARKODE's default 0.1)", "ARKStepSetNonlinConvCoef",
                             s->nonlin_conv_coef, &s->nonlin_conv_coef, nullptr));
  PetscCall(PetscOptionsInt("-arkode_krylov_maxl", "SPGMR Krylov dimension (SUNDIALS' own default 5 leaves stiff solves unconverged)",
                            "SUNLinSol_SPGMR", s->krylov_maxl, &s->krylov_maxl, nullptr));
  PetscCall(PetscOptionsReal("-arkode_eps_lin", "Linear/nonlinear tolerance ratio (0: ARKODE's "
                             "0.05)", "ARKStepSetEpsLin", s->eps_lin, &s->eps_lin, nullptr));
  PetscCall(PetscOptionsInt("-arkode_predictor", "Implicit stage predictor 0-4 (-1: ARKODE's "
                            "default)", "ARKStepSetPredictorMethod", s->predictor,
                            &s->predictor, nullptr));
  PetscCheck(s->max_nonlin_iters >= 0 && s->max_conv_fails >= 0 && s->krylov_maxl >= 1 &&
                 s->nonlin_conv_coef >= 0 && s->eps_lin >= 0 && s->predictor <= 4,
             comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-arkode_max_nonlin_iters, _max_conv_fails, _nonlin_conv_coef and _eps_lin must be "
             ">= 0, -arkode_krylov_maxl >= 1, -arkode_predictor at most 4");
  PetscFunctionReturn(0);
}

PetscErrorCode ImplicitStagesPC(ImplicitStages *s, PC *pc) {
  PetscFunctionBegin;
  if (!s->pc) {
    PetscCall(PCCreate(PetscObjectComm((PetscObject)s->ts), &s->pc));
    PetscCall(PetscObjectIncrementTabLevel((PetscObject)s->pc, (PetscObject)s->ts, 1));
    PetscCall(PCSetOptionsPrefix(s->pc, "arkode_"));
    PetscCall(PCSetType(s->pc, PCJACOBI));
  }
  *pc = s->pc;
  PetscFunctionReturn(0);
}

PetscErrorCode ImplicitStagesPCFromOptions(ImplicitStages *s) {
  PC pc = nullptr;
  PetscBool none;
  PetscFunctionBegin;
  PetscCall(ImplicitStagesPC(s, &pc));
  PetscCall(PCSetFromOptions(pc));
  PetscCall(PetscObjectTypeCompare((PetscObject)pc, PCNONE, &none));
  s->use_pc = none ? PETSC_FALSE : PETSC_TRUE;
  PetscFunctionReturn(0);
}

PetscErrorCode ImplicitStagesSetUp(ImplicitStages *s, N_Vector y, SUNContext ctx) {
  PetscFunctionBegin;
  PetscCall(ImplicitStagesReset(s));
  PetscCall(VecDuplicate(N_VGetVector_Petsc(y), &s->zero));
  PetscCall(VecZeroEntries(s->zero));
  s->ls = SUNLinSol_SPGMR(y, s->use_pc ? SUN_PREC_LEFT : SUN_PREC_NONE, (int)s->krylov_maxl, ctx);
  PetscCheck(s->ls, PETSC_COMM_SELF, PETSC_ERR_LIB, "SUNLinSol_SPGMR failed");
  PetscFunctionReturn(0);
}

PetscErrorCode ImplicitStagesReset(ImplicitStages *s) {
  PetscFunctionBegin;
  if (s->ls) SUNLinSolFree(s->ls);
  s->ls = nullptr;
  PetscCall(VecDestroy(&s->zero));
  s->jac_vec = nullptr;
  PetscFunctionReturn(0);
}

PetscErrorCode ImplicitStagesDestroy(ImplicitStages *s) {
  PetscFunctionBegin;
  PetscCall(ImplicitStagesReset(s));
  PetscCall(PCDestroy(&s->pc));
  PetscFunctionReturn(0);
}

PetscErrorCode ImplicitStagesView(const ImplicitStages *s, PetscViewer viewer) {
  PetscFunctionBegin;
  PetscCall(PetscViewerASCIIPrintf(viewer,
                                   "  implicit stages: %s Newton, SPGMR (maxl %" PetscInt_FMT
                                   "), J v by %s, %s preconditioner\n",
                                   s->implicit_linear ? "linear (one iteration)" : "nonlinear",
                                   s->krylov_maxl,
                                   s->dq_jtimes ? "difference quotients" : "the IJacobian",
                                   s->use_pc ? "PETSc PC" : "no"));
  if (s->use_pc && s->pc) {
    PetscCall(PetscViewerASCIIPushTab(viewer));
    PetscCall(PCView(s->pc, viewer));
    PetscCall(PetscViewerASCIIPopTab(viewer));
  }
  PetscFunctionReturn(0);
}

#define SPHARK_STAGECHECK(call)                                                                \
  do {                                                                                         \
    const int flag_ = (call);                                                                  \
    PetscCheck(flag_ >= 0, PetscObjectComm((PetscObject)s->ts), PETSC_ERR_LIB,                 \
               "%s: %s failed with flag %d%s%s", calls.module, #call, flag_,            \
               s->last_message[0] ? ": " : "", s->last_message);                             \
  } while (0)

PetscErrorCode ApplyImplicitStages(ImplicitStages *s, void *mem, const ImplicitModuleCalls &calls,
                                   ARKLsJacTimesSetupFn jts, ARKLsJacTimesVecFn jtv,
                                   ARKLsPrecSetupFn ps, ARKLsPrecSolveFn psol) {
  TSIJacobian ijacobian = nullptr;

  PetscFunctionBegin;
  SPHARK_STAGECHECK(calls.SetLinearSolver(mem, s->ls, nullptr));
  PetscCall(TSGetIJacobian(s->ts, nullptr, nullptr, &ijacobian, nullptr));
  if (ijacobian) {
    if (!s->dq_jtimes) SPHARK_STAGECHECK(calls.SetJacTimes(mem, jts, jtv));
    if (s->use_pc) SPHARK_STAGECHECK(calls.SetPreconditioner(mem, ps, psol));
  }
  if (s->implicit_linear)
    SPHARK_STAGECHECK(calls.SetLinear(mem, 1));  // time-dependent: re-form each setup
  else
    SPHARK_STAGECHECK(calls.SetNonlinear(mem));
  if (s->max_nonlin_iters > 0) SPHARK_STAGECHECK(calls.SetMaxNonlinIters(mem, (int)s->max_nonlin_iters));
  if (s->max_conv_fails > 0) {
    PetscCheck(calls.SetMaxConvFails, PetscObjectComm((PetscObject)s->ts), PETSC_ERR_SUP,
               "-arkode_max_conv_fails is not available with %s (SUNDIALS 6.4.1 has no such setting there)",
               calls.module);
    SPHARK_STAGECHECK(calls.SetMaxConvFails(mem, (int)s->max_conv_fails));
  }
  if (s->nonlin_conv_coef > 0) SPHARK_STAGECHECK(calls.SetNonlinConvCoef(mem, s->nonlin_conv_coef));
  if (s->eps_lin > 0) SPHARK_STAGECHECK(calls.SetEpsLin(mem, s->eps_lin));
  if (s->predictor >= 0) SPHARK_STAGECHECK(calls.SetPredictorMethod(mem, (int)s->predictor));
  PetscFunctionReturn(0);
}

}  // namespace sphark::internal
