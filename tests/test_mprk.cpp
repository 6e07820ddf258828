// -ts_type mprk: PETSc's TSMPRK on sphark's two rate classes (src/problem/problem_mprk.cpp):
//  * two fixed classes on a smooth flow converge at the method's order as the step is refined
//    (against single-rate Dormand-Prince 5 at tight tolerance);
//  * classes from the stable steps agree with single rate, the difference falling with the step;
//  * momentum and energy are conserved to the time error (the classes see each other's pair
//    forces at different stages), stated as measured;
//  * what it cannot run is refused with a message.
#include <gtest/gtest.h>
#include <petscts.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "state_values.hpp"
#include "sphark/problem.hpp"

using namespace sphark;

using sphark_test::MaxDiff;
using sphark_test::LocalValues;

namespace {

using Options = std::vector<std::pair<std::string, std::string>>;

// 1-D periodic gas on [0, 1): n particles on a lattice, density 1, e = 1 + hot exp(-((x-1/2)/w)^2),
// velocity a sin(2 pi x); no artificial viscosity or conductivity (a smooth right-hand side).
struct Flow {
  PetscInt n = 128;
  double amplitude = 0.05, width = 0.08, hot = 3, T = 0.05, kappa = 0, center = 0.5;

  struct Result {
    std::vector<double> y;
    double dE = 0, dp = 0;  // relative energy change, |momentum change| / sum m |v|
    ProblemMprkSplit split;
  };

  PetscErrorCode Solve(const Options &opts, const std::vector<int> &cls, Result *r) const {
    PetscFunctionBeginUser;
    HydroInitialState s;
    s.parts.box.dim = 1;
    s.parts.box.lo[0] = 0, s.parts.box.len[0] = 1;
    s.parts.box.periodic[0] = true;
    double mv = 0;
    for (PetscInt a = 0; a < n; ++a) {
      const double x = (a + 0.5) / n, v = amplitude * std::sin(2 * M_PI * x);
      s.parts.x.insert(s.parts.x.end(), {x, 0.0, 0.0});
      s.parts.mass.push_back(1.0 / n);
      s.parts.id.push_back(a);
      s.velocity.insert(s.velocity.end(), {v, 0.0, 0.0});
      s.energy.push_back(1 + hot * std::exp(-std::pow((x - center) / width, 2)));
      mv += std::fabs(v) / n;
    }
    HydroOptions o;
    o.gamma = 1.4;
    o.av_alpha = 0;
    o.ac_alpha = 0;
    o.conductivity = kappa;
    Problem problem(PETSC_COMM_SELF);
    PetscCall(problem.SetPhysics(o));
    PetscCall(problem.SetParticles(s));
    PetscCall(problem.SetUp());
    if (!cls.empty()) PetscCall(problem.SetMprkClasses(cls));
    Vec Y;
    TS ts;
    PetscCall(problem.CreateState(&Y));
    PetscCall(TSCreate(PETSC_COMM_SELF, &ts));
    PetscCall(problem.SetUpTS(ts, Y));
    PetscCall(TSSetMaxTime(ts, T));
    for (const auto &op : opts) PetscCall(PetscOptionsSetValue(nullptr, op.first.c_str(), op.second.c_str()));
    PetscErrorCode ierr = TSSetFromOptions(ts);
    ProblemTotals before, after;
    if (!ierr) ierr = problem.Totals(Y, &before);
    if (!ierr) ierr = TSSolve(ts, Y);
    for (const auto &op : opts) PetscCall(PetscOptionsClearValue(nullptr, op.first.c_str()));
    PetscCall(ierr);
    PetscCall(problem.Totals(Y, &after));
    r->dE = (after.energy() - before.energy()) / before.energy();
    r->dp = std::fabs(after.momentum[0] - before.momentum[0]) / mv;
    r->split = problem.mprk_split();
    const PetscScalar *y;
    PetscInt len;
    PetscCall(VecGetLocalSize(Y, &len));
    PetscCall(VecGetArrayRead(Y, &y));
    r->y.assign(y, y + len);
    PetscCall(VecRestoreArrayRead(Y, &y));
    PetscCall(TSDestroy(&ts));
    PetscCall(VecDestroy(&Y));
    PetscFunctionReturn(0);
  }

  std::vector<int> HotFast(PetscInt *nfast) const {
    std::vector<int> cls(n);
    *nfast = 0;
    for (PetscInt a = 0; a < n; ++a) {
      const double x = (a + 0.5) / n;
      *nfast += cls[a] = hot * std::exp(-std::pow((x - center) / width, 2)) > 1;
    }
    return cls;
  }
};

const Options kReference = {{"-ts_type", "arkode"}, {"-arkode_erk_table", "ARKODE_DORMAND_PRINCE_7_4_5"},
                            {"-ts_rtol", "1e-13"}, {"-ts_atol", "1e-13"}};

}  // namespace

TEST(Mprk, TwoFixedClassesConvergeAtTheMethodsOrder) {
  const Flow flow;
  PetscInt nfast;
  const std::vector<int> cls = flow.HotFast(&nfast);
  ASSERT_GT(nfast, 10);
  Flow::Result ref;
  ASSERT_EQ(flow.Solve(kReference, {}, &ref), 0);
  const struct {
    const char *type;
    double order;
  } methods[] = {{"2a22", 2}, {"2a32", 2}, {"p2", 2}, {"p3", 3}};
  for (const auto &m : methods) {
    std::vector<double> err;
    for (int k = 0; k < 3; ++k) {
      Flow::Result r;
      char dt[32];
      std::snprintf(dt, sizeof(dt), "%.17g", flow.T / (32 << k));
      ASSERT_EQ(flow.Solve({{"-ts_type", "mprk"}, {"-ts_mprk_type", m.type}, {"-ts_dt", dt}}, cls, &r), 0)
          << m.type;
      EXPECT_EQ(r.split.fast, nfast);
      EXPECT_GT(r.split.slow, 0) << "a slow region outside the buffer";
      err.push_back(MaxDiff(r.y, ref.y));
      std::printf("mprk %s: dt = T/%d  error %.3e  (%" PetscInt_FMT " slow, %" PetscInt_FMT
                  " buffer, %" PetscInt_FMT " fast; %lld particle updates, %.2f x N per step)\n",
                  m.type, 32 << k, err.back(), r.split.slow, r.split.buffer, r.split.fast,
                  (long long)r.split.updates, (double)r.split.updates / flow.n / (32 << k));
    }
    for (size_t k = 0; k + 1 < err.size(); ++k) {
      const double order = std::log2(err[k] / err[k + 1]);
      std::printf("mprk %s: T/%d -> T/%d  observed order %.2f\n", m.type, 32 << k, 64 << k, order);
      EXPECT_GT(order, m.order - 0.3) << m.type;
      EXPECT_LT(order, m.order + 0.5) << m.type;
    }
  }
}

// Classes from the stable steps at the start (the hot bump of the MRI tests, c 5.6 times the
// surroundings'), the step 2 or 3 times the smallest stable step and a quarter of it: the
// difference from single rate falls with the step; momentum and energy are kept to the time
// error (stated bounds, measured).
TEST(Mprk, StableStepClassesAgreeWithSingleRate) {
  Flow flow;
  flow.hot = 30;
  flow.width = 0.04;
  flow.T = 0.01;
  flow.center = 0.4;  // off the velocity wave's symmetry point: the momentum is not 0 by symmetry
  Flow::Result ref;
  ASSERT_EQ(flow.Solve(kReference, {}, &ref), 0);
  for (const char *type : {"2a22", "p3"}) {
    double diff[2];
    double dt0 = 0;
    std::vector<int> classes;
    for (int k = 0; k < 2; ++k) {
      Flow::Result r;
      Options opts = {{"-ts_type", "mprk"}, {"-ts_mprk_type", type}};
      char dt[32];
      if (k) {
        std::snprintf(dt, sizeof(dt), "%.17g", dt0 / 4);
        opts.push_back({"-ts_dt", dt});
      }
      ASSERT_EQ(flow.Solve(opts, k ? classes : std::vector<int>(), &r), 0) << type;
      if (!k) dt0 = r.split.dt, classes = r.split.classes;  // the same classes at dt / 4
      diff[k] = MaxDiff(r.y, ref.y);
      std::printf("mprk %s: dt %.3e (ratio %d): %" PetscInt_FMT " slow, %" PetscInt_FMT
                  " buffer, %" PetscInt_FMT " fast; %lld updates (%.2f x N per step); "
                  "max |y - y_DP5| %.3e, |dE/E| %.2e, |dp| / sum m|v| %.2e\n",
                  type, r.split.dt, r.split.ratio, r.split.slow, r.split.buffer, r.split.fast,
                  (long long)r.split.updates, r.split.updates * r.split.dt / flow.n / flow.T,
                  diff[k], std::fabs(r.dE), r.dp);
      EXPECT_GT(r.split.fast, 0);
      EXPECT_LT(r.split.fast, flow.n / 2) << "the cold gas stays slow";
      EXPECT_LT(std::fabs(r.dE), 1e-4);
      EXPECT_LT(r.dp, 1e-3);
    }
    // At the CFL-limited step the methods are not yet in their asymptotic range (measured:
    // 2a22 x10.8, p3 x20.8 for a quarter of the step); asserted: more than 1.5th order.
    EXPECT_GT(diff[0] / diff[1], 8.0) << type;
  }
}

// What TSMPRK cannot run here is refused with a message.
TEST(Mprk, RefusesWhatCannotWork) {
  const Flow flow;
  Flow::Result r;
  EXPECT_NE(flow.Solve({{"-ts_type", "mprk"}, {"-ts_mprk_type", "2a23"}}, {}, &r), 0) << "three partitions";
  EXPECT_NE(flow.Solve({{"-ts_type", "mprk"}, {"-ts_dt", "0.01"}}, {}, &r), 0) << "fast substeps above the stable step";
  Flow conducting = flow;
  conducting.kappa = 0.01;
  EXPECT_NE(conducting.Solve({{"-ts_type", "mprk"}}, {}, &r), 0) << "implicit physics";
  std::vector<int> all_fast(flow.n, 1);
  EXPECT_NE(flow.Solve({{"-ts_type", "mprk"}}, all_fast, &r), 0) << "no slow class";
  EXPECT_EQ(flow.Solve({{"-ts_type", "mprk"}}, {}, &r), 0);
}
