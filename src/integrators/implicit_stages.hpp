// integrators/implicit_stages.hpp — the implicit stage solves of an ARKODE module whose implicit
// part f_I comes from a TS's IFunction F(t, y, y') = y' - f_I(t, y) and IJacobian: SUNDIALS'
// Newton iteration with SPGMR (Saad & Schultz 1986), Jacobian-vector products from the IJacobian
// A = s I - J_I at the Newton iterate, and a left preconditioner that is a PETSc PC on the
// IJacobian's preconditioning matrix at s = 1/gamma (Jacobi by default). One copy of this serves
// ARKStep (the TS type arkode in IMEX mode, ts_arkode_imex.cpp) and MRIStep's slow implicit part
// (the TS type mri with implicit physics, IMEX-MRI-GARK; ts_mri.cpp, multirate_mri.cpp).
//
// The module's user data differs (ARKStep: the TS; MRIStep: a nesting level of MultirateMRI), so
// the SUNDIALS callbacks are templates on a function that finds the ImplicitStages from it.
#pragma once

#include <arkode/arkode_ls.h>
#include <petscpc.h>
#include <petscts.h>
#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_nvector.h>

namespace sphark::internal {

struct ImplicitStages {
  TS ts = nullptr;                           // whose IFunction / IJacobian is f_I
  PetscErrorCode *callback_error = nullptr;  // where a failed callback leaves its PETSc error
  const char *last_message = "";           // SUNDIALS' last error message, for failed settings
  // Options (-arkode_implicit_linear, -arkode_dq_jtimes, -arkode_max_nonlin_iters, ...).
  PetscBool implicit_linear = PETSC_FALSE;
  PetscInt max_nonlin_iters = 0;  // 0: ARKODE's defaults for these
  PetscInt max_conv_fails = 0;
  PetscReal nonlin_conv_coef = 0;
  PetscInt krylov_maxl = 30;      // SUNDIALS' default 5 truncates stiff diffusion solves
  PetscReal eps_lin = 0;
  PetscInt predictor = -1;
  PetscBool use_pc = PETSC_TRUE;      // pc type is not "none"
  PetscBool dq_jtimes = PETSC_FALSE;  // -arkode_dq_jtimes: ARKODE's difference quotient
  // Solver state.
  SUNLinearSolver ls = nullptr;
  PC pc = nullptr;                    // created on first use, options prefix -arkode_
  Vec zero = nullptr;                 // y' = 0 for f_I = -F(t, y, 0)
  PetscReal jac_shift = 0;            // the shift the IJacobian matrix was last formed with
  Vec jac_vec = nullptr;              // ... the state it was formed at, and its object state
  PetscObjectState jac_vec_state = 0;
  PetscReal pc_gamma = 1;             // gamma of the last preconditioner set-up
};

// The Newton-Krylov options (-arkode_implicit_linear ... -arkode_predictor), inside an open
// options section; checked here.
PetscErrorCode ImplicitStagesOptionsRead(PetscOptionItems *PetscOptionsObject, ImplicitStages *s,
                                         MPI_Comm comm);
// The PC (created with the options prefix -arkode_, Jacobi), its options (-arkode_pc_type ...)
// and use_pc from them.
PetscErrorCode ImplicitStagesPC(ImplicitStages *s, PC *pc);
PetscErrorCode ImplicitStagesPCFromOptions(ImplicitStages *s);
// The zero y' and SPGMR on y's layout (after the module is created; again after Reset).
PetscErrorCode ImplicitStagesSetUp(ImplicitStages *s, N_Vector y, SUNContext ctx);
PetscErrorCode ImplicitStagesReset(ImplicitStages *s);  // the solver and the zero vector
PetscErrorCode ImplicitStagesDestroy(ImplicitStages *s);  // also the PC
// "implicit stages: ..." for -ts_view, and the PC.
PetscErrorCode ImplicitStagesView(const ImplicitStages *s, PetscViewer viewer);

// The bodies of the callbacks (0 on success, -1 with *callback_error set).
int ImplicitRhsOf(ImplicitStages *s, realtype t, N_Vector y, N_Vector fi);  // f_I = -F(t, y, 0)
int JacTimesSetupOf(ImplicitStages *s, realtype t, N_Vector y);
int JacTimesOf(ImplicitStages *s, N_Vector v, N_Vector Jv, realtype t, N_Vector y);
int PrecSetupOf(ImplicitStages *s, realtype t, N_Vector y, booleantype *jcur, realtype gamma);
int PrecSolveOf(ImplicitStages *s, N_Vector r, N_Vector z);

using StagesOf = ImplicitStages *(*)(void *user_data);

template <StagesOf Get>
int JacTimesSetupCb(realtype t, N_Vector y, N_Vector, void *ud) {
  return JacTimesSetupOf(Get(ud), t, y);
}
template <StagesOf Get>
int JacTimesCb(N_Vector v, N_Vector Jv, realtype t, N_Vector y, N_Vector, void *ud, N_Vector) {
  return JacTimesOf(Get(ud), v, Jv, t, y);
}
template <StagesOf Get>
int PrecSetupCb(realtype t, N_Vector y, N_Vector, booleantype, booleantype *jcur, realtype gamma,
                void *ud) {
  return PrecSetupOf(Get(ud), t, y, jcur, gamma);
}
template <StagesOf Get>
int PrecSolveCb(realtype, N_Vector, N_Vector, N_Vector r, N_Vector z, realtype, realtype, int,
                void *ud) {
  return PrecSolveOf(Get(ud), r, z);
}

// The module calls the settings need (ARKStep's and MRIStep's have the same signatures;
// MRIStep 6.4.1 has no SetMaxConvFails).
struct ImplicitModuleCalls {
  const char *module;
  int (*SetLinearSolver)(void *, SUNLinearSolver, SUNMatrix);
  int (*SetJacTimes)(void *, ARKLsJacTimesSetupFn, ARKLsJacTimesVecFn);
  int (*SetPreconditioner)(void *, ARKLsPrecSetupFn, ARKLsPrecSolveFn);
  int (*SetLinear)(void *, int);
  int (*SetNonlinear)(void *);
  int (*SetMaxNonlinIters)(void *, int);
  int (*SetMaxConvFails)(void *, int);  // may be null
  int (*SetNonlinConvCoef)(void *, realtype);
  int (*SetEpsLin)(void *, realtype);
  int (*SetPredictorMethod)(void *, int);
};

// Attaches SPGMR, the Jacobian-vector product, the preconditioner and the Newton settings to the
// module mem (after its creation and every ReInit).
PetscErrorCode ApplyImplicitStages(ImplicitStages *s, void *mem, const ImplicitModuleCalls &calls,
                                   ARKLsJacTimesSetupFn jts, ARKLsJacTimesVecFn jtv,
                                   ARKLsPrecSetupFn ps, ARKLsPrecSolveFn psol);
template <StagesOf Get>
PetscErrorCode ApplyImplicitStages(ImplicitStages *s, void *mem, const ImplicitModuleCalls &calls) {
  return ApplyImplicitStages(s, mem, calls, JacTimesSetupCb<Get>, JacTimesCb<Get>,
                             PrecSetupCb<Get>, PrecSolveCb<Get>);
}

}  // namespace sphark::internal
