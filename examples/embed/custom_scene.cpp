// examples/embed/custom_scene.cpp — particles of one's own in sphark: two gas blobs colliding
// head-on in a periodic 2-D box of uniform gas, integrated with the user's own TS and monitor,
// ending with a snapshot.
//
// The particles are made here, not by a scene: a square lattice of -n x -n particles of equal
// mass in the unit box (density 1), pressure 1 (specific internal energy e = P / ((gamma-1) rho)),
// at rest except two discs of radius -radius centred at (0.3, 0.5) and (0.7, 0.5), which move
// towards each other at speed -speed. The collision makes two shocks; artificial viscosity turns
// kinetic energy into heat. The SPH equations conserve mass, momentum (pairwise antisymmetric
// forces: zero total here, to round-off) and total energy (up to the time integration error).
// The program checks all three at the end and exits non-zero if one is off.
//
//   custom_scene                                   (arkode, rtol = atol = 1e-6)
//   custom_scene -ts_type basicsymplectic -sph_cfl 0.2 -energy_tol 4e-3
//
// Measured (1024 particles, t = 0.15): arkode (rtol = atol = 1e-6) and rk change the total energy
// by 7.8e-7 and 7.2e-7; the basicsymplectic leapfrog at CFL 0.2, 0.1, 0.05 by 2.8e-3, 1.4e-3,
// 6.7e-4: first order in dt, because the viscous forces depend on the velocity and the second
// kick evaluates them at the half-step velocities.
//   custom_scene -n 64 -ts_max_time 0.3 -ts_monitor
#include <petscts.h>

#include <cmath>

#include <sphark/problem.hpp>
#include <sphark/startup.hpp>

// The user's monitor: the total energy every 10 steps.
static PetscErrorCode EnergyMonitor(TS, PetscInt step, PetscReal t, Vec Y, void *ctx) {
  PetscFunctionBeginUser;
  sphark::Problem *problem = (sphark::Problem *)ctx;
  if (step % 10) PetscFunctionReturn(0);
  sphark::ProblemTotals tot;
  PetscCall(problem->Totals(Y, &tot));
  PetscCall(PetscPrintf(problem->comm(), "  step %4" PetscInt_FMT "  t = %.5f  kinetic %.9f  internal %.9f  total %.12f\n",
                        step, (double)t, tot.kinetic, tot.internal, tot.energy()));
  PetscFunctionReturn(0);
}

int main(int argc, char **argv) {
  sphark::PrepareSingletonMpi();
  PetscCall(PetscInitialize(&argc, &argv, nullptr, "Two colliding gas blobs, particles made by the user\n"));

  PetscInt n = 32;
  PetscReal speed = 1, radius = 0.15, energy_tol = 1e-4;
  char snapshot[PETSC_MAX_PATH_LEN] = "blobs.hdf5";
  PetscOptionsBegin(PETSC_COMM_WORLD, nullptr, "Colliding blobs", nullptr);
  PetscCall(PetscOptionsInt("-n", "Particles per side", nullptr, n, &n, nullptr));
  PetscCall(PetscOptionsReal("-speed", "Speed of each blob", nullptr, speed, &speed, nullptr));
  PetscCall(PetscOptionsReal("-radius", "Radius of the blobs", nullptr, radius, &radius, nullptr));
  PetscCall(PetscOptionsReal("-energy_tol", "Fail above this relative change of the total energy", nullptr,
                             energy_tol, &energy_tol, nullptr));
  PetscCall(PetscOptionsString("-snapshot", "Snapshot written at the end", nullptr, snapshot, snapshot,
                               sizeof snapshot, nullptr));
  PetscOptionsEnd();
  PetscCheck(n >= 8, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE, "-n must be at least 8");

  bool ok = false;
  {  // the Problem and PETSc objects end before PetscFinalize
    // The physics: sphark's defaults and any -sph_* option (gamma 5/3, cubic kernel, viscosity).
    sphark::Problem problem;
    PetscCall(problem.SetFromOptions());
    PetscCall(problem.SetPhysicsFromOptions());
    const double gamma = problem.physics().gamma;

    // The particles, filled by hand.
    sphark::HydroInitialState s;
    s.parts.box.dim = 2;
    for (int k = 0; k < 2; ++k) s.parts.box.lo[k] = 0, s.parts.box.len[k] = 1, s.parts.box.periodic[k] = true;
    const double dx = 1.0 / n;
    for (PetscInt i = 0; i < n; ++i)
      for (PetscInt j = 0; j < n; ++j) {
        const double x = (i + 0.5) * dx, y = (j + 0.5) * dx;
        double vx = 0;
        if (std::hypot(x - 0.3, y - 0.5) < radius) vx = speed;
        if (std::hypot(x - 0.7, y - 0.5) < radius) vx = -speed;
        s.parts.x.insert(s.parts.x.end(), {x, y, 0.0});
        s.parts.mass.push_back(dx * dx);
        s.parts.id.push_back(i * n + j);
        s.velocity.insert(s.velocity.end(), {vx, 0.0, 0.0});
        s.energy.push_back(1.0 / (gamma - 1));
      }
    PetscCall(problem.SetParticles(std::move(s), "the colliding blobs"));
    PetscCall(problem.SetUp());
    Vec Y;
    PetscCall(problem.CreateState(&Y));
    sphark::ProblemTotals start;
    PetscCall(problem.Totals(Y, &start));

    // The user's TS and monitor.
    TS ts;
    PetscCall(TSCreate(PETSC_COMM_WORLD, &ts));
    PetscCall(problem.SetUpTS(ts, Y));
    PetscCall(TSSetMaxTime(ts, 0.15));
    PetscCall(TSMonitorSet(ts, EnergyMonitor, &problem, nullptr));
    PetscCall(TSSetFromOptions(ts));
    PetscCall(TSSolve(ts, Y));

    PetscReal t;
    TSType type;
    PetscInt steps;
    PetscCall(TSGetSolveTime(ts, &t));
    PetscCall(TSGetType(ts, &type));
    PetscCall(TSGetStepNumber(ts, &steps));
    PetscCall(problem.WriteSnapshot(snapshot, Y, t, {{"example", "custom_scene"}}));
    sphark::ProblemTotals end;
    PetscCall(problem.Totals(Y, &end));

    // Conservation: mass exactly, momentum to round-off (scale: the blobs' |momentum|), energy to
    // the integration error.
    const double p_scale = start.mass * speed;
    const double dm = std::fabs(end.mass - start.mass) / start.mass;
    const double dp = std::hypot(end.momentum[0] - start.momentum[0], end.momentum[1] - start.momentum[1]) / p_scale;
    const double de = std::fabs(end.energy() - start.energy()) / start.energy();
    PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                          "%" PetscInt_FMT " particles, TS %s: t = %g in %" PetscInt_FMT " steps, wrote %s; kinetic "
                          "energy %.6f -> %.6f; relative changes: mass %.2e, momentum %.2e, energy %.2e\n",
                          problem.size(), type, (double)t, steps, snapshot, start.kinetic, end.kinetic, dm, dp, de));
    ok = dm <= 1e-14 && dp <= 1e-12 && de <= energy_tol && end.kinetic < start.kinetic;
    PetscCall(PetscPrintf(PETSC_COMM_WORLD, "%s: mass, momentum and energy (-energy_tol %g) %s\n",
                          ok ? "PASS" : "FAIL", (double)energy_tol, ok ? "conserved" : "NOT conserved"));
    PetscCall(TSDestroy(&ts));
    PetscCall(VecDestroy(&Y));
  }
  PetscCall(PetscFinalize());
  return ok ? 0 : 1;
}
