// integrators/ts_type_guard.cpp — what sphark's first-order system y' = F(t, y) (a right-hand
// side, no Jacobian matrix) can be integrated with, among the TS types PETSc 3.18 registers:
//  - the types that need what sphark does not provide are refused with a message naming what
//    they need and what to use instead, where PETSc would crash (alpha2, discgrad, mimex) or stop
//    with an obscure error (irk, rosw, eimex); mprk gets its slow/fast splits from
//    sphark::Problem (src/problem/problem_mprk.cpp);
//  - glee and glle run at fixed CFL-limited steps (their adaptors none), where they work;
//  - the implicit types that solve their stages with SNES (beuler, cn, theta, alpha, bdf, glle,
//    pseudo) get a Jacobian-free Newton-Krylov solve by default: J v by differencing F (PETSc's
//    MFFD; Knoll & Keyes 2004, J. Comput. Phys. 193, 357), GMRES, no preconditioner. Without it
//    PETSc differences a dense Jacobian one column at a time: N x bs evaluations of F per Newton
//    step. Any -snes_mf, -snes_mf_operator, -snes_fd, -snes_fd_color or -snes_type given by the
//    user wins; -sph_implicit_jacobian coloring assembles a coloured one instead
//    (neighbour_jacobian.cpp). Figures: docs/integrators.md.
#include <petsc/private/tsimpl.h>  // ts->usessnes (no public getter in PETSc 3.18)

#include <cstring>

#include "sphark/integrators.hpp"

namespace sphark {
namespace {

struct Refusal {
  const char *type;
  const char *why;
};

constexpr Refusal kRefused[] = {
    {"alpha2", "integrates second-order systems M u'' = G(t, u, u') (TSSetI2Function); sphark's state "
               "(r, v, ...) is first order: use -ts_type alpha (generalized-alpha for first-order "
               "systems), bdf or arkode"},
    {"discgrad", "needs a discrete-gradient (energy) formulation, TSDiscGradSetFormulation, which "
                 "sphark does not provide: use basicsymplectic (leapfrog) or arkode"},
    {"mimex", "is PETSc's experimental minimal IMEX scheme, which needs an IFunction and IJacobian "
              "for the whole of y' = F: use arkimex (with implicit physics), bdf or arkode"},
    {"irk", "builds its stage system as a MatKAIJ from an assembled AIJ Jacobian, which sphark "
            "does not form (its implicit types are matrix-free): use bdf, theta, cn or glle"},
    {"rosw", "(Rosenbrock-W) rejects every stage at every step size with the matrix-free "
             "Jacobian that is all sphark offers (it needs an assembled one): use bdf, theta, "
             "cn, or arkimex with implicit physics"},
    {"eimex", "(extrapolated IMEX) does not converge its nonlinear stages on sphark's split "
              "(DIVERGED_NONLINEAR_SOLVE, also with implicit physics): use arkimex or arkode"},
};

}  // namespace

PetscErrorCode CheckTSTypeSupported(TS ts) {
  PetscFunctionBeginUser;
  TSType type;
  PetscCall(TSGetType(ts, &type));
  for (const Refusal &r : kRefused)
    PetscCheck(std::strcmp(type, r.type) != 0, PetscObjectComm((PetscObject)ts), PETSC_ERR_SUP,
               "-ts_type %s is not supported by sphark: it %s", type, r.why);
  // glee: its global-error estimate drives its own adaptor ("glee") into rejecting every step
  // and the "basic" adaptor into ever smaller steps; at fixed CFL-limited steps (adaptor none)
  // it is a good explicit integrator, so that is its default here and the only choice.
  if (std::strcmp(type, TSGLEE) == 0) {
    TSAdapt adapt;
    PetscBool given;
    char name[64] = "";
    PetscCall(TSGetAdapt(ts, &adapt));
    PetscCall(PetscOptionsGetString(nullptr, nullptr, "-ts_adapt_type", name, sizeof(name), &given));
    PetscCheck(!given || std::strcmp(name, TSADAPTNONE) == 0, PetscObjectComm((PetscObject)ts),
               PETSC_ERR_SUP,
               "-ts_type glee works here only at fixed CFL-limited steps (-ts_adapt_type none, "
               "its default in sphark): with -ts_adapt_type %s it rejects every step or stalls",
               name);
    PetscCall(TSAdaptSetType(adapt, TSADAPTNONE));
  }
  // glle: its own step-size and order adaptor (TSGLLEAdapt, "both" by default) shrinks the steps
  // erratically on the SPH system until the solve stops short of the end time; at fixed
  // CFL-limited steps (adaptor none) it reaches the end with the default's error.
  if (std::strcmp(type, TSGLLE) == 0) {
    TSGLLEAdapt adapt;
    PetscBool given;
    char name[64] = "";
    PetscCall(TSGLLEGetAdapt(ts, &adapt));
    PetscCall(PetscOptionsGetString(nullptr, nullptr, "-ts_adapt_type", name, sizeof(name), &given));
    PetscCheck(!given || std::strcmp(name, TSGLLEADAPT_NONE) == 0, PetscObjectComm((PetscObject)ts),
               PETSC_ERR_SUP,
               "-ts_type glle works here only at fixed CFL-limited steps (-ts_adapt_type none, "
               "its default in sphark): with -ts_adapt_type %s its steps shrink until the run "
               "stops short of the end time",
               name);
    PetscCall(TSGLLEAdaptSetType(adapt, TSGLLEADAPT_NONE));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode CheckUnsupportedViewers() {
  PetscFunctionBeginUser;
  const char *vtk[] = {"-ts_monitor_solution_vtk", "-ts_monitor_solution_vtk_interval"};
  for (const char *name : vtk) {
    PetscBool given;
    PetscCall(PetscOptionsHasName(nullptr, nullptr, name, &given));
    PetscCheck(!given, PETSC_COMM_WORLD, PETSC_ERR_SUP,
               "%s is not supported: PETSc writes VTK from a mesh (DM), and sphark's particles have "
               "none. Open the XDMF files written with the snapshots (-snapshot_dt; NAME.xmf plays "
               "the run) in ParaView, or use -ts_monitor_solution hdf5:FILE for the raw state",
               name);
  }
  PetscFunctionReturn(0);
}

PetscErrorCode UsesNewton(TS ts, PetscBool *uses) {
  PetscFunctionBeginUser;
  PetscBool arkimex;
  PetscCall(PetscObjectTypeCompare((PetscObject)ts, TSARKIMEX, &arkimex));
  *uses = ts->usessnes && !arkimex ? PETSC_TRUE : PETSC_FALSE;
  PetscFunctionReturn(0);
}

PetscErrorCode DefaultMatrixFreeNewton(TS ts) {
  PetscFunctionBeginUser;
  const char *user[] = {"-snes_mf", "-snes_mf_operator", "-snes_fd", "-snes_fd_color", "-snes_type"};
  for (const char *name : user) {
    PetscBool given;
    PetscCall(PetscOptionsHasName(nullptr, nullptr, name, &given));
    if (given) PetscFunctionReturn(0);
  }
  PetscBool newton;
  PetscCall(UsesNewton(ts, &newton));
  if (!newton) PetscFunctionReturn(0);  // explicit, or arkimex with the implicit physics' Jacobian
  SNES snes;
  PetscCall(TSGetSNES(ts, &snes));
  PetscCall(SNESSetUseMatrixFree(snes, PETSC_FALSE, PETSC_TRUE));
  PetscFunctionReturn(0);
}

}  // namespace sphark
