// sphark/integrators.hpp — the time-integrator layer: SUNDIALS integrators as PETSc TS types,
// a step limit (CFL condition) honoured by every TS type, and uniform integrator counters.
//
//   TS type "arkode"  ARKODE ERKStep (Reynolds et al., ARKODE; Hindmarsh et al. 2005,
//                     ACM TOMS 31, 363), explicit Runge-Kutta with embedded error estimate;
//                     default table Bogacki & Shampine (1989) 3(2), ARKODE_BOGACKI_SHAMPINE_4_2_3;
//                     with -arkode_imex ARKStep's additive (IMEX) Runge-Kutta pairs on the RHS
//                     function (explicit) and the IFunction (implicit), Newton-Krylov stages.
//   TS type "cvode"   CVODE variable-order Adams-Moulton (orders 1-12, Cohen & Hindmarsh 1996)
//                     with the fixed-point (optionally Anderson-accelerated) nonlinear solver.
//
// Both take one internal SUNDIALS step per TS step, so TSSolve's monitors, TSPreStep/PostStep,
// events, max time/steps and the final-time options work as for native types (default exact
// final time MATCHSTEP). Tolerances come from -ts_rtol/-ts_atol or TSSetTolerances (scalar or
// vector). SUNDIALS restarts (losing its step history; CVODE drops to order 1) at every TSSolve,
// after events, and whenever the TS solution is changed between steps, so keep the state
// unchanged between steps where possible (e.g. wrap periodic positions inside the RHS). See
// src/integrators/*.cpp for the options (-help: "ARKODE options" / "CVODE options").
#pragma once

#include <petscts.h>

#include <vector>

// The names of the two TS types, for TSSetType(ts, TSARKODE) and -ts_type arkode|cvode (PETSc's
// own TSSUNDIALS, "sundials", is absent from Debian's PETSc and is not these).
#define TSARKODE "arkode"
#define TSCVODE "cvode"

namespace sphark {

// Registers the TS types "arkode" and "cvode" with TSRegister, for any PETSc program (no SPH
// needed): call once after PetscInitialize, before TSSetType/TSSetFromOptions names them.
// Repeated calls are harmless. Documented in docs/ts-types.md.
PetscErrorCode RegisterTSTypes();

// A step limit, e.g. the CFL condition dt <= C h / v_sig, evaluated at state Y, time t.
// Return dt_max > 0 (or PETSC_INFINITY for none). Y may be an integrator-internal vector with
// the layout of the TS solution, not the TS solution itself.
typedef PetscErrorCode (*StepLimitFn)(TS ts, PetscReal t, Vec Y, PetscReal *dt_max, void *ctx);

// Makes every TS type honour the limit dt <= dt_max(t, Y):
//   arkode   ERKStepSetStabilityFn (evaluated by ARKODE at the end of each step for the next one,
//            scaled by -arkode_cfl_fraction, default 1), the first step after each (re)start is
//            clipped too; with -arkode_fixed_dt the step is min(fixed dt, limit at step start).
//   cvode    CVodeSetMaxStep(limit at the step start) before each step; a step CVODE already
//            planned longer than that is shortened through the stop time.
//   native   a TSPreStep hook: with an adaptive TSAdapt (basic, dsp, ...) it sets
//            TSAdaptSetStepLimits(adapt, unchanged hmin, min(user's -ts_adapt_dt_max, dt_max))
//            and clips the coming step; with TSADAPTNONE (fixed-step methods, e.g. the
//            basicsymplectic leapfrog) every step is dt_max (fixed CFL, as SWIFT/GADGET do), or
//            min(-ts_dt, dt_max) when -ts_dt is given in the options database; with MATCHSTEP the
//            last step is shortened to end exactly at the final time.
// May be called before or after TSSetFromOptions/TSSetType: the TS type is looked up at every
// step. A TSPreStep set before this call is chained (called first); a TSSetPreStep after this
// call replaces the hook and so disables the limit for native types (not for arkode/cvode).
// Calling it again replaces fn/ctx. fn = NULL removes the limit.
PetscErrorCode SetStepLimit(TS ts, StepLimitFn fn, void *ctx);

// Integrator counters after TSSolve, uniform across types: steps taken (TSGetStepNumber),
// rejected steps (error-test failures for arkode, error-test plus nonlinear-convergence failures
// for cvode, TSGetStepRejections for native), and for SUNDIALS types their own RHS evaluation
// count (-1 for native types: the caller counts its own F calls). SUNDIALS counters accumulate
// over restarts (events, a continued TSSolve) until TSReset.
// For an IMEX split (arkode -arkode_imex, PETSc arkimex) also the implicit-part evaluations
// (arkode), the nonlinear (Newton) iterations, nonlinear convergence failures and linear
// (Krylov) iterations; -1 where a type does not have them.
struct IntegratorStats {
  PetscInt steps = 0, rejected = 0, rhs_evals = -1;
  PetscInt implicit_evals = -1, nonlinear_iters = -1, nonlinear_fails = -1, linear_iters = -1;
};
PetscErrorCode GetIntegratorStats(TS ts, IntegratorStats *stats);

// Whether ts integrates an IMEX split y' = f_E + f_I, the RHS function explicit and the
// IFunction F = y' - f_I implicit: PETSc's arkimex, or arkode with -arkode_imex (known after
// TSSetFromOptions).
PetscErrorCode UsesImplicitSplit(TS ts, PetscBool *imex);

// Makes arkode integrate the IMEX split (as -arkode_imex; the option, read by TSSetFromOptions,
// overrides it). A no-op for other types.
PetscErrorCode SetIMEX(TS ts, PetscBool imex);

// Declares the implicit part f_I linear in y (arkode -arkode_imex: ARKStepSetLinear, one Newton
// iteration per stage; -arkode_implicit_linear overrides it when called before
// TSSetFromOptions). A no-op for other types.
PetscErrorCode SetImplicitLinear(TS ts, PetscBool linear);

// Errors, saying why and what to use instead, for the TS types that cannot integrate sphark's
// first-order system y' = F(t, y) without a Jacobian matrix (alpha2, discgrad, mimex, mprk, irk,
// rosw, eimex); glee runs at fixed CFL-limited steps (adaptor none). Call after TSSetFromOptions.
PetscErrorCode CheckTSTypeSupported(TS ts);

// For the TS types that solve implicit stages with SNES (beuler, cn, theta, alpha, bdf, glle,
// pseudo): a Jacobian-free Newton-Krylov solve (-snes_mf) unless the user chose the SNES's
// Jacobian or type; arkimex keeps the IMEX split's own Jacobian. Call after TSSetFromOptions.
PetscErrorCode DefaultMatrixFreeNewton(TS ts);

// Whether ts solves its stages for the whole of F with SNES (the types DefaultMatrixFreeNewton
// acts on: implicit, not arkimex). Known after TSSetFromOptions.
PetscErrorCode UsesNewton(TS ts, PetscBool *uses);

// Errors on viewer options that would silently write nothing for a state without a mesh
// (-ts_monitor_solution_vtk), pointing to the XDMF files instead.
PetscErrorCode CheckUnsupportedViewers();

// What an integrator keeps between steps beyond the state, the time and the next step size
// (TSGetTimeStep), as numbers a checkpoint stores, so that a run resumed from it takes the
// steps the uninterrupted run would have taken:
//   arkode   the error controller's history (PID, PI, I: the last two error estimates and
//            steps; sphark keeps it across ARKODE restarts); none with -arkode_fixed_dt or a
//            Gustafsson controller (then a resume restarts that history).
//   cvode    none: CVODE's Nordsieck history cannot be set, so a resumed run restarts CVODE at
//            order 1 (it then differs from the uninterrupted run by about the tolerance).
//   native   none (PETSc's TS types keep no history between TSSolve calls beyond the step).
// SetIntegratorHistory errors if the numbers do not fit the type; an empty vector is a no-op.
PetscErrorCode GetIntegratorHistory(TS ts, std::vector<double> *history);
PetscErrorCode SetIntegratorHistory(TS ts, const std::vector<double> &history);

}  // namespace sphark
