// integrators/ts_arkode.hpp — internals of the TS type "arkode" (ts_arkode.cpp: set-up, options,
// stepping; ts_arkode_imex.cpp: the implicit stages of the IMEX mode): the ERKStep/ARKStep call
// table, the counters and the type's data.
#pragma once

#include <arkode/arkode_erkstep.h>  // first: arkode_butcher_erk.h needs its <stdio.h>
#include <arkode/arkode_arkstep.h>
#include <petscpc.h>

#include "integrators/implicit_stages.hpp"
#include "integrators/sundials_common.hpp"

namespace sphark::internal {

// ARKODE's CFL fraction, kept at its default: hstab is scaled so that the cap is the user's.
inline constexpr realtype kArkodeCfl = 0.5;

// The ERKStep and ARKStep calls with the same signature, as one table, so that the stepping
// logic is written once for both modules.
struct StepperCalls {
  int (*SetOrder)(void *, int);
  int (*SetAdaptivityMethod)(void *, int, int, int, realtype *);
  int (*SetFixedStep)(void *, realtype);
  int (*SetFixedStepBounds)(void *, realtype, realtype);
  int (*SetMaxNumSteps)(void *, long int);
  int (*WFtolerances)(void *, ARKEwtFn);
  int (*SVtolerances)(void *, realtype, N_Vector);
  int (*SStolerances)(void *, realtype, realtype);
  int (*SetCFLFraction)(void *, realtype);
  int (*SetStabilityFn)(void *, ARKExpStabFn, void *);
  int (*SetInitStep)(void *, realtype);
  int (*SetStopTime)(void *, realtype);
  int (*Evolve)(void *, realtype, N_Vector, realtype *, int);
  int (*GetCurrentStep)(void *, realtype *);
  int (*GetCurrentTime)(void *, realtype *);
  int (*GetDky)(void *, realtype, int, N_Vector);
  int (*GetNumSteps)(void *, long int *);
  int (*GetNumErrTestFails)(void *, long int *);
  char *(*GetReturnFlagName)(long int);
  int (*SetUserData)(void *, void *);
  int (*SetErrHandlerFn)(void *, ARKErrHandlerFn, void *);
  int (*SetAdaptivityFn)(void *, ARKAdaptFn, void *);
  int (*SetMaxGrowth)(void *, realtype);
  int (*SetMaxFirstGrowth)(void *, realtype);
  void (*Free)(void **);
};
inline constexpr StepperCalls kErkCalls = {
    ERKStepSetOrder,        ERKStepSetAdaptivityMethod, ERKStepSetFixedStep,
    ERKStepSetFixedStepBounds, ERKStepSetMaxNumSteps,  ERKStepWFtolerances,
    ERKStepSVtolerances,    ERKStepSStolerances,        ERKStepSetCFLFraction,
    ERKStepSetStabilityFn,  ERKStepSetInitStep,         ERKStepSetStopTime,
    ERKStepEvolve,          ERKStepGetCurrentStep,      ERKStepGetCurrentTime,
    ERKStepGetDky,          ERKStepGetNumSteps,         ERKStepGetNumErrTestFails,
    ERKStepGetReturnFlagName, ERKStepSetUserData,       ERKStepSetErrHandlerFn,
    ERKStepSetAdaptivityFn, ERKStepSetMaxGrowth,        ERKStepSetMaxFirstGrowth,
    ERKStepFree};
inline constexpr StepperCalls kArkCalls = {
    ARKStepSetOrder,        ARKStepSetAdaptivityMethod, ARKStepSetFixedStep,
    ARKStepSetFixedStepBounds, ARKStepSetMaxNumSteps,  ARKStepWFtolerances,
    ARKStepSVtolerances,    ARKStepSStolerances,        ARKStepSetCFLFraction,
    ARKStepSetStabilityFn,  ARKStepSetInitStep,         ARKStepSetStopTime,
    ARKStepEvolve,          ARKStepGetCurrentStep,      ARKStepGetCurrentTime,
    ARKStepGetDky,          ARKStepGetNumSteps,         ARKStepGetNumErrTestFails,
    ARKStepGetReturnFlagName, ARKStepSetUserData,       ARKStepSetErrHandlerFn,
    ARKStepSetAdaptivityFn, ARKStepSetMaxGrowth,        ARKStepSetMaxFirstGrowth,
    ARKStepFree};

// ARKODE's counters (accumulated over restarts in TSARKode::acc).
struct Counters {
  long steps = 0, fe = 0, fi = 0, netf = 0, nni = 0, ncfn = 0, nli = 0, njv = 0;
  void Add(const Counters &c) {
    steps += c.steps, fe += c.fe, fi += c.fi, netf += c.netf;
    nni += c.nni, ncfn += c.ncfn, nli += c.nli, njv += c.njv;
  }
};

// The error controller's history as sphark keeps it (PID, PI and I controllers; ARKODE 6.4.1,
// arkode_adapt.c): the biased error estimates and steps of the last two accepted steps. ARKODE
// forgets its own at every (re)initialisation; this copy survives restarts (a new TSSolve per
// snapshot segment) and checkpoints, so a run resumed from a checkpoint takes the same steps.
struct ControllerHistory {
  double ehist[2] = {1, 1};  // e_{n-1}, e_{n-2} (ARKODE's initial values)
  double hhist[2] = {0, 0};  // h_{n-1}, h_{n-2}
  double accepted = 0;       // accepted adaptive steps so far (0: ARKODE's first-step growth)
  double cand_e = 1, cand_h = 0;  // the last attempt's (e, h): the accepted one after a step
};

struct TSARKode : SundialsBase {
  void *mem = nullptr;
  const StepperCalls *calls = &kErkCalls;
  N_Vector y = nullptr;  // wraps ts->vec_sol
  N_Vector w = nullptr;  // wraps the interpolation work vector
  PetscBool started = PETSC_FALSE;
  Counters acc;          // counters of earlier (re)initialisations
  // Options.
  char table[64] = "";  // empty: order or default table
  PetscInt order = 0;   // -arkode_order; 0: not set
  PetscInt adapt = -1;  // -arkode_adapt; -1: ARKODE's default (PID)
  PetscReal fixed_dt = 0;
  PetscInt max_steps = -1;
  PetscReal cfl_fraction = 1;
  PetscReal step_bounds[2] = {1, 1};  // keep h when new/old is in here (ARKODE: 1, 1.5)
  PetscBool erk_via_arkstep = PETSC_FALSE;  // explicit table stepped by ARKStep (see above)
  // sphark's controller (PID/PI/I with ControllerHistory); off for the Gustafsson controllers,
  // which keep ARKODE's own history (and lose it at a restart).
  PetscBool own_controller = PETSC_FALSE;
  int controller = 0;              // ARK_ADAPT_PID, _PI or _I
  double gains[3] = {0, 0, 0};     // k1, k2, k3
  double growth = 0;               // the module's maximum step growth (ERKStep 25, ARKStep 20)
  ControllerHistory history;
  // IMEX.
  PetscBool imex = PETSC_FALSE;
  char ark_table[32] = "";              // empty: order or default pair
  ImplicitStages stages;                // the implicit stages' Newton-Krylov solve and options
};

inline TSARKode *Data(TS ts) {
  return static_cast<TSARKode *>(Base(ts));
}

// The IMEX mode's implicit part (ts_arkode_imex.cpp).
// f_I(t, y) = -F(t, y, 0) of the TS's IFunction F(t, y, y') = y' - f_I(t, y) (an ARKRhsFn).
int ComputeImplicitRHS(realtype t, N_Vector y, N_Vector fi, void *user_data);
// Attaches SPGMR, the Jacobian-vector product, the preconditioner and the Newton settings to
// ARKStep: after ARKStepCreate and every ReInit.
PetscErrorCode ApplyImplicitSettings(TS ts);
// The PC of the implicit stages, created on first use with the options prefix -arkode_.
PetscErrorCode GetPC(TS ts, PC *pc);

}  // namespace sphark::internal
