// Multirate integration by rate class (include/sphark/multirate.hpp):
//  * two fixed classes on a smooth flow (a gas with a hot region, no dissipation) converge at
//    the MRI-GARK method's order as the slow step is refined, and the classes chosen at every
//    step from the stable steps agree with a single-rate ERK run at tight tolerance;
//  * the limiter: a cold particle ahead of a shock is in the fast class before the shock's
//    signal reaches it; energy and momentum are conserved to the stated bounds.
#include <arkode/arkode_erkstep.h>
#include <gtest/gtest.h>
#include <nvector/nvector_petsc.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>
#include <vector>

#include "state_values.hpp"
#include "sphark/active_physics.hpp"
#include "sphark/hydro.hpp"
#include "sphark/integrators.hpp"
#include "sphark/multirate.hpp"
#include "sphark/timebins.hpp"

using namespace sphark;

using sphark_test::MaxDiff;
using sphark_test::LocalValues;

namespace {

MPI_Comm self_comm = MPI_COMM_SELF;

// 1-D periodic gas on [0, 1): a lattice of n particles, density 1, e = 1 + hot exp(-((x-1/2)/w)^2)
// (hot = 3: c twice as large in the hot region), a small velocity wave.
struct Gas {
  Box box;
  StateLayout layout;
  std::vector<double> mass, y;
  Gas(PetscInt n, double amplitude, double width, double hot = 3) {
    box.dim = 1;
    box.lo[0] = 0;
    box.len[0] = 1;
    box.periodic[0] = true;
    layout = StateLayout::Make(1, false, true);
    mass.assign(n, 1.0 / n);
    y.assign(n * layout.bs, 0);
    for (PetscInt a = 0; a < n; ++a) {
      const double x = (a + 0.5) / n;
      double *ya = &y[a * layout.bs];
      ya[layout.r] = x;
      ya[layout.v] = amplitude * std::sin(2 * M_PI * x);
      ya[layout.e] = 1 + hot * std::exp(-std::pow((x - 0.5) / width, 2));
    }
  }
};

HydroOptions Smooth() {
  HydroOptions o;
  o.gamma = 1.4;
  o.av_alpha = 0;  // no dissipation: the right-hand side is smooth in y
  o.ac_alpha = 0;
  return o;
}

Vec MakeVec(const std::vector<double> &y) {
  Vec v;
  VecCreateSeq(PETSC_COMM_SELF, (PetscInt)y.size(), &v);
  double *p;
  VecGetArray(v, &p);
  std::copy(y.begin(), y.end(), p);
  VecRestoreArray(v, &p);
  return v;
}

int FullRhs(realtype, N_Vector y, N_Vector f, void *ctx) {
  const double *py;
  double *pf;
  VecGetArrayRead(N_VGetVector_Petsc(y), &py);
  VecGetArray(N_VGetVector_Petsc(f), &pf);
  const PetscErrorCode ierr = static_cast<Hydro *>(ctx)->Rhs(py, pf);
  VecRestoreArrayRead(N_VGetVector_Petsc(y), &py);
  VecRestoreArray(N_VGetVector_Petsc(f), &pf);
  return ierr ? -1 : 0;
}

// Single rate: ERKStep, Dormand-Prince 5(4), rtol = atol = tol, to t.
std::vector<double> SingleRate(const Gas &g, const HydroOptions &o, double t, double tol) {
  Hydro hydro;
  EXPECT_EQ(hydro.Setup(o, g.box, g.mass, g.layout), 0);
  Vec v = MakeVec(g.y);
  SUNContext ctx;
  SUNContext_Create(&self_comm, &ctx);
  N_Vector y = N_VMake_Petsc(v, ctx);
  void *mem = ERKStepCreate(FullRhs, 0.0, y, ctx);
  ERKStepSetUserData(mem, &hydro);
  ERKStepSetTableName(mem, "ARKODE_DORMAND_PRINCE_7_4_5");
  ERKStepSStolerances(mem, tol, tol);
  ERKStepSetMaxNumSteps(mem, 1000000);
  ERKStepSetStopTime(mem, t);
  realtype tret;
  EXPECT_GE(ERKStepEvolve(mem, t, y, &tret, ARK_NORMAL), 0);
  ERKStepFree(&mem);
  N_VDestroy(y);
  SUNContext_Free(&ctx);
  std::vector<double> out = LocalValues(v);
  VecDestroy(&v);
  return out;
}

}  // namespace

TEST(Multirate, TwoClassesConvergeAtTheCouplingsOrder) {
  const Gas g(128, 0.05, 0.08);
  const double T = 0.05;
  const std::vector<double> reference = SingleRate(g, Smooth(), T, 1e-13);
  // The hot particles (e > 2) in the fast class, for every H.
  std::vector<char> fast(g.mass.size());
  PetscInt nfast = 0;
  for (size_t a = 0; a < fast.size(); ++a) nfast += fast[a] = g.y[a * g.layout.bs + g.layout.e] > 2;
  ASSERT_GT(nfast, 10);
  ASSERT_LT(nfast, (PetscInt)fast.size() / 2);
  const struct {
    const char *coupling, *fast_table;
    double order;
    int refinements;
  } methods[] = {{"ARKODE_MRI_GARK_ERK33a", "ARKODE_BOGACKI_SHAMPINE_4_2_3", 3, 4},
                 {"ARKODE_MRI_GARK_ERK45a", "ARKODE_ZONNEVELD_5_3_4", 4, 4}};
  for (const auto &m : methods) {
    std::vector<double> err;
    for (int k = 0; k < m.refinements; ++k) {
      const double H = T / (8 << k);
      Hydro hydro;
      ASSERT_EQ(hydro.Setup(Smooth(), g.box, g.mass, g.layout), 0);
      Vec v = MakeVec(g.y);
      MultirateOptions mo;
      mo.levels = 2;
      std::snprintf(mo.coupling, sizeof(mo.coupling), "%s", m.coupling);
      std::snprintf(mo.fast_table, sizeof(mo.fast_table), "%s", m.fast_table);
      MultirateMRI mri;
      ASSERT_EQ(mri.Setup(&hydro, mo, v, 0.0), 0);
      mri.FixClasses(fast, H);
      ASSERT_EQ(mri.Evolve(T), 0);
      EXPECT_NEAR(mri.time(), T, 1e-14);
      EXPECT_EQ(mri.stats().slow_steps, 8 << k);
      std::printf("  H = T/%d: %lld fast steps, %lld slow and %lld fast evaluations\n", 8 << k,
                  (long long)mri.stats().fast_steps, (long long)mri.stats().slow_evals,
                  (long long)mri.stats().fast_evals);
      err.push_back(MaxDiff(LocalValues(v), reference));
      VecDestroy(&v);
    }
    // Every refinement gains at least the order (the coarsest may gain more, before the
    // asymptotic range); the finest two are within 0.3 of it.
    for (size_t k = 0; k + 1 < err.size(); ++k) {
      const double order = std::log2(err[k] / err[k + 1]);
      std::printf("%s + %s: H = T/%d  error %.3e  observed order %.2f\n", m.coupling,
                  m.fast_table, 8 << k, err[k], order);
      EXPECT_GT(order, m.order - 0.3) << m.coupling;
      if (k + 2 == err.size()) EXPECT_LT(order, m.order + 0.3) << m.coupling;
    }
  }
}

// Classes chosen at every slow step from the stable steps (a hot bump with c 5.6 times the
// surroundings', levels <= 2) agree with single-rate DP5 at rtol = atol = 1e-13, to the method's
// error at that slow step.
TEST(Multirate, ChosenClassesAgreeWithSingleRate) {
  const Gas g(128, 0.05, 0.04, 30);
  const double T = 0.01;
  const std::vector<double> reference = SingleRate(g, Smooth(), T, 1e-13);
  std::vector<double> diffs;
  for (const double cfl : {0.3, 0.075}) {
    HydroOptions o = Smooth();
    o.cfl = cfl;
    Hydro hydro;
    ASSERT_EQ(hydro.Setup(o, g.box, g.mass, g.layout), 0);
    Vec v = MakeVec(g.y);
    MultirateOptions mo;
    MultirateMRI mri;
    ASSERT_EQ(mri.Setup(&hydro, mo, v, 0.0), 0);
    ASSERT_EQ(mri.Evolve(T), 0);
    const double nfast = (double)mri.stats().fast_particle_steps / mri.stats().slow_steps;
    const double diff = MaxDiff(LocalValues(v), reference);
    std::printf("cfl %.3f: %lld slow steps, on average %.1f of %d fast, %lld redone, "
                "difference from single rate %.3e\n",
                cfl, (long long)mri.stats().slow_steps, nfast, (int)g.mass.size(),
                (long long)mri.stats().redone, diff);
    EXPECT_GT(nfast, 0);
    EXPECT_LT(nfast, 0.5 * g.mass.size()) << "the cold gas stays slow";
    EXPECT_LT(diff, cfl == 0.3 ? 5e-4 : 1e-5);
    diffs.push_back(diff);
    VecDestroy(&v);
  }
  // A quarter of the steps: the difference falls at about the third order (4^3 = 64).
  EXPECT_GT(diffs[0] / diffs[1], 30.0);
}

// More than two classes: MRIStep levels nested through custom inner steppers, each class the
// slow part for the next faster one. Three fixed classes (cold, warm, hot) converge at the
// coupling's order as the slowest step is refined (each class 4 times faster than the next
// slower one), and every F evaluation computes the rows of its own class only.
TEST(Multirate, NestedClassesConvergeAtTheCouplingsOrder) {
  const Gas g(128, 0.05, 0.12);
  const double T = 0.05;
  const std::vector<double> reference = SingleRate(g, Smooth(), T, 1e-13);
  std::vector<int> cls(g.mass.size());
  PetscInt count[3] = {0, 0, 0};
  for (size_t a = 0; a < cls.size(); ++a) {
    const double e = g.y[a * g.layout.bs + g.layout.e];
    ++count[cls[a] = e > 3 ? 2 : e > 1.5 ? 1 : 0];
  }
  ASSERT_GT(count[1], 10);
  ASSERT_GT(count[2], 10);
  ASSERT_GT(count[0], count[1] + count[2]);
  const struct {
    const char *coupling, *fast_table;
    double order;
    int refinements;
  } methods[] = {{"ARKODE_MRI_GARK_ERK33a", "ARKODE_BOGACKI_SHAMPINE_4_2_3", 3, 3},
                 {"ARKODE_MRI_GARK_ERK45a", "ARKODE_ZONNEVELD_5_3_4", 4, 4}};
  for (const auto &m : methods) {
    std::vector<double> err;
    for (int k = 0; k < m.refinements; ++k) {
      const double H = T / (8 << k);
      Hydro hydro;
      ASSERT_EQ(hydro.Setup(Smooth(), g.box, g.mass, g.layout), 0);
      Vec v = MakeVec(g.y);
      MultirateOptions mo;
      mo.classes = 3;
      mo.levels = 2;
      std::snprintf(mo.coupling, sizeof(mo.coupling), "%s", m.coupling);
      std::snprintf(mo.fast_table, sizeof(mo.fast_table), "%s", m.fast_table);
      MultirateMRI mri;
      ASSERT_EQ(mri.Setup(&hydro, mo, v, 0.0), 0);
      mri.FixClasses(cls, H);
      ASSERT_EQ(mri.Evolve(T), 0);
      EXPECT_NEAR(mri.time(), T, 1e-14);
      const MultirateStats &st = mri.stats();
      EXPECT_EQ(mri.classes_in_use(), 3);
      EXPECT_EQ(st.slow_steps, 8 << k);
      // No class steps longer than its step H / 4^c: over T at least T / (H / 4^c) steps.
      EXPECT_GE(st.class_steps[1], 4 * st.class_steps[0]);
      EXPECT_GE(st.class_steps[2], 16 * st.class_steps[0]);
      // Cost: every evaluation of a class computes that class's rows and no others (the inner
      // steppers' full right-hand sides aside, counted apart).
      std::int64_t rows = 0;
      for (int d = 0; d < 3; ++d) rows += st.class_evals[d] * count[d];
      EXPECT_EQ(st.particle_updates, rows + st.full_rhs_rows);
      EXPECT_LT(st.full_rhs_rows, rows / 5);
      std::printf("  H = T/%d: steps per class %lld %lld %lld, evaluations %lld %lld %lld, "
                  "particle updates %lld (%lld in full right-hand sides)\n",
                  8 << k, (long long)st.class_steps[0], (long long)st.class_steps[1],
                  (long long)st.class_steps[2], (long long)st.class_evals[0],
                  (long long)st.class_evals[1], (long long)st.class_evals[2],
                  (long long)st.particle_updates, (long long)st.full_rhs_rows);
      err.push_back(MaxDiff(LocalValues(v), reference));
      VecDestroy(&v);
    }
    for (size_t k = 0; k + 1 < err.size(); ++k) {
      const double order = std::log2(err[k] / err[k + 1]);
      std::printf("3 classes, %s + %s: H = T/%d  error %.3e  observed order %.2f\n", m.coupling,
                  m.fast_table, 8 << k, err[k], order);
      EXPECT_GT(order, m.order - 0.3) << m.coupling;
      if (k + 2 == err.size()) EXPECT_LT(order, m.order + 0.3) << m.coupling;
    }
  }
}

// Classes chosen at every step, up to four of them (each at most 2 levels faster than the next),
// agree with single-rate DP5 at rtol = atol = 1e-13 to the method's error at that step.
TEST(Multirate, NestedChosenClassesAgreeWithSingleRate) {
  const Gas g(128, 0.05, 0.04, 30);
  const double T = 0.01;
  const std::vector<double> reference = SingleRate(g, Smooth(), T, 1e-13);
  std::vector<double> diffs;
  for (const double cfl : {0.3, 0.075}) {
    HydroOptions o = Smooth();
    o.cfl = cfl;
    Hydro hydro;
    ASSERT_EQ(hydro.Setup(o, g.box, g.mass, g.layout), 0);
    Vec v = MakeVec(g.y);
    MultirateOptions mo;
    mo.classes = 4;
    mo.levels = 1;
    MultirateMRI mri;
    ASSERT_EQ(mri.Setup(&hydro, mo, v, 0.0), 0);
    int most = 0;
    while (mri.time() < T * (1 - 1e-12)) {
      double t;
      ASSERT_EQ(mri.Step(T, &t), 0);
      most = std::max(most, mri.classes_in_use());
    }
    const double diff = MaxDiff(LocalValues(v), reference);
    const MultirateStats &st = mri.stats();
    std::printf("4 classes, cfl %.3f: %lld slow steps, up to %d classes in use, particles per "
                "class per step %.1f %.1f %.1f %.1f, %lld redone, difference from single rate "
                "%.3e\n",
                cfl, (long long)st.slow_steps, most,
                (double)st.class_particles[0] / st.slow_steps,
                (double)st.class_particles[1] / st.slow_steps,
                (double)st.class_particles[2] / st.slow_steps,
                (double)st.class_particles[3] / st.slow_steps, (long long)st.redone, diff);
    EXPECT_GE(most, 3) << "more than two classes were used";
    EXPECT_LT(diff, cfl == 0.3 ? 5e-4 : 1e-5);
    diffs.push_back(diff);
    VecDestroy(&v);
  }
  EXPECT_GT(diffs[0] / diffs[1], 30.0);
}

namespace {

// 1-D periodic box [0, 1), n particles: a hot slab (e = 1, and 0.5 at x < 0.03 so that nothing
// is symmetric) at x < 0.1 in cold gas (e = 1e-4): a blast runs into the cold gas.
Gas Blast(PetscInt n) {
  Gas g(n, 0, 1);
  for (PetscInt a = 0; a < n; ++a) {
    const double x = g.y[a * g.layout.bs + g.layout.r];
    g.y[a * g.layout.bs + g.layout.e] = x < 0.03 ? 0.5 : x < 0.1 ? 1.0 : 1e-4;  // asymmetric
  }
  return g;
}

double Energy(const Gas &g, const std::vector<double> &y) {
  double e = 0;
  for (size_t a = 0; a < g.mass.size(); ++a) {
    const double *ya = &y[a * g.layout.bs];
    e += g.mass[a] * (0.5 * ya[g.layout.v] * ya[g.layout.v] + ya[g.layout.e]);
  }
  return e;
}

double Momentum(const Gas &g, const std::vector<double> &y) {
  double p = 0;
  for (size_t a = 0; a < g.mass.size(); ++a) p += g.mass[a] * y[a * g.layout.bs + g.layout.v];
  return p;
}

}  // namespace

TEST(Multirate, LimiterWakesColdGasBeforeTheShock) {
  const PetscInt n = 400;
  const Gas g = Blast(n);
  HydroOptions o;
  o.gamma = 1.4;
  // A cold particle well ahead of the blast: the step it takes in the step where the shock's
  // signal reaches it (its energy doubles), against its stable step at that step's end.
  const PetscInt watch = (PetscInt)(0.2 * n);
  const double e0 = g.y[watch * g.layout.bs + g.layout.e];
  double excess[3];
  // Two classes with and without the limiter and the wake-up, then four nested classes (each
  // at most 2^2 faster than the next) with both.
  for (int run = 0; run < 3; ++run) {
    const int with = run != 1;
    Hydro hydro;
    ASSERT_EQ(hydro.Setup(o, g.box, g.mass, g.layout), 0);
    Vec v = MakeVec(g.y);
    MultirateOptions mo;
    mo.classes = run == 2 ? 4 : 2;
    mo.levels = run == 2 ? 2 : 4;
    mo.limiter = with ? 2 : 100;
    mo.wake_safety = with ? 0.5 : 1e-9;  // without: never taken again
    MultirateMRI mri;
    ASSERT_EQ(mri.Setup(&hydro, mo, v, 0.0), 0);
    double t_arrival = -1, worst_all = 0;
    excess[run] = 0;
    while (t_arrival < 0 && mri.time() < 1) {
      double t;
      ASSERT_EQ(mri.Step(1, &t), 0);
      // Steps taken over stable steps at the end, the watched particle and all.
      for (PetscInt a = 0; a < n; ++a)
        worst_all = std::max(worst_all, mri.particle_step(a) / mri.stable_steps()[a]);
      excess[run] = std::max(excess[run], mri.particle_step(watch) / mri.stable_steps()[watch]);
      if (LocalValues(v)[watch * g.layout.bs + g.layout.e] > 2 * e0) t_arrival = t;
    }
    const std::vector<double> y = LocalValues(v);
    double p_scale = 0;  // sum_a m_a |v_a|
    for (PetscInt a = 0; a < n; ++a) p_scale += g.mass[a] * std::fabs(y[a * g.layout.bs + g.layout.v]);
    const double dE = Energy(g, y) / Energy(g, g.y) - 1, dp = Momentum(g, y) / p_scale;
    std::printf("%s: shock at the watched particle at t = %.4f; its step / stable step at most "
                "%.2f (all particles %.2f); %lld slow steps, %lld redone (%lld woken); "
                "dE/E = %.2e, momentum / sum m|v| %.2e\n",
                run == 2 ? "4 classes, limiter and wake-up" : with ? "limiter and wake-up" : "neither",
                t_arrival, excess[run], worst_all,
                (long long)mri.stats().slow_steps, (long long)mri.stats().redone,
                (long long)mri.stats().woken, dE, dp);
    ASSERT_GT(t_arrival, 0) << "the shock must reach the watched particle";
    if (with) {
      EXPECT_LE(excess[run], 1 / mo.wake_safety) << "the watched particle was woken in time";
      EXPECT_LE(worst_all, 1 / mo.wake_safety) << "every particle was woken in time";
      EXPECT_LT(std::fabs(dE), 1e-4);
      // Not to round-off: the fast rows see pair forces at stages the slow rows never see.
      EXPECT_LT(std::fabs(dp), 5e-5);
    } else {
      // The test can fail: without either, particles run far beyond their stable steps.
      EXPECT_GT(worst_all, 10.0);
      EXPECT_GT(std::fabs(dE), 1e-3);
    }
    VecDestroy(&v);
  }
}

// The TS type "mri" takes the same slow steps as MultirateMRI itself, lands on the end time, and
// reports its counters; without the physics it refuses to step.
TEST(Multirate, TSTypeMriStepsLikeTheLibrary) {
  ASSERT_EQ(RegisterTSTypes(), 0);
  const PetscInt n = 200;
  const Gas g = Blast(n);
  HydroOptions o;
  o.gamma = 1.4;
  const double T = 0.05;
  Hydro h1, h2;
  ASSERT_EQ(h1.Setup(o, g.box, g.mass, g.layout), 0);
  ASSERT_EQ(h2.Setup(o, g.box, g.mass, g.layout), 0);
  Vec v1 = MakeVec(g.y), v2 = MakeVec(g.y);
  MultirateOptions mo;
  mo.levels = 3;
  MultirateMRI mri;
  ASSERT_EQ(mri.Setup(&h1, mo, v1, 0.0), 0);
  ASSERT_EQ(mri.Evolve(T), 0);
  TS ts;
  ASSERT_EQ(TSCreate(PETSC_COMM_SELF, &ts), 0);
  ASSERT_EQ(TSSetType(ts, "mri"), 0);
  ASSERT_EQ(TSSetMaxTime(ts, T), 0);
  ASSERT_EQ(TSSetMaxSteps(ts, 100000), 0);
  ASSERT_EQ(PetscOptionsSetValue(nullptr, "-mr_levels", "3"), 0);
  ASSERT_EQ(TSSetFromOptions(ts), 0);
  ASSERT_EQ(PetscOptionsClearValue(nullptr, "-mr_levels"), 0);
  ASSERT_NE(TSSolve(ts, v2), 0) << "no physics given: an error, not a crash";
  ASSERT_EQ(SetMultirateHydro(ts, &h2), 0);
  ASSERT_EQ(TSSetTime(ts, 0.0), 0);
  ASSERT_EQ(TSSetStepNumber(ts, 0), 0);
  ASSERT_EQ(TSSolve(ts, v2), 0);
  PetscReal t;
  PetscInt steps;
  ASSERT_EQ(TSGetTime(ts, &t), 0);
  ASSERT_EQ(TSGetStepNumber(ts, &steps), 0);
  EXPECT_EQ(t, T);
  EXPECT_EQ(steps, mri.stats().slow_steps);
  EXPECT_EQ(LocalValues(v1), LocalValues(v2)) << "the same steps, bit for bit";
  MultirateStats st;
  PetscBool is_mri;
  ASSERT_EQ(GetMultirateStats(ts, &st, &is_mri), 0);
  EXPECT_TRUE(is_mri);
  EXPECT_EQ(st.particle_updates, mri.stats().particle_updates);
  EXPECT_GT(mri.stats().fast_particle_steps, 0) << "two classes were used";
  TSDestroy(&ts);
  VecDestroy(&v1);
  VecDestroy(&v2);
}

// The time-bin KDK baseline (include/sphark/timebins.hpp): a second-order leapfrog on a smooth
// flow (halving -sph_cfl moves every particle one bin down: the steps halve exactly), and on the
// blast the limiter with the wake-up keeps the energy error small where without them it is not.
TEST(TimeBins, KdkIsSecondOrderOnASmoothFlow) {
  const Gas g(128, 0.05, 0.08);
  const double T = 0.05;
  const std::vector<double> reference = SingleRate(g, Smooth(), T, 1e-13);
  std::vector<double> err;
  for (const double cfl : {0.2, 0.1, 0.05}) {
    HydroOptions o = Smooth();
    o.cfl = cfl;
    Hydro hydro;
    ASSERT_EQ(hydro.Setup(o, g.box, g.mass, g.layout), 0);
    Vec v = MakeVec(g.y);
    TimeBinKDK kdk;
    ASSERT_EQ(kdk.Setup(&hydro, TimeBinOptions(), v, 0.0, T), 0);
    double t = 0;
    while (!kdk.done()) ASSERT_EQ(kdk.Step(&t), 0);
    EXPECT_NEAR(t, T, 1e-14);
    err.push_back(MaxDiff(LocalValues(v), reference));
    std::printf("KDK cfl %.2f: %lld ticks, %lld particle updates, error %.3e\n", cfl,
                (long long)kdk.stats().ticks, (long long)kdk.stats().particle_updates, err.back());
    VecDestroy(&v);
  }
  for (size_t k = 0; k + 1 < err.size(); ++k) {
    const double order = std::log2(err[k] / err[k + 1]);
    std::printf("  observed order %.2f\n", order);
    EXPECT_GT(order, 1.7);
    EXPECT_LT(order, 2.5);
  }
}

TEST(TimeBins, LimiterAndWakeUpKeepTheBlastsEnergy) {
  const PetscInt n = 400;
  const Gas g = Blast(n);
  HydroOptions o;
  o.gamma = 1.4;
  const double T = 0.2;
  double dE[2];
  std::int64_t updates[2], ticks[2];
  for (int with = 1; with >= 0; --with) {
    Hydro hydro;
    ASSERT_EQ(hydro.Setup(o, g.box, g.mass, g.layout), 0);
    Vec v = MakeVec(g.y);
    TimeBinOptions to;
    to.limiter = with ? 2 : 100;
    to.wake = with ? PETSC_TRUE : PETSC_FALSE;
    TimeBinKDK kdk;
    ASSERT_EQ(kdk.Setup(&hydro, to, v, 0.0, T), 0);
    double t = 0;
    while (!kdk.done()) ASSERT_EQ(kdk.Step(&t), 0);
    const std::vector<double> y = LocalValues(v);
    dE[with] = Energy(g, y) / Energy(g, g.y) - 1;
    updates[with] = kdk.stats().particle_updates;
    ticks[with] = kdk.stats().ticks;
    std::printf("KDK blast %s: %lld ticks, %lld particle updates (%.1f%% of every particle at "
                "every tick), %lld wake-ups, dE/E = %.2e\n",
                with ? "limiter and wake-up" : "neither", (long long)ticks[with],
                (long long)updates[with], 100.0 * updates[with] / ((double)ticks[with] * n),
                (long long)kdk.stats().woken, dE[with]);
    VecDestroy(&v);
  }
  // The stated bound at -sph_cfl 0.3 (measured 1.5e-3 with the fine start, 1.8e-3 before it;
  // SWIFT's on Sedov 3-D: 2.2e-3); without the limiter and the wake-up it is 0.55, SWIFT's +45%.
  EXPECT_LT(std::fabs(dE[1]), 3e-3);
  EXPECT_GT(std::fabs(dE[0]), 30 * std::fabs(dE[1])) << "without them the energy goes wrong";
  EXPECT_LT(updates[1], 0.5 * ticks[1] * n) << "individual steps: most particles sleep";
}

// The limiter's fixed point: after every tick no due particle is more than delta levels slower
// than a pair partner (r_ab < max(h_a, h_b)) at the levels as they stand, however long the
// chain of raises that gets there (the partners of a raised particle are asked again even when
// an earlier sweep left them alone). Wake-ups off, so nothing moves a level after the limiter.
TEST(TimeBins, LimiterReachesItsFixedPointOverThePairs) {
  const PetscInt n = 400;
  const Gas g = Blast(n);
  HydroOptions o;
  o.gamma = 1.4;
  Hydro hydro;
  ASSERT_EQ(hydro.Setup(o, g.box, g.mass, g.layout), 0);
  Vec v = MakeVec(g.y);
  TimeBinOptions to;
  to.limiter = 1;
  to.wake = PETSC_FALSE;
  to.fine_start = PETSC_FALSE;
  TimeBinKDK kdk;
  ASSERT_EQ(kdk.Setup(&hydro, to, v, 0.0, 0.05), 0);
  double t = 0;
  std::int64_t checked = 0, limited = 0;
  while (!kdk.done()) {
    ASSERT_EQ(kdk.Step(&t), 0);
    if (kdk.done()) break;
    const std::vector<int> &level = kdk.levels();
    for (PetscInt a : kdk.last_active()) {
      int most = INT_MIN;
      ForEachPartner(hydro, a, [&](PetscInt b) { most = std::max(most, level[b]); });
      ASSERT_GE(level[a], most - (int)to.limiter) << "particle " << a << " at t = " << t;
      ++checked;
      limited += most - (int)to.limiter == level[a];
    }
  }
  std::printf("limiter: %lld due particles checked, %lld at the limit\n", (long long)checked, (long long)limited);
  EXPECT_GT(limited, 0) << "the limiter should bind somewhere";
  VecDestroy(&v);
}
