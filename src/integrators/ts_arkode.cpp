// integrators/ts_arkode.cpp — PETSc TS type "arkode": ARKODE (Reynolds et al., ARKODE, SUNDIALS
// 6; Hindmarsh et al. 2005, ACM TOMS 31, 363), one internal ARKODE step per TS step, so TSSolve
// keeps monitors, pre/post-step, events, max time and steps, final-time handling and
// interpolation (GetDky).
//
// Explicit (default): the ERKStep module on y' = G(t, y) of TSSetRHSFunction. Default table
// Bogacki & Shampine (1989, Appl. Math. Lett. 2, 321), 3rd order with an embedded 2nd-order
// error estimate, FSAL, ARKODE_BOGACKI_SHAMPINE_4_2_3.
// IMEX (-arkode_imex): the ARKStep module on y' = f_E(t, y) + f_I(t, y), f_E the RHS function and
// f_I = -F(t, y, 0) from TSSetIFunction's F(t, y, y') = y' - f_I(t, y); additive Runge-Kutta
// pairs of Kennedy & Carpenter (2003, Appl. Numer. Math. 44, 139; 2019, Appl. Numer. Math. 136,
// 183), default ARK3(2)4L[2]SA. Implicit stages: SUNDIALS' Newton iteration with SPGMR (Saad &
// Schultz 1986), Jacobian-vector products J_I v = s v - A v from the TS's IJacobian A = s I - J_I
// at the Newton iterate (ARKODE's difference quotient if none is set), left-preconditioned by a PETSc PC (options
// prefix -arkode_, default Jacobi) on the IJacobian's preconditioning matrix at s = 1/gamma.
//
// Step control by ARKODE's error controllers (PID by default; PI, I, and Gustafsson's
// explicit/implicit controllers, Gustafsson 1991, 1994) on the WRMS norm of the embedded error
// with weights 1 / (rtol |y_i| + atol_i).
//
// Options (in -help under "ARKODE options"):
//   -arkode_erk_table NAME   any ARKODE ERK Butcher table, e.g. ARKODE_DORMAND_PRINCE_7_4_5
//   -arkode_order N          ARKODE's default table of order N (ERK 2, 3, 4, 5, 6, 8; ARK 3, 4, 5)
//   -arkode_imex             ARKStep IMEX on the RHS function (explicit) + IFunction (implicit)
//   -arkode_ark_table NAME   ARK pair: ARK324L2SA, ARK436L2SA, ARK437L2SA, ARK548L2SA, ARK548L2SAb
//   -arkode_implicit_linear  f_I is linear in y (one Newton iteration per stage); see
//                            SetImplicitLinear
//   -arkode_dq_jtimes        J_I v by ARKODE's difference quotient, not the IJacobian
//   -arkode_max_nonlin_iters, -arkode_max_conv_fails, -arkode_nonlin_conv_coef,
//   -arkode_krylov_maxl, -arkode_eps_lin, -arkode_predictor   ARKStep's Newton-Krylov settings
//   -arkode_pc_type TYPE     PETSc PC of the implicit stages (jacobi, pbjacobi, none, ...)
//   -arkode_adapt NAME       error controller: pid, pi, i, explicit_gustafsson,
//                            implicit_gustafsson, imex_gustafsson
//   -arkode_fixed_dt DT      fixed step DT (no error control); 0: adaptive
//   -arkode_max_steps N      error after N ARKODE steps in total (-1: no limit)
//   -arkode_cfl_fraction F   the SetStepLimit bound used is F dt_max (default 1)
//   -arkode_fixed_step_bounds LB,UB  ARKODE keeps the step while the proposed change ratio is in
//                            [LB, UB]; default 1,1 (every change is taken: an explicit method
//                            has no Jacobian to keep, and the step follows a CFL bound closely;
//                            ARKODE's own default is 1,1.5)
// Tolerances: -ts_rtol/-ts_atol, or TSSetTolerances (vector atol -> SVtolerances, vector
// rtol -> WFtolerances). Default exact final time: MATCHSTEP (SetStopTime).
//
// SUNDIALS 6.4.1's ERKStep reuses the last stage's RHS as the next step's first whenever c_s = 1,
// also for tables whose last row of A is not b (SUNDIALS issue #311): Heun-Euler, Verner 6(5)
// and the ERK halves of the ARK pairs then lose an evaluation per step and their order (Verner
// and ARK548L2SA_ERK measured 3rd order). This type steps such tables with ARKStep in explicit
// mode, which evaluates every stage: measured orders 2.00, 5.97 and 5.09.
#include "integrators/ts_arkode.hpp"  // first: arkode_butcher_erk.h needs its <stdio.h>

#include <arkode/arkode_butcher_erk.h>
#include <nvector/nvector_petsc.h>

#include <strings.h>

#include <algorithm>
#include <cmath>

#include <new>
#include <vector>

#include "integrators/nvector_threads.hpp"

namespace sphark::internal {
namespace {

// All ERK tables of ARKODE 6.4 (ARKODE_ERKTableID order), and the default.
constexpr const char *const kTableNames[] = {
    "ARKODE_HEUN_EULER_2_1_2",     "ARKODE_BOGACKI_SHAMPINE_4_2_3", "ARKODE_ARK324L2SA_ERK_4_2_3",
    "ARKODE_ZONNEVELD_5_3_4",      "ARKODE_ARK436L2SA_ERK_6_3_4",   "ARKODE_SAYFY_ABURUB_6_3_4",
    "ARKODE_CASH_KARP_6_4_5",      "ARKODE_FEHLBERG_6_4_5",         "ARKODE_DORMAND_PRINCE_7_4_5",
    "ARKODE_ARK548L2SA_ERK_8_4_5", "ARKODE_VERNER_8_5_6",           "ARKODE_FEHLBERG_13_7_8",
    "ARKODE_KNOTH_WOLKE_3_3",      "ARKODE_ARK437L2SA_ERK_7_3_4",   "ARKODE_ARK548L2SAb_ERK_8_4_5"};
constexpr int kNumTables = sizeof(kTableNames) / sizeof(kTableNames[0]);
static_assert(kNumTables == ARKODE_MAX_ERK_NUM - ARKODE_MIN_ERK_NUM + 1, "ERK table list");
constexpr const char kDefaultTable[] = "ARKODE_BOGACKI_SHAMPINE_4_2_3";

// The additive (IMEX) pairs of ARKODE 6.4: a DIRK table and an ERK table sharing abscissae.
struct ArkPair {
  const char *name, *dirk, *erk;
};
constexpr ArkPair kArkPairs[] = {
    {"ARK324L2SA", "ARKODE_ARK324L2SA_DIRK_4_2_3", "ARKODE_ARK324L2SA_ERK_4_2_3"},
    {"ARK436L2SA", "ARKODE_ARK436L2SA_DIRK_6_3_4", "ARKODE_ARK436L2SA_ERK_6_3_4"},
    {"ARK437L2SA", "ARKODE_ARK437L2SA_DIRK_7_3_4", "ARKODE_ARK437L2SA_ERK_7_3_4"},
    {"ARK548L2SA", "ARKODE_ARK548L2SA_DIRK_8_4_5", "ARKODE_ARK548L2SA_ERK_8_4_5"},
    {"ARK548L2SAb", "ARKODE_ARK548L2SAb_DIRK_8_4_5", "ARKODE_ARK548L2SAb_ERK_8_4_5"}};
constexpr int kNumArkPairs = sizeof(kArkPairs) / sizeof(kArkPairs[0]);
constexpr const char kDefaultArkPair[] = "ARK324L2SA";

// Error controllers, indexed by ARK_ADAPT_PID (0) .. ARK_ADAPT_IMEX_GUS (5).
constexpr const char *const kAdaptNames[] = {
    "pid", "pi", "i", "explicit_gustafsson", "implicit_gustafsson", "imex_gustafsson"};
constexpr PetscInt kNumAdapt = 6;


// The index of an ERK table name (case-insensitive), or -1.
int TableIndex(const char *name) {
  for (int i = 0; i < kNumTables; ++i) {
    PetscBool same = PETSC_FALSE;
    if (!PetscStrcasecmp(name, kTableNames[i], &same) && same) return i;
  }
  return -1;
}

// The index of an ARK pair, by its name with or without "ARKODE_" (case-insensitive), or -1.
int ArkPairIndex(const char *name) {
  const bool prefixed = strncasecmp(name, "ARKODE_", 7) == 0;
  const char *bare = prefixed ? name + 7 : name;
  for (int i = 0; i < kNumArkPairs; ++i) {
    PetscBool same = PETSC_FALSE;
    if (!PetscStrcasecmp(bare, kArkPairs[i].name, &same) && same) return i;
  }
  return -1;
}

// Whether two Butcher tables have the same coefficients.
bool SameTable(ARKodeButcherTable a, ARKodeButcherTable b) {
  if (a->q != b->q || a->p != b->p || a->stages != b->stages) return false;
  if ((a->d == nullptr) != (b->d == nullptr)) return false;
  for (int i = 0; i < a->stages; ++i) {
    if (a->b[i] != b->b[i] || a->c[i] != b->c[i] || (a->d && a->d[i] != b->d[i])) return false;
    for (int j = 0; j < a->stages; ++j)
      if (a->A[i][j] != b->A[i][j]) return false;
  }
  return true;
}

// The ARKODE name of the table in use (for -arkode_order), or nullptr.
const char *NameOfTable(ARKodeButcherTable table) {
  if (!table) return nullptr;
  for (int i = 0; i < kNumTables; ++i) {
    ARKodeButcherTable t = ARKodeButcherTable_LoadERK(static_cast<ARKODE_ERKTableID>(i));
    const bool same = t && SameTable(t, table);
    ARKodeButcherTable_Free(t);
    if (same) return kTableNames[i];
  }
  return nullptr;
}

// The ERK table in use: -arkode_erk_table, ARKODE's default of order -arkode_order (the
// ERKSTEP/ARKSTEP_DEFAULT_ERK_q of arkode_arkstep.h), or the default.
const char *ChosenTable(const TSARKode *ark) {
  if (ark->table[0]) return ark->table;
  switch (ark->order) {
    case 2: return "ARKODE_HEUN_EULER_2_1_2";
    case 3: return "ARKODE_BOGACKI_SHAMPINE_4_2_3";
    case 4: return "ARKODE_ZONNEVELD_5_3_4";
    case 5: return "ARKODE_CASH_KARP_6_4_5";
    case 6: return "ARKODE_VERNER_8_5_6";
    case 8: return "ARKODE_FEHLBERG_13_7_8";
    default: return kDefaultTable;
  }
}

// Whether SUNDIALS 6.4.1's ERKStep would integrate the table wrongly: at the end of a step it
// reuses the last stage's RHS as the next step's first when c_s = 1, without checking that the
// last row of A equals b (SUNDIALS issue #311, fixed in 6.6.0). For such tables (Heun-Euler,
// Verner 6(5), the ERK halves of the ARK pairs) the stale stage costs one evaluation less and
// an order of accuracy or more; this type then steps them with ARKStep in explicit mode.
bool ErkStepReusesStaleStage(const char *table) {
  ARKodeButcherTable B = ARKodeButcherTable_LoadERKByName(table);
  if (!B) return false;
  const int s = B->stages;
  bool stale = std::fabs(B->c[s - 1] - 1) < 1e-10;
  if (stale) {
    bool fsal = true;
    for (int i = 0; i < s; ++i) fsal = fsal && std::fabs(B->b[i] - B->A[s - 1][i]) < 1e-10;
    stale = !fsal;
  }
  ARKodeButcherTable_Free(B);
  return stale;
}

// The ARK pair in use, or nullptr when -arkode_order picks ARKODE's default of that order.
const ArkPair *ChosenArkPair(const TSARKode *ark) {
  if (ark->ark_table[0]) return &kArkPairs[ArkPairIndex(ark->ark_table)];
  return ark->order ? nullptr : &kArkPairs[ArkPairIndex(kDefaultArkPair)];
}

// dt_max of SetStepLimit as ARKODE's explicit stability bound (ARKExpStabFn): ARKODE uses
// h <= kArkodeCfl * hstab, so hstab = F dt_max / kArkodeCfl; 0 means no bound.
int StabilityFn(N_Vector y, realtype t, realtype *hstab, void *user_data) {
  TS ts = static_cast<TS>(user_data);
  TSARKode *ark = Data(ts);
  PetscReal dt_max = PETSC_INFINITY;
  const PetscErrorCode ierr = EvaluateStepLimit(ts, t, N_VGetVector_Petsc(y), &dt_max);
  if (ierr) {
    ark->callback_error = ierr;
    return -1;
  }
  *hstab = (dt_max >= PETSC_INFINITY) ? 0 : dt_max * ark->cfl_fraction / kArkodeCfl;
  return 0;
}

// sphark's error controller (ARKAdaptFn): ARKODE's PID, PI and I formulas (arkode_adapt.c of
// SUNDIALS 6.4.1; Soederlind 1998, 2003), h = h_n e_n^(-k1/p) e_{n-1}^(k2/p) e_{n-2}^(-k3/p) with
// p the embedding order and e the biased error estimates, on the history kept in
// TSARKode::history rather than ARKODE's, which a restart would reset. ARKODE applies the
// safety factor, the growth bounds and the stability limit to the result as for its own.
int Controller(N_Vector, realtype, realtype h1, realtype, realtype, realtype e1, realtype,
               realtype, int, int p, realtype *hnew, void *user_data) {
  TSARKode *ark = Data(static_cast<TS>(user_data));
  const ControllerHistory &H = ark->history;
  constexpr realtype kTiny = 1e-10;  // ARKODE's TINY
  const realtype k = p > 0 ? p : 1;
  const realtype ec = std::max(e1, kTiny), e2 = std::max(H.ehist[0], kTiny);
  const realtype e3 = std::max(H.ehist[1], kTiny);
  switch (ark->controller) {
    case ARK_ADAPT_PID:
      *hnew = h1 * std::pow(ec, -ark->gains[0] / k) * std::pow(e2, ark->gains[1] / k) *
              std::pow(e3, -ark->gains[2] / k);
      break;
    case ARK_ADAPT_PI:
      *hnew = h1 * std::pow(ec, -ark->gains[0] / k) * std::pow(e2, ark->gains[1] / k);
      break;
    default:
      *hnew = h1 * std::pow(ec, -ark->gains[0] / k);
      break;
  }
  ark->history.cand_e = e1;  // the last attempt of a step is the one accepted
  ark->history.cand_h = h1;
  return 0;
}

// The controller and its gains for -arkode_adapt (ARKODE's defaults of each method; -1: the
// module's default, ERKStep PI, ARKStep PID); false for the Gustafsson controllers.
bool ChooseController(TSARKode *ark) {
  const bool erkstep = !ark->imex && !ark->erk_via_arkstep;
  ark->growth = erkstep ? 25 : 20;
  int method = ark->adapt >= 0 ? (int)ark->adapt : (erkstep ? ARK_ADAPT_PI : ARK_ADAPT_PID);
  ark->controller = method;
  switch (method) {
    case ARK_ADAPT_PID: ark->gains[0] = 0.58, ark->gains[1] = 0.21, ark->gains[2] = 0.1; return true;
    case ARK_ADAPT_PI: ark->gains[0] = 0.8, ark->gains[1] = 0.31, ark->gains[2] = 0; return true;
    case ARK_ADAPT_I: ark->gains[0] = 1, ark->gains[1] = ark->gains[2] = 0; return true;
    default: return false;
  }
}

// --- Stepping ---------------------------------------------------------------------------------

// ARKODE's current counters (since the last (re)initialisation).
PetscErrorCode GetCounters(TS ts, Counters *c) {
  TSARKode *ark = Data(ts);

  PetscFunctionBegin;
  *c = Counters{};
  if (!ark->mem || !ark->started) PetscFunctionReturn(0);
  SPHARK_SUNCHECK(ts, ark->calls->GetNumSteps(ark->mem, &c->steps));
  SPHARK_SUNCHECK(ts, ark->calls->GetNumErrTestFails(ark->mem, &c->netf));
  if (!ark->imex && !ark->erk_via_arkstep) {
    SPHARK_SUNCHECK(ts, ERKStepGetNumRhsEvals(ark->mem, &c->fe));
  } else if (!ark->imex) {
    SPHARK_SUNCHECK(ts, ARKStepGetNumRhsEvals(ark->mem, &c->fe, &c->fi));
  } else {
    SPHARK_SUNCHECK(ts, ARKStepGetNumRhsEvals(ark->mem, &c->fe, &c->fi));
    SPHARK_SUNCHECK(ts, ARKStepGetNumNonlinSolvIters(ark->mem, &c->nni));
    SPHARK_SUNCHECK(ts, ARKStepGetNumNonlinSolvConvFails(ark->mem, &c->ncfn));
    SPHARK_SUNCHECK(ts, ARKStepGetNumLinIters(ark->mem, &c->nli));
    SPHARK_SUNCHECK(ts, ARKStepGetNumJtimesEvals(ark->mem, &c->njv));
  }
  PetscFunctionReturn(0);
}

// Table, controller, step mode, tolerances and limit: after Create and every ReInit.
PetscErrorCode ApplySettings(TS ts) {
  TSARKode *ark = Data(ts);
  const StepperCalls &call = *ark->calls;
  StepLimitData *limit = nullptr;

  PetscFunctionBegin;
  if (ark->imex) {
    const ArkPair *pair = ChosenArkPair(ark);
    if (pair)
      SPHARK_SUNCHECK(ts, ARKStepSetTableName(ark->mem, pair->dirk, pair->erk));
    else
      SPHARK_SUNCHECK(ts, ARKStepSetOrder(ark->mem, (int)ark->order));
    PetscCall(ApplyImplicitSettings(ts));
  } else if (ark->erk_via_arkstep) {
    ARKodeButcherTable B = ARKodeButcherTable_LoadERKByName(ChosenTable(ark));
    PetscCheck(B, PetscObjectComm((PetscObject)ts), PETSC_ERR_LIB, "Cannot load %s",
               ChosenTable(ark));
    const int flag = ARKStepSetTables(ark->mem, B->q, B->p, nullptr, B);  // copied by ARKStep
    ARKodeButcherTable_Free(B);
    SPHARK_SUNCHECK(ts, flag);
  } else {
    SPHARK_SUNCHECK(ts, ERKStepSetTableName(ark->mem, ChosenTable(ark)));
  }
  if (ark->adapt >= 0)
    SPHARK_SUNCHECK(ts, call.SetAdaptivityMethod(ark->mem, (int)ark->adapt, 1, 0, nullptr));
  ark->own_controller = (ark->fixed_dt <= 0 && ChooseController(ark)) ? PETSC_TRUE : PETSC_FALSE;
  if (ark->own_controller) {
    SPHARK_SUNCHECK(ts, call.SetAdaptivityFn(ark->mem, Controller, ts));
    SPHARK_SUNCHECK(ts, call.SetMaxGrowth(ark->mem, ark->growth));
    // ARKODE allows a large growth on the first step after each (re)initialisation; past the
    // first step of the run the limit is the usual one, as if ARKODE had not restarted.
    SPHARK_SUNCHECK(ts, call.SetMaxFirstGrowth(ark->mem, ark->history.accepted > 0 ? ark->growth : 1e4));
  }
  SPHARK_SUNCHECK(ts, call.SetFixedStep(ark->mem, ark->fixed_dt));
  SPHARK_SUNCHECK(ts, call.SetFixedStepBounds(ark->mem, ark->step_bounds[0], ark->step_bounds[1]));
  if (ark->max_steps > 0) SPHARK_SUNCHECK(ts, call.SetMaxNumSteps(ark->mem, ark->max_steps));
  // Tolerances of the TS.
  if (ts->vrtol) {
    PetscCall(SetUpErrorWeights(ts, ark));
    SPHARK_SUNCHECK(ts, call.WFtolerances(ark->mem, ErrorWeights));
  } else if (ts->vatol) {
    N_Vector vatol = N_VMake_Petsc(ts->vatol, ark->sunctx);  // copied by ARKODE
    const int flag = call.SVtolerances(ark->mem, ts->rtol, vatol);
    N_VDestroy(vatol);
    SPHARK_SUNCHECK(ts, flag);
  } else {
    SPHARK_SUNCHECK(ts, call.SStolerances(ark->mem, ts->rtol, ts->atol));
  }
  // Step limit.
  PetscCall(GetStepLimit(ts, &limit));
  SPHARK_SUNCHECK(ts, call.SetCFLFraction(ark->mem, kArkodeCfl));
  if (limit)
    SPHARK_SUNCHECK(ts, call.SetStabilityFn(ark->mem, StabilityFn, ts));
  else
    SPHARK_SUNCHECK(ts, call.SetStabilityFn(ark->mem, nullptr, nullptr));
  PetscFunctionReturn(0);
}

// (Re)starts ARKODE at (ptime, vec_sol): first step, after TSRollBack/events, new TSSolve.
PetscErrorCode Restart(TS ts) {
  TSARKode *ark = Data(ts);
  PetscReal dt_max;

  PetscFunctionBegin;
  if (ark->started) {  // ReInit zeroes ARKODE's counters: keep the totals
    Counters now;
    PetscCall(GetCounters(ts, &now));
    ark->acc.Add(now);
  }
  if (ark->imex)
    SPHARK_SUNCHECK(ts, ARKStepReInit(ark->mem, ComputeRHS, ComputeImplicitRHS, ts->ptime, ark->y));
  else if (ark->erk_via_arkstep)
    SPHARK_SUNCHECK(ts, ARKStepReInit(ark->mem, ComputeRHS, nullptr, ts->ptime, ark->y));
  else
    SPHARK_SUNCHECK(ts, ERKStepReInit(ark->mem, ComputeRHS, ts->ptime, ark->y));
  PetscCall(ApplySettings(ts));
  // ARKODE does not apply the stability bound to the first step: clip it here.
  if (ark->fixed_dt <= 0) {
    PetscReal h0 = ts->time_step;
    PetscCall(EvaluateStepLimit(ts, ts->ptime, ts->vec_sol, &dt_max));
    if (dt_max < PETSC_INFINITY) h0 = PetscMin(h0, ark->cfl_fraction * dt_max);
    SPHARK_SUNCHECK(ts, ark->calls->SetInitStep(ark->mem, h0));
  }
  ark->started = PETSC_TRUE;
  PetscFunctionReturn(0);
}

PetscErrorCode TSStep_ARKode(TS ts) {
  TSARKode *ark = Data(ts);
  const StepperCalls &call = *ark->calls;
  realtype tret = ts->ptime, hnext = 0;
  PetscBool changed = PETSC_FALSE;
  PetscReal tstop;

  PetscFunctionBegin;
  N_VSetVector_Petsc(ark->y, ts->vec_sol);
  PetscCall(BeginStep(ts, ark, &changed));
  if (changed && ark->started && !ts->steprestart && !ts->steprollback)
    PetscCall(PetscInfo(ts, "The solution changed between steps: restarting ARKODE\n"));
  if (!ark->started || changed || ts->steprestart || ts->steprollback) PetscCall(Restart(ts));

  // Stop time: final/span time, the time TSEvent asks for after a rollback, and with a fixed
  // step the limit at the step start (ARKODE ignores the stability bound for fixed steps).
  tstop = ExactStopTime(ts);
  if (ts->steprollback) tstop = PetscMin(tstop, ts->ptime + ts->time_step);
  if (ark->fixed_dt > 0) {
    PetscReal dt_max;
    PetscCall(EvaluateStepLimit(ts, ts->ptime, ts->vec_sol, &dt_max));
    if (dt_max < PETSC_INFINITY) tstop = PetscMin(tstop, ts->ptime + ark->cfl_fraction * dt_max);
  }
  if (tstop < PETSC_INFINITY) SPHARK_SUNCHECK(ts, call.SetStopTime(ark->mem, tstop));

  // One internal step (tout only gives the direction in ARK_ONE_STEP mode).
  const PetscReal t_start = ts->ptime;
  long netf_before = 0, ncfn_before = 0;
  if (ts->adapt && ts->adapt->monitor) {
    SPHARK_SUNCHECK(ts, call.GetNumErrTestFails(ark->mem, &netf_before));
    if (ark->imex) SPHARK_SUNCHECK(ts, ARKStepGetNumNonlinSolvConvFails(ark->mem, &ncfn_before));
  }
  ark->callback_error = 0;
  ark->last_message[0] = '\0';
  const realtype tout = (tstop < PETSC_INFINITY) ? tstop : ts->max_time;
  const int flag = call.Evolve(ark->mem, tout, ark->y, &tret, ARK_ONE_STEP);
  if (flag < 0) {
    char name[64];
    realtype tcur = ts->ptime;
    (void)call.GetCurrentTime(ark->mem, &tcur);
    CopyFlagName(call.GetReturnFlagName(flag), name, sizeof(name));
    ts->reason = TS_DIVERGED_STEP_REJECTED;
    const char *hint = "";
    if (flag == ARK_CONV_FAILURE || flag == ARK_LSETUP_FAIL || flag == ARK_LSOLVE_FAIL)
      hint = " (the implicit stages' Newton-Krylov solve failed repeatedly: raise "
             "-arkode_max_nonlin_iters or -arkode_krylov_maxl, tighten -ts_rtol, or treat the "
             "stiff terms explicitly)";
    SETERRQ(PetscObjectComm((PetscObject)ts), FailureCode(ark, flag),
            "ARKODE failed at t = %g: %s%s%s%s%s", (double)tcur, name,
            ark->last_message[0] ? ": " : "", ark->last_message,
            ark->callback_error ? " (a PETSc callback failed, see above)" : "", hint);
  }
  SPHARK_SUNCHECK(ts, call.GetCurrentStep(ark->mem, &hnext));
  if (ts->adapt && ts->adapt->monitor) {
    long netf = 0, ncfn = 0;
    SPHARK_SUNCHECK(ts, call.GetNumErrTestFails(ark->mem, &netf));
    if (ark->imex) SPHARK_SUNCHECK(ts, ARKStepGetNumNonlinSolvConvFails(ark->mem, &ncfn));
    PetscCall(MonitorStep(ts, "arkode", t_start, tret - t_start, hnext,
                          netf - netf_before + ncfn - ncfn_before, 0));
  }
  if (ark->own_controller) {  // the accepted attempt enters the controller's history
    ControllerHistory &H = ark->history;
    H.ehist[1] = H.ehist[0], H.ehist[0] = H.cand_e;
    H.hhist[1] = H.hhist[0], H.hhist[0] = H.cand_h;
    H.accepted += 1;
  }
  ts->ptime = tret;
  ts->time_step = hnext;  // the next step, as TSRK reports it
  PetscCall(EndStep(ts, ark));
  if (ark->max_steps > 0) {
    long nst = 0;
    SPHARK_SUNCHECK(ts, call.GetNumSteps(ark->mem, &nst));
    PetscCheck(ark->acc.steps + nst <= ark->max_steps, PetscObjectComm((PetscObject)ts),
               PETSC_ERR_NOT_CONVERGED,
               "ARKODE took more than -arkode_max_steps %" PetscInt_FMT " steps, at t = %g",
               ark->max_steps, (double)tret);
  }
  PetscFunctionReturn(0);
}

PetscErrorCode TSInterpolate_ARKode(TS ts, PetscReal t, Vec X) {
  TSARKode *ark = Data(ts);

  PetscFunctionBegin;
  PetscCheck(ark->mem && ark->started, PetscObjectComm((PetscObject)ts), PETSC_ERR_ORDER,
             "No ARKODE step taken yet");
  PetscCheck(X, PetscObjectComm((PetscObject)ts), PETSC_ERR_ARG_NULL,
             "No vector to interpolate into (with -ts_exact_final_time interpolate, give TSSolve "
             "a Vec)");
  N_VSetVector_Petsc(ark->w, ark->work);  // not X: X may be ts->vec_sol, SUNDIALS' scratch
  SPHARK_SUNCHECK(ts, ark->calls->GetDky(ark->mem, t, 0, ark->w));
  PetscCall(VecCopy(ark->work, X));
  PetscFunctionReturn(0);
}

PetscErrorCode TSRollBack_ARKode(TS ts) {
  PetscFunctionBegin;
  PetscCall(VecCopy(Data(ts)->yprev, ts->vec_sol));  // TSRollBack resets the times
  PetscFunctionReturn(0);
}

// Checks the problem and the options against each other before ARKODE is created.
PetscErrorCode CheckSetUp(TS ts) {
  TSARKode *ark = Data(ts);
  MPI_Comm comm = PetscObjectComm((PetscObject)ts);
  TSIFunction ifunction = nullptr;

  PetscFunctionBegin;
  if (!ark->imex) {
    PetscCall(CheckExplicitProblem(ts, kTSARKode));
    const char *table = ChosenTable(ark);
    if (table && ark->fixed_dt <= 0) {  // adaptivity needs an embedded method
      ARKodeButcherTable B = ARKodeButcherTable_LoadERKByName(table);
      const bool embedded = B && B->d;
      ARKodeButcherTable_Free(B);
      PetscCheck(embedded, comm, PETSC_ERR_ARG_INCOMP,
                 "ARKODE ERK table %s has no embedded error estimate; give -arkode_fixed_dt",
                 table);
    }
    PetscFunctionReturn(0);
  }
  PetscCall(TSGetIFunction(ts, nullptr, &ifunction, nullptr));
  PetscCheck(ifunction, comm, PETSC_ERR_ARG_WRONGSTATE,
             "-arkode_imex needs an implicit part: set one with TSSetIFunction (F = y' - f_I); in "
             "sphark run, turn on an implicit term (-sph_conductivity, -sph_viscosity or "
             "-sph_cooling_rate) or drop -arkode_imex");
  PetscCheck(!ark->table[0], comm, PETSC_ERR_ARG_INCOMP,
             "-arkode_erk_table names an explicit table; with -arkode_imex give -arkode_ark_table");
  PetscCheck(!ark->order || (ark->order >= 3 && ark->order <= 5), comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-arkode_order %" PetscInt_FMT ": ARKODE's IMEX pairs have order 3, 4 or 5",
             ark->order);
  PetscFunctionReturn(0);
}

PetscErrorCode TSSetUp_ARKode(TS ts) {
  TSARKode *ark = Data(ts);

  PetscFunctionBegin;
  PetscCall(CheckSetUp(ts));
  PetscCall(SetUpSundialsBase(ts, ark));
  ark->y = N_VMake_Petsc(ts->vec_sol, ark->sunctx);
  ark->w = N_VMake_Petsc(ts->vec_sol, ark->sunctx);
  PetscCheck(ark->y && ark->w, PetscObjectComm((PetscObject)ts), PETSC_ERR_LIB,
             "N_VMake_Petsc failed");
  PetscCall(UseThreadedVectorOps(ark->y));  // threaded; clones inherit them
  PetscCall(UseThreadedVectorOps(ark->w));
  ark->erk_via_arkstep = (!ark->imex && ErkStepReusesStaleStage(ChosenTable(ark))) ? PETSC_TRUE : PETSC_FALSE;
  ark->calls = (ark->imex || ark->erk_via_arkstep) ? &kArkCalls : &kErkCalls;
  if (ark->erk_via_arkstep) {
    PetscCall(PetscInfo(ts, "%s: stepped by ARKStep (ERKStep 6.4.1 would reuse a stale stage)\n",
                        ChosenTable(ark)));
    ark->mem = ARKStepCreate(ComputeRHS, nullptr, ts->ptime, ark->y, ark->sunctx);
    PetscCheck(ark->mem, PetscObjectComm((PetscObject)ts), PETSC_ERR_LIB, "ARKStepCreate failed");
  } else if (ark->imex) {
    ark->mem = ARKStepCreate(ComputeRHS, ComputeImplicitRHS, ts->ptime, ark->y, ark->sunctx);
    PetscCheck(ark->mem, PetscObjectComm((PetscObject)ts), PETSC_ERR_LIB, "ARKStepCreate failed");
    PetscCall(ImplicitStagesSetUp(&ark->stages, ark->y, ark->sunctx));
  } else {
    ark->mem = ERKStepCreate(ComputeRHS, ts->ptime, ark->y, ark->sunctx);
    PetscCheck(ark->mem, PetscObjectComm((PetscObject)ts), PETSC_ERR_LIB, "ERKStepCreate failed");
  }
  SPHARK_SUNCHECK(ts, ark->calls->SetUserData(ark->mem, ts));
  SPHARK_SUNCHECK(ts, ark->calls->SetErrHandlerFn(ark->mem, SundialsErrHandler,
                                                  static_cast<SundialsBase *>(ark)));
  PetscCall(ApplySettings(ts));  // reports bad settings at set-up already
  ark->started = PETSC_FALSE;
  PetscFunctionReturn(0);
}

PetscErrorCode TSReset_ARKode(TS ts) {
  TSARKode *ark = Data(ts);

  PetscFunctionBegin;
  if (ark->mem) ark->calls->Free(&ark->mem);
  ark->mem = nullptr;
  PetscCall(ImplicitStagesReset(&ark->stages));
  if (ark->y) N_VDestroy(ark->y);  // the wrappers do not own their Vecs
  if (ark->w) N_VDestroy(ark->w);
  ark->y = ark->w = nullptr;
  PetscCall(DestroySundialsBase(ark));
  ark->acc = Counters{};
  ark->history = ControllerHistory{};
  ark->started = PETSC_FALSE;
  PetscFunctionReturn(0);
}

PetscErrorCode TSDestroy_ARKode(TS ts) {
  PetscFunctionBegin;
  PetscCall(TSReset_ARKode(ts));
  PetscCall(ImplicitStagesDestroy(&Data(ts)->stages));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kGetStatsName, nullptr));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kUsesImexName, nullptr));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kSetImplicitLinearName, nullptr));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kSetImexName, nullptr));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kGetHistoryName, nullptr));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kSetHistoryName, nullptr));
  delete Data(ts);
  ts->data = nullptr;
  PetscFunctionReturn(0);
}

PetscErrorCode TSSetFromOptions_ARKode(TS ts, PetscOptionItems *PetscOptionsObject) {
  TSARKode *ark = Data(ts);
  char table[64] = "";
  PetscBool flg = PETSC_FALSE;
  PetscInt adapt = ark->adapt < 0 ? 0 : ark->adapt;
  MPI_Comm comm = PetscObjectComm((PetscObject)ts);

  PetscFunctionBegin;
  PetscOptionsHeadBegin(PetscOptionsObject, "ARKODE options");
  PetscCall(PetscOptionsString("-arkode_erk_table", "ARKODE ERK Butcher table name",
                               "ERKStepSetTableName", ark->table[0] ? ark->table : kDefaultTable,
                               table, sizeof(table), &flg));
  if (flg) {
    const int i = TableIndex(table);
    PetscCheck(i >= 0, comm, PETSC_ERR_ARG_UNKNOWN_TYPE,
               "Unknown ARKODE ERK table %s; e.g. ARKODE_HEUN_EULER_2_1_2, "
               "ARKODE_BOGACKI_SHAMPINE_4_2_3, ARKODE_DORMAND_PRINCE_7_4_5 ...",
               table);
    PetscCall(PetscStrncpy(ark->table, kTableNames[i], sizeof(ark->table)));
  }
  PetscCall(PetscOptionsInt("-arkode_order",
                            "Order of ARKODE's default table (ERK 2,3,4,5,6,8; IMEX 3,4,5)",
                            "ERKStepSetOrder", ark->order, &ark->order, &flg));
  if (flg) {
    const PetscInt q = ark->order;
    PetscCheck(q == 2 || q == 3 || q == 4 || q == 5 || q == 6 || q == 8, comm,
               PETSC_ERR_ARG_OUTOFRANGE,
               "-arkode_order %" PetscInt_FMT
               ": ARKODE has default ERK tables of order 2, 3, 4, "
               "5, 6 and 8",
               q);
  }
  PetscCheck(!(ark->table[0] && ark->order), comm, PETSC_ERR_ARG_INCOMP,
             "Give -arkode_erk_table or -arkode_order, not both");
  PetscCall(PetscOptionsBool("-arkode_imex",
                             "IMEX: ARKStep with the RHS function explicit and the IFunction "
                             "implicit",
                             "ARKStepCreate", ark->imex, &ark->imex, nullptr));
  PetscCall(PetscOptionsString("-arkode_ark_table",
                               "ARKODE IMEX pair: ARK324L2SA, ARK436L2SA, ARK437L2SA, ARK548L2SA, "
                               "ARK548L2SAb",
                               "ARKStepSetTableName", ark->ark_table[0] ? ark->ark_table : kDefaultArkPair,
                               table, sizeof(table), &flg));
  if (flg) {
    const int i = ArkPairIndex(table);
    PetscCheck(i >= 0, comm, PETSC_ERR_ARG_UNKNOWN_TYPE,
               "Unknown ARKODE IMEX pair %s; ARKODE 6.4 has ARK324L2SA, ARK436L2SA, ARK437L2SA, "
               "ARK548L2SA and ARK548L2SAb",
               table);
    PetscCall(PetscStrncpy(ark->ark_table, kArkPairs[i].name, sizeof(ark->ark_table)));
    ark->imex = PETSC_TRUE;
  }
  PetscCheck(!(ark->ark_table[0] && ark->order), comm, PETSC_ERR_ARG_INCOMP,
             "Give -arkode_ark_table or -arkode_order, not both");
  PetscCall(ImplicitStagesOptionsRead(PetscOptionsObject, &ark->stages, comm));
  PetscCall(PetscOptionsEList("-arkode_adapt", "ARKODE error controller",
                              "ERKStepSetAdaptivityMethod", kAdaptNames, kNumAdapt,
                              kAdaptNames[adapt], &adapt, &flg));
  if (flg) ark->adapt = adapt;
  PetscCall(PetscOptionsReal("-arkode_fixed_dt", "Fixed step size (0: adaptive)",
                             "ERKStepSetFixedStep", ark->fixed_dt, &ark->fixed_dt, nullptr));
  PetscCheck(ark->fixed_dt >= 0, comm, PETSC_ERR_ARG_OUTOFRANGE, "-arkode_fixed_dt must be >= 0");
  PetscCall(PetscOptionsInt("-arkode_max_steps", "Error after this many ARKODE steps (-1: none)",
                            "ERKStepSetMaxNumSteps", ark->max_steps, &ark->max_steps, nullptr));
  PetscCall(PetscOptionsReal("-arkode_cfl_fraction", "Fraction of the SetStepLimit bound used",
                             "ERKStepSetStabilityFn", ark->cfl_fraction, &ark->cfl_fraction,
                             nullptr));
  PetscCheck(ark->cfl_fraction > 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-arkode_cfl_fraction must be > 0");
  PetscInt nbounds = 2;
  PetscCall(PetscOptionsRealArray("-arkode_fixed_step_bounds",
                                  "Keep the step when new/old is in [lb,ub] (1,1: never)",
                                  "ERKStepSetFixedStepBounds", ark->step_bounds, &nbounds, &flg));
  PetscCheck(!flg || (nbounds == 2 && ark->step_bounds[0] <= 1 && ark->step_bounds[1] >= 1), comm,
             PETSC_ERR_ARG_OUTOFRANGE, "-arkode_fixed_step_bounds takes lb,ub with lb <= 1 <= ub");
  PetscOptionsHeadEnd();
  ark->stages.ts = ts;  // the implicit stages' PC and its options (-arkode_pc_type ...; -help)
  PetscCall(ImplicitStagesPCFromOptions(&ark->stages));
  PetscFunctionReturn(0);
}

PetscErrorCode TSView_ARKode(TS ts, PetscViewer viewer) {
  TSARKode *ark = Data(ts);
  PetscBool ascii = PETSC_FALSE;
  ARKodeButcherTable current = nullptr, loaded = nullptr;
  StepLimitData *limit = nullptr;

  PetscFunctionBegin;
  PetscCall(PetscObjectTypeCompare((PetscObject)viewer, PETSCVIEWERASCII, &ascii));
  if (!ascii) PetscFunctionReturn(0);
  if (ark->imex) {
    const ArkPair *pair = ChosenArkPair(ark);
    if (pair)
      PetscCall(PetscViewerASCIIPrintf(viewer, "  ARKODE ARKStep IMEX pair %s (%s + %s)\n",
                                       pair->name, pair->dirk, pair->erk));
    else
      PetscCall(PetscViewerASCIIPrintf(viewer,
                                       "  ARKODE ARKStep IMEX: default pair of order %" PetscInt_FMT
                                       "\n", ark->order));
    PetscCall(ImplicitStagesView(&ark->stages, viewer));
  } else {
    // The table: ARKODE's current one if it has one, else loaded by name.
    if (ark->mem && !ark->erk_via_arkstep) (void)ERKStepGetCurrentButcherTable(ark->mem, &current);
    const char *name = ChosenTable(ark);
    if (!current && name) current = loaded = ARKodeButcherTable_LoadERKByName(name);
    if (!name) name = NameOfTable(current);
    if (name && current) {
      PetscCall(PetscViewerASCIIPrintf(viewer,
                                       "  ARKODE %s table %s: order %d, embedding order %d, "
                                       "%d stages\n",
                                       ark->erk_via_arkstep ? "ARKStep (explicit)" : "ERKStep",
                                       name, current->q, current->p, current->stages));
    } else {
      PetscCall(PetscViewerASCIIPrintf(
          viewer, "  ARKODE ERKStep: default table of order %" PetscInt_FMT "\n", ark->order));
    }
    ARKodeButcherTable_Free(loaded);
  }
  if (ark->fixed_dt > 0) {
    PetscCall(PetscViewerASCIIPrintf(viewer, "  fixed step %g (no error control)\n",
                                     (double)ark->fixed_dt));
  } else {
    PetscCall(PetscViewerASCIIPrintf(viewer,
                                     "  adaptive, error controller %s, step kept for ratios in "
                                     "[%g, %g]\n",
                                     kAdaptNames[ark->adapt < 0 ? 0 : ark->adapt],
                                     (double)ark->step_bounds[0], (double)ark->step_bounds[1]));
  }
  PetscCall(PetscViewerASCIIPrintf(viewer, "  tolerances: rtol %g%s, atol %g%s\n", (double)ts->rtol,
                                   ts->vrtol ? " (a vector is set)" : "", (double)ts->atol,
                                   ts->vatol ? " (a vector is set)" : ""));
  PetscCall(GetStepLimit(ts, &limit));
  if (limit)
    PetscCall(PetscViewerASCIIPrintf(viewer, "  step limit set, CFL fraction %g\n",
                                     (double)ark->cfl_fraction));
  if (ark->mem && ark->started) {
    Counters c;
    PetscCall(GetCounters(ts, &c));
    c.Add(ark->acc);
    PetscCall(PetscViewerASCIIPrintf(viewer,
                                     "  ARKODE steps %ld, RHS evaluations %ld, error-test "
                                     "failures %ld\n",
                                     c.steps, c.fe, c.netf));
    if (ark->imex)
      PetscCall(PetscViewerASCIIPrintf(viewer,
                                       "  implicit RHS evaluations %ld, Newton iterations %ld, "
                                       "convergence failures %ld, linear iterations %ld\n",
                                       c.fi, c.nni, c.ncfn, c.nli));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode TSGetIntegratorStats_ARKode(TS ts, IntegratorStats *stats) {
  TSARKode *ark = Data(ts);
  Counters c;

  PetscFunctionBegin;
  PetscCall(GetCounters(ts, &c));
  c.Add(ark->acc);
  *stats = IntegratorStats{};
  stats->steps = ts->steps;
  stats->rejected = (PetscInt)c.netf;
  stats->rhs_evals = (PetscInt)c.fe;
  if (ark->imex) {
    stats->implicit_evals = (PetscInt)c.fi;
    stats->nonlinear_iters = (PetscInt)c.nni;
    stats->nonlinear_fails = (PetscInt)c.ncfn;
    stats->linear_iters = (PetscInt)c.nli;
  }
  PetscFunctionReturn(0);
}

// The controller history as numbers for a checkpoint: ehist[2], hhist[2], accepted steps.
PetscErrorCode TSGetHistory_ARKode(TS ts, std::vector<double> *h) {
  const ControllerHistory &H = Data(ts)->history;

  PetscFunctionBegin;
  *h = {H.ehist[0], H.ehist[1], H.hhist[0], H.hhist[1], H.accepted};
  PetscFunctionReturn(0);
}

PetscErrorCode TSSetHistory_ARKode(TS ts, const std::vector<double> &h) {
  ControllerHistory &H = Data(ts)->history;

  PetscFunctionBegin;
  PetscCheck(h.size() == 5, PetscObjectComm((PetscObject)ts), PETSC_ERR_ARG_SIZ,
             "The arkode controller history has 5 values; got %zu (a checkpoint of another TS type?)",
             h.size());
  for (double v : h)
    PetscCheck(std::isfinite(v) && v >= 0, PetscObjectComm((PetscObject)ts), PETSC_ERR_ARG_OUTOFRANGE,
               "The arkode controller history holds %g: the checkpoint is damaged", v);
  H.ehist[0] = h[0], H.ehist[1] = h[1], H.hhist[0] = h[2], H.hhist[1] = h[3], H.accepted = h[4];
  PetscFunctionReturn(0);
}

PetscErrorCode TSUsesImex_ARKode(TS ts, PetscBool *imex) {
  PetscFunctionBegin;
  *imex = Data(ts)->imex;
  PetscFunctionReturn(0);
}

PetscErrorCode TSSetIMEX_ARKode(TS ts, PetscBool imex) {
  PetscFunctionBegin;
  Data(ts)->imex = imex;
  PetscFunctionReturn(0);
}

PetscErrorCode TSSetImplicitLinear_ARKode(TS ts, PetscBool linear) {
  PetscFunctionBegin;
  Data(ts)->stages.implicit_linear = linear;
  PetscFunctionReturn(0);
}

}  // namespace

PetscErrorCode TSCreate_ARKode(TS ts) {
  PetscFunctionBegin;
  auto *ark = new (std::nothrow) TSARKode();
  PetscCheck(ark, PETSC_COMM_SELF, PETSC_ERR_MEM, "Out of memory");
  ark->ts = ts;
  ts->data = static_cast<SundialsBase *>(ark);
  ts->ops->setup = TSSetUp_ARKode;
  ts->ops->step = TSStep_ARKode;
  ts->ops->interpolate = TSInterpolate_ARKode;
  ts->ops->rollback = TSRollBack_ARKode;
  ts->ops->reset = TSReset_ARKode;
  ts->ops->destroy = TSDestroy_ARKode;
  ts->ops->view = TSView_ARKode;
  ts->ops->setfromoptions = TSSetFromOptions_ARKode;
  ts->default_adapt_type = TSADAPTNONE;  // ARKODE adapts the step itself
  ts->usessnes = PETSC_FALSE;
  if (ts->exact_final_time == TS_EXACTFINALTIME_UNSPECIFIED)
    ts->exact_final_time = TS_EXACTFINALTIME_MATCHSTEP;
  PetscCall(
      PetscObjectComposeFunction((PetscObject)ts, kGetStatsName, TSGetIntegratorStats_ARKode));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kUsesImexName, TSUsesImex_ARKode));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kSetImplicitLinearName,
                                       TSSetImplicitLinear_ARKode));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kSetImexName, TSSetIMEX_ARKode));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kGetHistoryName, TSGetHistory_ARKode));
  PetscCall(PetscObjectComposeFunction((PetscObject)ts, kSetHistoryName, TSSetHistory_ARKode));
  PetscFunctionReturn(0);
}

}  // namespace sphark::internal
