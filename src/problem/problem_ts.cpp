// The TS glue of sphark::Problem (include/sphark/problem.hpp): the right-hand side, the IMEX
// IFunction/IJacobian, the basicsymplectic splits, the CFL limit, the domain check and the
// per-field tolerances, attached to a caller's TS.
#include <petscts.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "problem/problem_impl.hpp"
#include "sphark/integrators.hpp"
#include "sphark/multirate.hpp"
#include "sphark/timebins.hpp"

namespace sphark {
namespace {

using Impl = Problem::Impl;

// The Problem a TS belongs to (composed on the TS by SetUpTS, so that the TS's application
// context stays the caller's).
PetscErrorCode ImplOf(TS ts, Impl **c) {
  PetscFunctionBeginUser;
  PetscContainer container = nullptr;
  PetscCall(PetscObjectQuery((PetscObject)ts, "sphark_problem", (PetscObject *)&container));
  PetscCheck(container, PetscObjectComm((PetscObject)ts), PETSC_ERR_ARG_WRONGSTATE,
             "This TS has no sphark::Problem: call Problem::SetUpTS(ts, Y) first");
  PetscCall(PetscContainerGetPointer(container, (void **)c));
  PetscFunctionReturn(0);
}

// F(t, Y): the SPH right-hand side and the caller's terms; with an IMEX split only its explicit
// part F_E. Either way the implicit physics takes its geometry from this evaluation.
PetscErrorCode FormRhs(TS, PetscReal t, Vec Y, Vec F, void *ctx) {
  PetscFunctionBeginUser;
  Impl *c = (Impl *)ctx;
  PetscCheck(c->completed, c->comm, PETSC_ERR_ORDER,
             "The TS set up by sphark::Problem::SetUpTS was not given TSSetFromOptions(ts) "
             "before the solve: call it after SetUpTS (it completes the set-up for the TS type)");
  const PetscScalar *y;
  PetscScalar *f;
  PetscCall(VecGetArrayRead(Y, &y));
  PetscCall(VecGetArray(F, &f));
  PetscErrorCode ierr = c->HydroRhs(y, f);
  if (!ierr && c->implicit.active()) {
    ierr = c->FreezeGeometry(y);
    if (!ierr && !c->split) ierr = c->ImplicitRhs(y, f, true);
  }
  for (size_t k = 0; k < c->terms.size() && !ierr; ++k)
    ierr = c->terms[k].first(*c->self, t, y, f, c->terms[k].second);
  PetscCall(VecRestoreArray(F, &f));
  PetscCall(VecRestoreArrayRead(Y, &y));
  PetscCall(ierr);
  PetscFunctionReturn(0);
}

// IMEX: the implicit part as an IFunction, G(t, Y, Y') = Y' - F_I(Y).
PetscErrorCode FormIFunction(TS, PetscReal, Vec Y, Vec Ydot, Vec G, void *ctx) {
  PetscFunctionBeginUser;
  Impl *c = (Impl *)ctx;
  const PetscScalar *y;
  PetscScalar *g;
  PetscCall(VecGetArrayRead(Y, &y));
  PetscErrorCode ierr = c->EnsureGeometry(y);
  PetscCall(VecGetArray(G, &g));
  if (!ierr) ierr = c->ImplicitRhs(y, g, false);
  PetscCall(VecRestoreArray(G, &g));
  PetscCall(VecRestoreArrayRead(Y, &y));
  PetscCall(ierr);
  PetscCall(VecAYPX(G, -1, Ydot));
  PetscFunctionReturn(0);
}

// IMEX: dG/dY + shift dG/dY' = shift I - dF_I/dY, as a shell matrix applied at the stored Y.
PetscErrorCode FormIJacobian(TS, PetscReal, Vec Y, Vec, PetscReal shift, Mat A, Mat, void *ctx) {
  PetscFunctionBeginUser;
  Impl *c = (Impl *)ctx;
  const PetscScalar *y;
  PetscCall(VecCopy(Y, c->jac_state));
  PetscCall(VecGetArrayRead(Y, &y));
  PetscErrorCode ierr = c->EnsureGeometry(y);
  PetscCall(VecRestoreArrayRead(Y, &y));
  PetscCall(ierr);
  c->jac_shift = shift;
  PetscCall(MatAssemblyBegin(A, MAT_FINAL_ASSEMBLY));  // a new state for PC set-up
  PetscCall(MatAssemblyEnd(A, MAT_FINAL_ASSEMBLY));
  PetscFunctionReturn(0);
}

PetscErrorCode JacobianMult(Mat A, Vec X, Vec Out) {
  PetscFunctionBeginUser;
  Impl *c;
  PetscCall(MatShellGetContext(A, &c));
  const PetscScalar *y, *x;
  PetscScalar *out;
  PetscCall(VecGetArrayRead(c->jac_state, &y));
  PetscCall(VecGetArrayRead(X, &x));
  PetscCall(VecGetArray(Out, &out));
  PetscErrorCode ierr = c->ImplicitJacobianTimes(y, x, out);
  PetscCall(VecRestoreArray(Out, &out));
  PetscCall(VecRestoreArrayRead(X, &x));
  PetscCall(VecRestoreArrayRead(c->jac_state, &y));
  PetscCall(ierr);
  PetscCall(VecAYPX(Out, -1, X));                // X - J X ...
  PetscCall(VecAXPY(Out, c->jac_shift - 1, X));  // ... + (shift - 1) X = shift X - J X
  PetscFunctionReturn(0);
}

PetscErrorCode JacobianDiagonal(Mat A, Vec D) {
  PetscFunctionBeginUser;
  Impl *c;
  PetscCall(MatShellGetContext(A, &c));
  const PetscScalar *y;
  PetscScalar *d;
  PetscCall(VecGetArrayRead(c->jac_state, &y));
  PetscCall(VecGetArray(D, &d));
  PetscCall(c->ImplicitDiagonal(y, d));
  const PetscInt len = c->local_count() * c->layout.bs;
  for (PetscInt i = 0; i < len; ++i) d[i] = c->jac_shift - d[i];
  PetscCall(VecRestoreArray(D, &d));
  PetscCall(VecRestoreArrayRead(c->jac_state, &y));
  PetscFunctionReturn(0);
}

// Position split of the leapfrog (basicsymplectic): dr/dt = v, from the momentum split p.
PetscErrorCode FormPositionRhs(TS, PetscReal, Vec p, Vec rdot, void *ctx) {
  PetscFunctionBeginUser;
  Impl *c = (Impl *)ctx;
  // The integrator updates p in place during a step: the momentum RHS of the next stage reads it.
  PetscCall(TSGetStepNumber(c->ts, &c->momentum_step));
  c->momentum_now = p;
  const StateLayout &L = c->layout;
  const int np = L.bs - L.dim;  // values per particle in the momentum split: v, [rho], [e]
  const PetscScalar *pv;
  PetscScalar *out;
  PetscCall(VecGetArrayRead(p, &pv));
  PetscCall(VecGetArray(rdot, &out));
  for (PetscInt a = 0; a < c->local_count(); ++a)
    for (int k = 0; k < L.dim; ++k) out[(size_t)a * L.dim + k] = pv[(size_t)a * np + k];
  PetscCall(VecRestoreArray(rdot, &out));
  PetscCall(VecRestoreArrayRead(p, &pv));
  PetscFunctionReturn(0);
}

// Momentum split: dv/dt, [drho/dt], [de/dt] at the positions q and the current momentum split.
PetscErrorCode FormMomentumRhs(TS, PetscReal t, Vec q, Vec pdot, void *ctx) {
  PetscFunctionBeginUser;
  Impl *c = (Impl *)ctx;
  Vec sol;
  PetscInt step;
  PetscCall(TSGetSolution(c->ts, &sol));
  PetscCall(TSGetStepNumber(c->ts, &step));
  PetscCall(VecCopy(sol, c->full));
  PetscCall(VecISCopy(c->full, c->is_position, SCATTER_FORWARD, q));
  if (c->momentum_now && c->momentum_step == step)
    PetscCall(VecISCopy(c->full, c->is_momentum, SCATTER_FORWARD, c->momentum_now));
  PetscCall(FormRhs(c->ts, t, c->full, c->full_rhs, ctx));
  PetscCall(VecISCopy(c->full_rhs, c->is_momentum, SCATTER_REVERSE, pdot));
  PetscFunctionReturn(0);
}

// Whether Y is a state F can be evaluated at (positive internal energies and, with the
// continuity equation, densities; finite positions): integrators retry a rejected stage with a
// smaller step (TSSetFunctionDomainError; the SUNDIALS types treat it as a recoverable failure)
// instead of failing on the negative pressure an overshooting stage would give.
PetscErrorCode StateInDomain(TS ts, PetscReal t, Vec Y, PetscBool *accept) {
  PetscFunctionBeginUser;
  Impl *c;
  PetscCall(ImplOf(ts, &c));
  const StateLayout &L = c->layout;
  const PetscScalar *y;
  PetscCall(VecGetArrayRead(Y, &y));
  bool ok = true;
  for (PetscInt a = 0; a < c->local_count() && ok; ++a) {
    const PetscScalar *ya = &y[(size_t)a * L.bs];
    const char *bad = nullptr;
    double value = 0;
    for (int k = 0; k < L.dim; ++k)
      if (!std::isfinite(ya[L.r + k])) bad = "position", value = ya[L.r + k];
    if (L.HasEnergy() && !(ya[L.e] > 0)) bad = "internal energy", value = ya[L.e];
    if (L.HasDensity() && !(ya[L.rho] > 0)) bad = "density", value = ya[L.rho];
    if (bad) {  // kept for the diagnosis if the integrator gives up
      ok = false;
      c->rejected.particle = a, c->rejected.quantity = bad, c->rejected.value = value;
      c->rejected.time = t, ++c->rejected.count;
    }
  }
  if (c->dist) {  // every rank takes the same decision
    int mine = ok ? 1 : 0, all = 0;
    PetscCallMPI(MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_MIN, c->comm));
    ok = all != 0;
  }
  *accept = ok ? PETSC_TRUE : PETSC_FALSE;
  PetscCall(VecRestoreArrayRead(Y, &y));
  PetscFunctionReturn(0);
}

// The CFL limit for every integrator (and, with the implicit physics treated explicitly, its
// stability limit).
PetscErrorCode CflLimit(TS, PetscReal, Vec Y, PetscReal *dt_max, void *ctx) {
  PetscFunctionBeginUser;
  Impl *c = (Impl *)ctx;
  const PetscScalar *y;
  PetscCall(VecGetArrayRead(Y, &y));
  double dt;
  PetscErrorCode ierr = c->HydroCfl(y, &dt);
  if (!ierr && c->implicit.active() && !c->split) {  // explicit diffusion/cooling limit too
    ierr = c->FreezeGeometry(y);
    double dt_implicit = PETSC_INFINITY;
    if (!ierr) ierr = c->ImplicitStabilityLimit(y, &dt_implicit);
    if (!ierr) dt = std::min(dt, dt_implicit);
  }
  if (!ierr && c->mprk.info.ratio && c->completed_type == TSMPRK) ierr = c->MprkStepLimit(&dt);
  PetscCall(VecRestoreArrayRead(Y, &y));
  PetscCall(ierr);
  *dt_max = dt;
  PetscFunctionReturn(0);
}

// basicsymplectic means the kick-drift-kick leapfrog (velocity Verlet, 2nd order) unless the
// user picks another scheme: PETSc's own default is the 1st-order symplectic Euler.
PetscErrorCode DefaultToLeapfrog(TS ts) {
  PetscFunctionBeginUser;
  PetscBool is_bs, chosen;
  PetscCall(PetscObjectTypeCompare((PetscObject)ts, TSBASICSYMPLECTIC, &is_bs));
  PetscCall(PetscOptionsHasName(nullptr, nullptr, "-ts_basicsymplectic_type", &chosen));
  if (is_bs && !chosen) PetscCall(TSBasicSymplecticSetType(ts, TSBASICSYMPLECTICVELVERLET));
  PetscFunctionReturn(0);
}

// Called by TSSetFromOptions (PetscObjectAddOptionsHandler), once the TS type is known.
PetscErrorCode OptionsHandler(PetscObject obj, PetscOptionItems *, void *ctx) {
  PetscFunctionBeginUser;
  PetscCall(((Impl *)ctx)->CompleteForType((TS)obj));
  PetscFunctionReturn(0);
}

}  // namespace

// Whether the positions in y are those the implicit physics' geometry was taken at.
PetscErrorCode Impl::SamePositions(const PetscScalar *y, bool *same) const {
  PetscFunctionBeginUser;
  const StateLayout &L = layout;
  int mine = geometry_positions.size() == (size_t)local_count() * L.dim;
  for (PetscInt a = 0; a < local_count() && mine; ++a)
    for (int k = 0; k < L.dim; ++k)
      if (y[(size_t)a * L.bs + L.r + k] != geometry_positions[(size_t)a * L.dim + k]) mine = 0;
  if (dist) PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &mine, 1, MPI_INT, MPI_MIN, comm));
  *same = mine != 0;
  PetscFunctionReturn(0);
}

void Impl::RecordPositions(const PetscScalar *y) {
  const StateLayout &L = layout;
  geometry_positions.resize((size_t)local_count() * L.dim);
  for (PetscInt a = 0; a < local_count(); ++a)
    for (int k = 0; k < L.dim; ++k)
      geometry_positions[(size_t)a * L.dim + k] = y[(size_t)a * L.bs + L.r + k];
}

bool Impl::ImplicitLinearInState() const {
  const HydroOptions &o = hydro.options();
  return implicit.linear() && (o.static_medium || !o.implicit_geometry_current);
}

// The implicit physics takes the geometry of the hydro's evaluation at y.
PetscErrorCode Impl::FreezeGeometry(const PetscScalar *y) {
  PetscFunctionBeginUser;
  if (dimplicit) PetscCall(dimplicit->Freeze());
  else PetscCall(implicit.Freeze(hydro));
  RecordPositions(y);
  PetscFunctionReturn(0);
}

// The implicit physics' geometry for an evaluation at y: with -sph_implicit_geometry current
// (default) always that of y's positions (F_I is then a pure function of Y, at the cost of a
// density pass whenever the positions change); with frozen the last explicit evaluation's, from
// y itself if there was none yet.
PetscErrorCode Impl::EnsureGeometry(const PetscScalar *y) {
  PetscFunctionBeginUser;
  const bool current = hydro.options().implicit_geometry_current;
  if (ImplicitFrozen()) {
    bool same = true;
    if (current) PetscCall(SamePositions(y, &same));
    if (same) PetscFunctionReturn(0);
  }
  PetscCall(HydroAuxiliaries(y, nullptr));
  PetscCall(FreezeGeometry(y));
  PetscFunctionReturn(0);
}

// With an IMEX method: the implicit part as IFunction + IJacobian (a shell with the analytic
// product and diagonal, so -pc_type jacobi works). Errors if nothing implicit is on.
PetscErrorCode Impl::SetImplicitPart() {
  PetscFunctionBeginUser;
  PetscBool imex;
  TSType type;
  PetscCall(UsesImplicitSplit(ts, &imex));
  PetscCall(TSGetType(ts, &type));
  split = imex;
  if (!imex) PetscFunctionReturn(0);
  PetscCheck(implicit.active(), comm, PETSC_ERR_ARG_INCOMP,
             "TS %s%s is an IMEX method, but no implicit physics is on: give -sph_conductivity, "
             "-sph_viscosity or -sph_cooling_rate, or choose an explicit method",
             type, std::string(type) == "arkode" ? " -arkode_imex" : "");
  PetscInt local;
  PetscCall(MatDestroy(&jacobian));
  PetscCall(VecDestroy(&jac_state));
  PetscCall(VecGetLocalSize(templ, &local));
  PetscCall(VecDuplicate(templ, &jac_state));
  PetscCall(MatCreateShell(comm, local, local, PETSC_DETERMINE, PETSC_DETERMINE, this, &jacobian));
  PetscCall(MatShellSetOperation(jacobian, MATOP_MULT, (void (*)(void))JacobianMult));
  PetscCall(MatShellSetOperation(jacobian, MATOP_GET_DIAGONAL, (void (*)(void))JacobianDiagonal));
  PetscCall(TSSetIFunction(ts, nullptr, FormIFunction, this));
  PetscCall(TSSetIJacobian(ts, jacobian, jacobian, FormIJacobian, this));
  PetscBool arkimex;
  PetscCall(PetscObjectTypeCompare((PetscObject)ts, TSARKIMEX, &arkimex));
  if (arkimex) {  // PETSc's Newton-Krylov: Jacobi-preconditioned GMRES, one linear solve when
                  // the implicit part is linear; the -snes_*/-ksp_*/-pc_* options still win
    SNES snes;
    KSP ksp;
    PC pc;
    PetscCall(TSGetSNES(ts, &snes));
    if (ImplicitLinearInState()) PetscCall(SNESSetType(snes, SNESKSPONLY));
    PetscCall(SNESGetKSP(snes, &ksp));
    PetscCall(KSPSetType(ksp, KSPGMRES));
    PetscCall(KSPGetPC(ksp, &pc));
    PetscCall(PCSetType(pc, PCJACOBI));
    PetscCall(SNESSetFromOptions(snes));
  }
  PetscFunctionReturn(0);
}

// The position/momentum splits that basicsymplectic (leapfrog) needs.
PetscErrorCode Impl::SetSplits() {
  PetscFunctionBeginUser;
  const StateLayout &L = layout;
  const PetscInt n = local_count();
  std::vector<PetscInt> pos, mom;
  PetscInt first;
  PetscCall(VecGetOwnershipRange(templ, &first, nullptr));
  for (PetscInt a = 0; a < n; ++a)
    for (int j = 0; j < L.bs; ++j) (j < L.dim ? pos : mom).push_back(first + a * L.bs + j);
  PetscCall(ISCreateGeneral(comm, (PetscInt)pos.size(), pos.data(), PETSC_COPY_VALUES, &is_position));
  PetscCall(ISCreateGeneral(comm, (PetscInt)mom.size(), mom.data(), PETSC_COPY_VALUES, &is_momentum));
  PetscCall(TSRHSSplitSetIS(ts, "position", is_position));
  PetscCall(TSRHSSplitSetIS(ts, "momentum", is_momentum));
  PetscCall(TSRHSSplitSetRHSFunction(ts, "position", nullptr, FormPositionRhs, this));
  PetscCall(TSRHSSplitSetRHSFunction(ts, "momentum", nullptr, FormMomentumRhs, this));
  PetscCall(VecDuplicate(templ, &full));
  PetscCall(VecDuplicate(templ, &full_rhs));
  PetscFunctionReturn(0);
}

// Per-field absolute tolerances as a vector, when any -sph_atol_* is given or Y holds the
// viscosity alpha. alpha is a dimensionless coefficient of order 1 whose accuracy matters only
// through its effect on v and e: its default absolute tolerance is max(-ts_atol, 1e-3) (at the
// positions' -ts_atol the controller resolves the switch's rises: 1-D Sod needed 10x the F
// evaluations, see docs/hydro.md).
PetscErrorCode Impl::SetFieldTolerances() {
  PetscFunctionBeginUser;
  PetscReal ts_atol, rtol;
  PetscCall(TSGetTolerances(ts, &ts_atol, nullptr, &rtol, nullptr));
  PetscCheck(ts_atol >= 0 && rtol >= 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-ts_atol %g and -ts_rtol %g must not be negative", (double)ts_atol, (double)rtol);
  PetscCheck(ts_atol > 0 || rtol > 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-ts_atol and -ts_rtol are both zero: give at least one positive tolerance");
  bool any = false;
  for (PetscBool set : atol_set) any = any || set;
  const StateLayout &L = layout;
  if (!any && !L.HasAlpha() && !L.HasAlphaU()) PetscFunctionReturn(0);
  Vec vatol;
  PetscCall(VecDuplicate(templ, &vatol));
  PetscScalar *v;
  PetscCall(VecGetArray(vatol, &v));
  auto pick = [&](int i) { return atol_set[i] ? atol[i] : ts_atol; };
  for (PetscInt a = 0; a < local_count(); ++a) {
    for (int k = 0; k < L.dim; ++k) {
      v[(size_t)a * L.bs + L.r + k] = pick(0);
      v[(size_t)a * L.bs + L.v + k] = pick(1);
    }
    if (L.HasDensity()) v[(size_t)a * L.bs + L.rho] = pick(2);
    if (L.HasEnergy()) v[(size_t)a * L.bs + L.e] = pick(3);
    const PetscReal atol_switch = atol_set[4] ? atol[4] : std::max(ts_atol, (PetscReal)1e-3);
    if (L.HasAlpha()) v[(size_t)a * L.bs + L.alpha] = atol_switch;
    if (L.HasAlphaU()) v[(size_t)a * L.bs + L.alpha_u] = atol_switch;
  }
  PetscCall(VecRestoreArray(vatol, &v));
  PetscCall(TSSetTolerances(ts, ts_atol, vatol, rtol, nullptr));
  PetscCall(VecDestroy(&vatol));
  PetscFunctionReturn(0);
}

// What depends on the TS type: refused types, the leapfrog default, the domain check, the
// IMEX parts, the Newton default, per-field tolerances. Run by TSSetFromOptions; again when a
// later TSSetFromOptions changed the type.
PetscErrorCode Impl::CompleteForType(TS t) {
  PetscFunctionBeginUser;
  TSType type;
  PetscCall(TSGetType(t, &type));
  if (completed && completed_type == type) PetscFunctionReturn(0);
  PetscCall(CheckTSTypeSupported(t));
  PetscCall(SetMultirateHydro(t, &hydro));  // -ts_type mri steps the physics itself
  if (dist) {  // kdkbins and mri on the ranks: their physics; ghosts within the wake-up's reach
    PetscBool kdk;
    PetscCall(PetscObjectTypeCompare((PetscObject)t, "kdkbins", &kdk));
    dist->SetReach(kdk ? kWakeReach : 1.0);
    PetscCall(SetTimeBinPhysics(t, dist_active.get()));
    PetscCall(SetMultiratePhysics(t, dist_active.get()));
  }
  PetscCall(DefaultToLeapfrog(t));
  {  // PETSc 3.18's basicsymplectic hands its increment, not the state, to the domain check
    PetscBool leapfrog;
    PetscCall(PetscObjectTypeCompare((PetscObject)t, TSBASICSYMPLECTIC, &leapfrog));
    PetscCall(TSSetFunctionDomainError(t, leapfrog ? nullptr : StateInDomain));
  }
  PetscCall(SetImplicitPart());
  PetscCall(SetMprkSplits(t));  // -ts_type mprk: the slow/fast splits (a no-op for other types)
  {  // -ts_type mri chosen after SetUpTS: the implicit part's linearity, as SetUpTS gives arkode
    PetscBool mri, given;
    const char *prefix;
    PetscCall(PetscObjectTypeCompare((PetscObject)t, "mri", &mri));
    PetscCall(TSGetOptionsPrefix(t, &prefix));
    PetscCall(PetscOptionsHasName(nullptr, prefix, "-arkode_implicit_linear", &given));
    if (mri && !given) PetscCall(SetImplicitLinear(t, ImplicitLinearInState() ? PETSC_TRUE : PETSC_FALSE));
  }
  {
    PetscBool newton;
    PetscCall(UsesNewton(t, &newton));
    PetscInt rows = 0;
    if (dist) PetscCall(VecGetLocalSize(templ, &rows));
    if (newton && implicit_jacobian == 1) PetscCall(coloured_jacobian.Attach(t, &hydro, dist.get(), rows));
    else PetscCall(DefaultMatrixFreeNewton(t));
  }
  PetscCall(SetFieldTolerances());
  completed = true;
  completed_type = type;
  PetscFunctionReturn(0);
}

PetscErrorCode Impl::FreeTSObjects() {
  PetscFunctionBeginUser;
  PetscCall(MatDestroy(&jacobian));
  PetscCall(VecDestroy(&jac_state));
  PetscCall(VecDestroy(&full));
  PetscCall(VecDestroy(&full_rhs));
  PetscCall(ISDestroy(&is_position));
  PetscCall(ISDestroy(&is_momentum));
  for (IS &is : mprk.is) PetscCall(ISDestroy(&is));
  PetscFunctionReturn(0);
}

PetscErrorCode Problem::SetUpTS(TS ts, Vec Y) {
  PetscFunctionBeginUser;
  Impl &c = *impl_;
  PetscCheck(c.set_up, c.comm, PETSC_ERR_ORDER, "sphark::Problem::SetUpTS before SetUp: call SetUp() first");
  PetscCheck(!c.ts, c.comm, PETSC_ERR_ARG_WRONGSTATE,
             "This sphark::Problem is attached to a TS already: one Problem per TS");
  PetscCall(RegisterTSTypes());
  c.ts = ts;
  PetscContainer container;
  PetscCall(PetscContainerCreate(c.comm, &container));
  PetscCall(PetscContainerSetPointer(container, &c));
  PetscCall(PetscObjectCompose((PetscObject)ts, "sphark_problem", (PetscObject)container));
  PetscCall(PetscContainerDestroy(&container));

  const double t0 = c.init.parts.time;
  TSType current;
  PetscCall(TSGetType(ts, &current));
  PetscCall(TSSetProblemType(ts, TS_NONLINEAR));
  if (!current) PetscCall(TSSetType(ts, TSARKODE));
  // Stiff physics on: the default arkode integrates it implicitly (-arkode_imex 0: explicitly).
  PetscCall(SetIMEX(ts, c.implicit.active() ? PETSC_TRUE : PETSC_FALSE));
  PetscCall(SetImplicitLinear(ts, c.ImplicitLinearInState() ? PETSC_TRUE : PETSC_FALSE));
  PetscCall(TSSetRHSFunction(ts, nullptr, FormRhs, &c));
  PetscCall(TSSetTime(ts, t0));
  PetscCall(TSSetMaxTime(ts, c.scene ? c.scene->EndTime() : t0 + 1));
  PetscCall(TSSetMaxSteps(ts, 10000000));
  PetscCall(TSSetExactFinalTime(ts, TS_EXACTFINALTIME_MATCHSTEP));
  PetscCall(TSSetTolerances(ts, 1e-6, nullptr, 1e-6, nullptr));
  double dt0 = 1e-3;
  {
    const PetscScalar *y;
    PetscCall(VecGetArrayRead(Y, &y));
    PetscErrorCode ierr = c.HydroCfl(y, &dt0);
    PetscCall(VecRestoreArrayRead(Y, &y));
    PetscCall(ierr);
  }
  PetscCall(c.ChooseTSType(ts, &dt0));  // -ts_type auto: from the stable steps just evaluated
  PetscCall(TSSetTimeStep(ts, dt0));
  PetscCall(c.SetSplits());
  PetscCall(SetStepLimit(ts, CflLimit, &c));
  PetscCall(TSSetSolution(ts, Y));
  PetscCall(PetscObjectAddOptionsHandler((PetscObject)ts, OptionsHandler, nullptr, &c));
  PetscFunctionReturn(0);
}

}  // namespace sphark
