// examples/embed/coupled.cpp — sphark's SPH state coupled with a term of one's own: a uniform
// external field g and a linear drag towards rest with time scale tau act on every particle,
//
//   dv_a/dt = (SPH pressure and viscous forces)_a + g - v_a / tau,
//
// added to F through sphark::Problem::AddTerm. The SPH forces are pairwise antisymmetric, so they
// do not change the total momentum P = sum_a m_a v_a whatever the flow (here the Sod shock tube
// with its shocks and artificial viscosity); the total momentum then obeys dP/dt = M g - P / tau
// exactly, with the solution
//
//   P(t) = M g tau + (P(0) - M g tau) exp(-(t - t0) / tau).
//
// The program integrates the scene with the user's TS (any -ts_type), compares P(t) with that at
// the end, and exits non-zero above -check_tol (relative to M g tau).
//
//   coupled                      (sod1d, arkode, g = 1, tau = 0.1)
//   coupled -ts_type rk -g 2 -tau 0.05
//   coupled -scene soundwave1d -ts_max_time 0.5
#include <petscts.h>

#include <cmath>

#include <sphark/problem.hpp>
#include <sphark/startup.hpp>

struct Forcing {
  double g = 1, tau = 0.1;  // field and drag time scale
};

// f_v += g - v / tau along x (the first velocity component), a pure function of y.
static PetscErrorCode FieldAndDrag(const sphark::Problem &problem, PetscReal, const PetscScalar *y,
                                   PetscScalar *f, void *ctx) {
  const Forcing *u = (const Forcing *)ctx;
  const sphark::StateLayout &L = problem.layout();
  for (PetscInt a = 0; a < problem.size(); ++a) {
    const size_t i = (size_t)a * L.bs + L.v;
    f[i] += u->g - y[i] / u->tau;
  }
  return 0;
}

int main(int argc, char **argv) {
  sphark::PrepareSingletonMpi();
  PetscCall(PetscInitialize(&argc, &argv, nullptr, "SPH coupled with an external field and drag\n"));

  Forcing forcing;
  char scene[64] = "sod1d";
  PetscReal check_tol = 1e-6;
  PetscOptionsBegin(PETSC_COMM_WORLD, nullptr, "Coupled example", nullptr);
  PetscCall(PetscOptionsString("-scene", "Scene", nullptr, scene, scene, sizeof scene, nullptr));
  PetscCall(PetscOptionsReal("-g", "External field along x", nullptr, forcing.g, &forcing.g, nullptr));
  PetscCall(PetscOptionsReal("-tau", "Drag time scale", nullptr, forcing.tau, &forcing.tau, nullptr));
  PetscCall(PetscOptionsReal("-check_tol", "Fail above this relative error of the total momentum", nullptr,
                             check_tol, &check_tol, nullptr));
  PetscOptionsEnd();
  PetscCheck(forcing.tau > 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE, "-tau must be positive");

  bool ok = false;
  {  // the Problem and PETSc objects end before PetscFinalize
    // The problem: physics from -sph_*, particles from the scene, plus the user's term.
    sphark::Problem problem;
    PetscCall(problem.SetFromOptions());
    PetscCall(problem.SetPhysicsFromOptions());
    PetscCall(problem.SetScene(scene));
    PetscCall(problem.SetParticlesFromScene());
    PetscCall(problem.SetUp());
    PetscCall(problem.AddTerm(FieldAndDrag, &forcing));
    Vec Y;
    PetscCall(problem.CreateState(&Y));
    sphark::ProblemTotals start;
    PetscCall(problem.Totals(Y, &start));

    // The user's TS.
    TS ts;
    PetscCall(TSCreate(PETSC_COMM_WORLD, &ts));
    PetscCall(problem.SetUpTS(ts, Y));
    PetscCall(TSSetMaxTime(ts, 0.1));
    PetscCall(TSSetTolerances(ts, 1e-8, nullptr, 1e-8, nullptr));
    PetscCall(TSSetFromOptions(ts));
    PetscCall(TSSolve(ts, Y));

    PetscReal t;
    TSType type;
    PetscInt steps;
    PetscCall(TSGetSolveTime(ts, &t));
    PetscCall(TSGetType(ts, &type));
    PetscCall(TSGetStepNumber(ts, &steps));
    sphark::ProblemTotals end;
    PetscCall(problem.Totals(Y, &end));
    const double M = start.mass, s = M * forcing.g * forcing.tau;
    const double exact = s + (start.momentum[0] - s) * std::exp(-(t - problem.start_time()) / forcing.tau);
    const double err = std::fabs(end.momentum[0] - exact) / std::fabs(s);
    PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                          "%s with g = %g, tau = %g, TS %s: t = %g, %" PetscInt_FMT " steps; momentum %.12g, "
                          "exact %.12g, relative error %.3e; transverse momentum %.3e\n",
                          scene, forcing.g, forcing.tau, type, (double)t, steps, end.momentum[0], exact, err,
                          std::hypot(end.momentum[1], end.momentum[2])));
    ok = err <= check_tol && std::hypot(end.momentum[1], end.momentum[2]) <= 1e-12 * M;
    PetscCall(PetscPrintf(PETSC_COMM_WORLD, "%s: momentum error %s -check_tol %g\n", ok ? "PASS" : "FAIL",
                          ok ? "within" : "above", (double)check_tol));
    PetscCall(TSDestroy(&ts));
    PetscCall(VecDestroy(&Y));
  }
  PetscCall(PetscFinalize());
  return ok ? 0 : 1;
}
