// IMEX-MRI (-ts_type mri with implicit physics; include/sphark/multirate.hpp, SetImplicit): the
// hydrodynamics by rate class as the explicit MRI-GARK classes, the heat conduction of every
// particle as the slowest level's implicit part (IMEX-MRI-GARK, Chinomona & Reynolds 2021):
//  * two fixed classes on a smooth conducting flow converge at the coupling's order as the slow
//    step is refined, against single-rate IMEX (ARKStep ARK5(4)8L) at tight tolerance;
//  * classes chosen at every step agree with single-rate IMEX at tight tolerance;
//  * energy: conduction is pairwise antisymmetric, so in a static medium sum m e is kept to the
//    solver tolerance; on the moving gas the energy error is the time error and falls with H;
//  * what cannot work is refused with a message.
#include <gtest/gtest.h>
#include <petscts.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "state_values.hpp"
#include "sphark/multirate.hpp"
#include "sphark/problem.hpp"

using namespace sphark;

using sphark_test::MaxDiff;
using sphark_test::LocalValues;

namespace {

using Options = std::vector<std::pair<std::string, std::string>>;

// 1-D periodic gas on [0, 1): n particles on a lattice, density 1, e = 1 + hot exp(-((x-1/2)/w)^2)
// (hot = 3: c twice the surroundings' in the hot region), velocity a sin(2 pi x); conductivity kappa, no
// artificial viscosity or conductivity (a smooth right-hand side).
struct Flow {
  PetscInt n = 128;
  double amplitude = 0.05, width = 0.08, hot = 3, kappa = 0.01, T = 0.05;
  bool static_medium = false;
  bool frozen_geometry = false;  // -sph_implicit_geometry frozen
  double cfl = -1;  // -1: the default

  HydroOptions Physics() const {
    HydroOptions o;
    o.gamma = 1.4;
    o.av_alpha = 0;
    o.ac_alpha = 0;
    o.conductivity = kappa;
    o.static_medium = static_medium ? PETSC_TRUE : PETSC_FALSE;
    if (cfl > 0) o.cfl = cfl;
    o.implicit_geometry_current = !frozen_geometry;
    return o;
  }

  // Solves to T with the options given; returns the final state, its energy change and the
  // multirate counters. cls (if not empty) fixes the classes at slow step H.
  PetscErrorCode Solve(const Options &opts, const std::vector<int> &cls, double H,
                       std::vector<double> *out, double *dE = nullptr, MultirateStats *st = nullptr,
                       std::vector<double> *energy = nullptr) const {
    PetscFunctionBeginUser;
    HydroInitialState s;
    s.parts.box.dim = 1;
    s.parts.box.lo[0] = 0, s.parts.box.len[0] = 1;
    s.parts.box.periodic[0] = true;
    for (PetscInt a = 0; a < n; ++a) {
      const double x = (a + 0.5) / n;
      s.parts.x.insert(s.parts.x.end(), {x, 0.0, 0.0});
      s.parts.mass.push_back(1.0 / n);
      s.parts.id.push_back(a);
      s.velocity.insert(s.velocity.end(), {amplitude * std::sin(2 * M_PI * x), 0.0, 0.0});
      s.energy.push_back(1 + hot * std::exp(-std::pow((x - 0.5) / width, 2)));
    }
    if (energy) *energy = s.energy;
    Problem problem(PETSC_COMM_SELF);
    PetscCall(problem.SetPhysics(Physics()));
    PetscCall(problem.SetParticles(s));
    PetscCall(problem.SetUp());
    Vec Y;
    TS ts;
    PetscCall(problem.CreateState(&Y));
    PetscCall(TSCreate(PETSC_COMM_SELF, &ts));
    PetscCall(problem.SetUpTS(ts, Y));
    PetscCall(TSSetMaxTime(ts, T));
    for (const auto &o : opts) PetscCall(PetscOptionsSetValue(nullptr, o.first.c_str(), o.second.c_str()));
    const PetscErrorCode ierr = TSSetFromOptions(ts);
    for (const auto &o : opts) PetscCall(PetscOptionsClearValue(nullptr, o.first.c_str()));
    PetscCall(ierr);
    if (!cls.empty()) PetscCall(FixMultirateClasses(ts, cls, H));
    ProblemTotals before, after;
    PetscCall(problem.Totals(Y, &before));
    PetscCall(TSSolve(ts, Y));
    PetscCall(problem.Totals(Y, &after));
    if (dE) *dE = (after.energy() - before.energy()) / before.energy();
    if (st) {
      PetscBool is_mri;
      PetscCall(GetMultirateStats(ts, st, &is_mri));
    }
    const PetscScalar *y;
    PetscInt len;
    PetscCall(VecGetLocalSize(Y, &len));
    PetscCall(VecGetArrayRead(Y, &y));
    out->assign(y, y + len);
    PetscCall(VecRestoreArrayRead(Y, &y));
    PetscCall(TSDestroy(&ts));
    PetscCall(VecDestroy(&Y));
    PetscFunctionReturn(0);
  }

  // The hot particles (e > 2) in class 1, the rest in class 0.
  std::vector<int> HotFast(PetscInt *nfast) const {
    std::vector<int> cls(n);
    *nfast = 0;
    for (PetscInt a = 0; a < n; ++a) {
      const double x = (a + 0.5) / n;
      *nfast += cls[a] = hot * std::exp(-std::pow((x - 0.5) / width, 2)) > 1;
    }
    return cls;
  }
};

const Options kReference = {{"-ts_type", "arkode"}, {"-arkode_ark_table", "ARK548L2SA"},
                            {"-ts_rtol", "1e-12"}, {"-ts_atol", "1e-12"}};

}  // namespace

TEST(ImexMri, TwoFixedClassesConvergeAtTheCouplingsOrder) {
  const Flow run;
  PetscInt nfast;
  const std::vector<int> cls = run.HotFast(&nfast);
  ASSERT_GT(nfast, 10);
  ASSERT_LT(nfast, run.n / 2);
  std::vector<double> reference;
  ASSERT_EQ(run.Solve(kReference, {}, 0, &reference), 0);
  const struct {
    const char *coupling, *fast_table;
    double order;
  } methods[] = {{"ARKODE_IMEX_MRI_GARK3a", "ARKODE_BOGACKI_SHAMPINE_4_2_3", 3},
                 {"ARKODE_IMEX_MRI_GARK3b", "ARKODE_BOGACKI_SHAMPINE_4_2_3", 3},
                 {"ARKODE_IMEX_MRI_GARK4", "ARKODE_ZONNEVELD_5_3_4", 4}};
  for (const auto &m : methods) {
    std::vector<double> err;
    for (int k = 0; k < 4; ++k) {
      const double H = run.T / (8 << k);
      std::vector<double> y;
      MultirateStats st;
      ASSERT_EQ(run.Solve({{"-ts_type", "mri"}, {"-mr_imex_coupling", m.coupling},
                           {"-mr_fast_table", m.fast_table}, {"-ts_rtol", "1e-12"},
                           {"-ts_atol", "1e-12"}},
                          cls, H, &y, nullptr, &st),
                0);
      EXPECT_EQ(st.slow_steps, 8 << k);
      EXPECT_GT(st.fast_steps, st.slow_steps) << "two classes in use";
      EXPECT_GT(st.implicit_evals, 0);
      err.push_back(MaxDiff(y, reference));
      std::printf("%s + %s: H = T/%d  error %.3e  (%lld implicit evaluations, %lld Newton, "
                  "%lld Krylov iterations)\n", m.coupling, m.fast_table, 8 << k, err.back(),
                  (long long)st.implicit_evals, (long long)st.newton_iters,
                  (long long)st.krylov_iters);
    }
    for (size_t k = 0; k + 1 < err.size(); ++k) {
      const double order = std::log2(err[k] / err[k + 1]);
      std::printf("%s: H = T/%d -> T/%d  observed order %.2f\n", m.coupling, 8 << k, 16 << k, order);
      EXPECT_GT(order, m.order - 0.3) << m.coupling;
      if (k + 2 == err.size()) EXPECT_LT(order, m.order + 0.5) << m.coupling;
    }
  }
}


// Classes chosen at every slow step from the stable steps (a hot bump with c 5.6 times the
// surroundings') agree with single-rate IMEX at tight tolerance, to the method's error at that
// slow step. The Newton solves of the IMEX-MRI stages run at 1e-8: at 1e-10 they fail to
// converge on this flow (e up to 31), and a fixed slow step cannot be retried shorter.
TEST(ImexMri, ChosenClassesAgreeWithSingleRateImex) {
  Flow run;  // the explicit test's flow (tests/test_multirate.cpp), conducting
  run.hot = 30;
  run.width = 0.04;
  run.T = 0.01;
  run.kappa = 0.05;
  std::vector<double> reference;  // e up to 31: rtol 1e-12 is at the h solve's noise, 1e-10 is not
  Options ref = kReference;
  ref[2].second = ref[3].second = "1e-10";
  ASSERT_EQ(run.Solve(ref, {}, 0, &reference), 0);
  double diff[2];
  const double cfl[2] = {0.3, 0.075};
  for (int k = 0; k < 2; ++k) {
    Flow r = run;
    r.cfl = cfl[k];
    std::vector<double> y;
    MultirateStats st;
    ASSERT_EQ(r.Solve({{"-ts_type", "mri"}, {"-ts_rtol", "1e-8"}, {"-ts_atol", "1e-8"}}, {}, 0,
                      &y, nullptr, &st),
              0);
    diff[k] = MaxDiff(y, reference);
    std::printf("CFL %.3f: %lld slow steps, %lld fast steps, mean fast class %.1f; max |y - y_IMEX| "
                "%.3e\n", cfl[k], (long long)st.slow_steps, (long long)st.fast_steps,
                st.slow_steps ? (double)st.fast_particle_steps / st.slow_steps : 0.0, diff[k]);
    EXPECT_GT(st.fast_particle_steps, 0) << "two classes were used";
  }
  EXPECT_LT(diff[0], 5e-3);
  EXPECT_LT(diff[1], 1e-4);
  // A quarter of the steps: the difference falls at about the third order (4^3 = 64).
  EXPECT_GT(diff[0] / diff[1], 30.0);
}

// Conduction is pairwise antisymmetric (sum_a m_a de_a/dt = 0 for F_I). In a static medium
// (-sph_static: F_I alone moves e) with two fixed classes the total energy is kept to the
// implicit solves' tolerance; on the moving gas the energy error is the time error of the
// step and falls with H at the coupling's order.
TEST(ImexMri, ConductionKeepsTheEnergy) {
  {
    Flow run;
    run.static_medium = true;
    run.kappa = 0.05;  // diffusion number chi H / h^2 of about 4 at H = T/8
    PetscInt nfast;
    const std::vector<int> cls = run.HotFast(&nfast);
    std::vector<double> y, e0;
    double dE;
    MultirateStats st;
    ASSERT_EQ(run.Solve({{"-ts_type", "mri"}}, cls, run.T / 8, &y, &dE, &st, &e0), 0);
    double spread = 0;  // how far conduction moved e
    for (PetscInt a = 0; a < run.n; ++a) spread = std::max(spread, std::fabs(y[a * 3 + 2] - e0[a]));
    std::printf("static medium, kappa %.2f, 8 slow steps: |dE/E| = %.2e, max |e - e0| = %.3f, "
                "%lld Newton and %lld Krylov iterations\n", run.kappa, std::fabs(dE), spread,
                (long long)st.newton_iters, (long long)st.krylov_iters);
    EXPECT_GT(spread, 0.1) << "conduction acted";
    EXPECT_LT(std::fabs(dE), 1e-12);
  }
  const Flow run;
  PetscInt nfast;
  const std::vector<int> cls = run.HotFast(&nfast);
  double dE[3];
  for (int k = 0; k < 3; ++k) {
    std::vector<double> y;
    ASSERT_EQ(run.Solve({{"-ts_type", "mri"}, {"-ts_rtol", "1e-12"}, {"-ts_atol", "1e-12"}}, cls,
                        run.T / (8 << k), &y, &dE[k]),
              0);
    std::printf("moving gas, H = T/%d: |dE/E| = %.3e\n", 8 << k, std::fabs(dE[k]));
  }
  EXPECT_LT(std::fabs(dE[2]), 1e-6);
  EXPECT_GT(std::log2(std::fabs(dE[1] / dE[2])), 2.5) << "the energy error is the time error";
}

// What IMEX-MRI cannot do is refused with a message, not run wrongly.
TEST(ImexMri, RefusesWhatCannotWork) {
  const Flow run;
  std::vector<double> y;
  // The frozen geometry needs a full explicit evaluation per stage, which F on classes never makes.
  Flow frozen = run;
  frozen.frozen_geometry = true;
  EXPECT_NE(frozen.Solve({{"-ts_type", "mri"}}, {}, 0, &y), 0);
  // Couplings without both an explicit and an implicit part.
  EXPECT_NE(run.Solve({{"-ts_type", "mri"}, {"-mr_imex_coupling", "ARKODE_MRI_GARK_ERK33a"}}, {}, 0, &y), 0);
  EXPECT_NE(run.Solve({{"-ts_type", "mri"}, {"-mr_imex_coupling", "ARKODE_MRI_GARK_IRK21a"}}, {}, 0, &y), 0);
  EXPECT_NE(run.Solve({{"-ts_type", "mri"}, {"-mr_imex_coupling", "NO_SUCH_TABLE"}}, {}, 0, &y), 0);
  // MRIStep 6.4.1 has no setting for the nonlinear convergence failures.
  EXPECT_NE(run.Solve({{"-ts_type", "mri"}, {"-arkode_max_conv_fails", "3"}}, {}, 0, &y), 0);
  // And the same run without them works.
  EXPECT_EQ(run.Solve({{"-ts_type", "mri"}}, {}, 0, &y), 0);
}
