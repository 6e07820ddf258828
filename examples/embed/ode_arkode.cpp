// examples/embed/ode_arkode.cpp — sphark's TS types "arkode" (SUNDIALS ARKODE) and "cvode"
// (SUNDIALS CVODE) in a PETSc program that has nothing to do with SPH: the Kepler problem,
//
//   r'' = -r / |r|^3,  r(0) = (1 - e, 0),  r'(0) = (0, sqrt((1 + e) / (1 - e))),
//
// an ellipse of semi-major axis 1 and eccentricity e whose period is exactly 2 pi (Kepler's third
// law with GM = 1): after K orbits the exact solution is the initial state again. The program
// integrates K orbits with any TS type, prints the error against that exact solution and the
// energy error, and exits non-zero when the error exceeds -check_tol.
//
//   ode_arkode -ts_type arkode                  (rtol = atol = 1e-10 unless -ts_rtol/-ts_atol)
//   ode_arkode -ts_type arkode -arkode_erk_table ARKODE_DORMAND_PRINCE_7_4_5
//   ode_arkode -ts_type cvode -cvode_max_order 8
//   ode_arkode -ts_type rk      (PETSc's own, for comparison)
#include <petscts.h>

#include <cmath>

#include <sphark/integrators.hpp>  // sphark::RegisterTSTypes, TSARKODE, TSCVODE
#include <sphark/startup.hpp>      // sphark::PrepareSingletonMpi

// y = (x, y, vx, vy): y' = (vx, vy, -x / r^3, -y / r^3).
static PetscErrorCode KeplerRHS(TS, PetscReal, Vec Y, Vec F, void *) {
  const PetscScalar *y;
  PetscScalar *f;
  PetscFunctionBeginUser;
  PetscCall(VecGetArrayRead(Y, &y));
  PetscCall(VecGetArray(F, &f));
  const PetscReal r = std::hypot(y[0], y[1]), r3 = r * r * r;
  f[0] = y[2];
  f[1] = y[3];
  f[2] = -y[0] / r3;
  f[3] = -y[1] / r3;
  PetscCall(VecRestoreArray(F, &f));
  PetscCall(VecRestoreArrayRead(Y, &y));
  PetscFunctionReturn(0);
}

static PetscReal Energy(const PetscScalar *y) {
  return 0.5 * (y[2] * y[2] + y[3] * y[3]) - 1 / std::hypot(y[0], y[1]);
}

int main(int argc, char **argv) {
  sphark::PrepareSingletonMpi();  // before PetscInitialize: a fast MPI_Init without a launcher
  PetscCall(PetscInitialize(&argc, &argv, nullptr, "Kepler problem with any TS type\n"));
  PetscCall(sphark::RegisterTSTypes());  // -ts_type arkode | cvode now exist

  PetscReal e = 0.6, check_tol = 1e-5;
  PetscInt orbits = 3;
  PetscOptionsBegin(PETSC_COMM_WORLD, nullptr, "Kepler problem", nullptr);
  PetscCall(PetscOptionsReal("-eccentricity", "Eccentricity of the orbit", nullptr, e, &e, nullptr));
  PetscCall(PetscOptionsInt("-orbits", "Number of orbits", nullptr, orbits, &orbits, nullptr));
  PetscCall(PetscOptionsReal("-check_tol", "Fail above this error in the final state", nullptr,
                             check_tol, &check_tol, nullptr));
  PetscOptionsEnd();

  // Only rank 0 holds the 4 unknowns (the Vec is on PETSC_COMM_WORLD all the same).
  PetscMPIInt rank;
  PetscCallMPI(MPI_Comm_rank(PETSC_COMM_WORLD, &rank));
  Vec Y, Y0;
  PetscCall(VecCreateMPI(PETSC_COMM_WORLD, rank == 0 ? 4 : 0, 4, &Y));
  if (rank == 0) {
    const PetscInt idx[4] = {0, 1, 2, 3};
    const PetscScalar y0[4] = {1 - e, 0, 0, std::sqrt((1 + e) / (1 - e))};
    PetscCall(VecSetValues(Y, 4, idx, y0, INSERT_VALUES));
  }
  PetscCall(VecAssemblyBegin(Y));
  PetscCall(VecAssemblyEnd(Y));
  PetscCall(VecDuplicate(Y, &Y0));
  PetscCall(VecCopy(Y, Y0));

  TS ts;
  PetscCall(TSCreate(PETSC_COMM_WORLD, &ts));
  PetscCall(TSSetType(ts, TSARKODE));  // the default here; -ts_type picks any other
  PetscCall(TSSetRHSFunction(ts, nullptr, KeplerRHS, nullptr));
  PetscCall(TSSetMaxTime(ts, 2 * PETSC_PI * orbits));
  PetscCall(TSSetExactFinalTime(ts, TS_EXACTFINALTIME_MATCHSTEP));
  PetscCall(TSSetTimeStep(ts, 1e-3));
  PetscCall(TSSetTolerances(ts, 1e-10, nullptr, 1e-10, nullptr));  // -ts_rtol/-ts_atol change them
  PetscCall(TSSetMaxSteps(ts, 1000000));
  PetscCall(TSSetFromOptions(ts));
  PetscCall(TSSolve(ts, Y));

  // Error against the exact solution (the initial state) and the energy error.
  TSType type;
  PetscReal t, err, e0 = 0, e1 = 0;
  PetscInt steps;
  PetscCall(TSGetType(ts, &type));
  PetscCall(TSGetSolveTime(ts, &t));
  PetscCall(TSGetStepNumber(ts, &steps));
  {
    const PetscScalar *a, *b;
    PetscCall(VecGetArrayRead(Y, &a));
    PetscCall(VecGetArrayRead(Y0, &b));
    if (rank == 0) e1 = Energy(a), e0 = Energy(b);
    PetscCall(VecRestoreArrayRead(Y0, &b));
    PetscCall(VecRestoreArrayRead(Y, &a));
  }
  PetscCallMPI(MPI_Bcast(&e0, 1, MPIU_REAL, 0, PETSC_COMM_WORLD));
  PetscCallMPI(MPI_Bcast(&e1, 1, MPIU_REAL, 0, PETSC_COMM_WORLD));
  PetscCall(VecAXPY(Y, -1, Y0));
  PetscCall(VecNorm(Y, NORM_INFINITY, &err));
  PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                        "Kepler e = %g, %" PetscInt_FMT " orbits, TS %s: t = %.15g, %" PetscInt_FMT
                        " steps, max error %.3e, energy error %.3e\n",
                        (double)e, orbits, type, (double)t, steps, (double)err,
                        (double)std::fabs(e1 - e0)));
  const bool ok = err <= check_tol && std::fabs(t - 2 * PETSC_PI * orbits) < 1e-12;
  PetscCall(PetscPrintf(PETSC_COMM_WORLD, "%s: error %s -check_tol %g\n", ok ? "PASS" : "FAIL",
                        ok ? "within" : "above", (double)check_tol));

  PetscCall(TSDestroy(&ts));
  PetscCall(VecDestroy(&Y));
  PetscCall(VecDestroy(&Y0));
  PetscCall(PetscFinalize());
  return ok ? 0 : 1;
}
