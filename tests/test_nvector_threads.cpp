// The threaded N_Vector operations (src/integrators/nvector_threads.cpp) against SUNDIALS' own
// PETSc vector operations, and bit for bit the same on 1 and 2 threads.
#include <gtest/gtest.h>
#include <nvector/nvector_petsc.h>
#include <omp.h>
#include <petscvec.h>
#include <sundials/sundials_context.h>

#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include "integrators/nvector_threads.hpp"

namespace {

// Above the threads' threshold and not a whole number of reduction blocks.
constexpr PetscInt kN = 100003;

class ThreadedNVector : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(SUNContext_Create(nullptr, &ctx_), 0);
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(-2.0, 2.0);
    for (int k = 0; k < 4; ++k) {
      ASSERT_EQ(VecCreateSeq(PETSC_COMM_SELF, kN, &vec_[k]), 0);
      PetscScalar *p;
      ASSERT_EQ(VecGetArray(vec_[k], &p), 0);
      for (PetscInt i = 0; i < kN; ++i) p[i] = u(rng) + (k == 3 ? 3.0 : 0.0);  // vec_[3] > 0: weights
      ASSERT_EQ(VecRestoreArray(vec_[k], &p), 0);
    }
  }
  void TearDown() override {
    for (Vec &v : vec_) VecDestroy(&v);
    SUNContext_Free(&ctx_);
    omp_set_num_threads(1);
  }
  // The inputs wrapped as N_Vectors (threaded or SUNDIALS' ops) and an output z.
  struct Set {
    N_Vector x[4];
    N_Vector z;
    Vec zv;
  };
  Set Make(bool threaded) {
    Set s;
    for (int k = 0; k < 4; ++k) {
      Vec c;
      VecDuplicate(vec_[k], &c);
      VecCopy(vec_[k], c);
      s.x[k] = N_VMake_Petsc(c, ctx_);
      if (threaded) EXPECT_EQ(sphark::internal::UseThreadedVectorOps(s.x[k]), 0);
    }
    s.z = N_VClone(s.x[0]);  // the clone carries the ops
    s.zv = N_VGetVector_Petsc(s.z);
    return s;
  }
  void Free(Set &s) {
    for (N_Vector v : s.x) {
      Vec c = N_VGetVector_Petsc(v);
      N_VDestroy(v);
      VecDestroy(&c);
    }
    N_VDestroy(s.z);
  }
  static std::vector<double> Values(Vec v) {
    const PetscScalar *p;
    VecGetArrayRead(v, &p);
    std::vector<double> out(p, p + kN);
    VecRestoreArrayRead(v, &p);
    return out;
  }
  SUNContext ctx_ = nullptr;
  Vec vec_[4] = {};
};

TEST_F(ThreadedNVector, ElementwiseOpsMatchSundialsAndAreTheSameOnOneAndTwoThreads) {
  // Each op writes z (and some z in place); the reference is SUNDIALS' own ops table.
  const std::vector<std::pair<const char *, std::function<void(Set &)>>> ops = {
      {"linearsum", [](Set &s) { N_VLinearSum(0.3, s.x[0], -1.7, s.x[1], s.z); }},
      {"linearsum in place", [](Set &s) { N_VLinearSum(1.0, s.x[0], 0.25, s.x[1], s.x[0]); N_VScale(1.0, s.x[0], s.z); }},
      {"scale", [](Set &s) { N_VScale(-0.7, s.x[2], s.z); }},
      {"const", [](Set &s) { N_VConst(2.5, s.z); }},
      {"prod", [](Set &s) { N_VProd(s.x[0], s.x[1], s.z); }},
      {"div", [](Set &s) { N_VDiv(s.x[0], s.x[3], s.z); }},
      {"abs", [](Set &s) { N_VAbs(s.x[1], s.z); }},
      {"inv", [](Set &s) { N_VInv(s.x[3], s.z); }},
      {"addconst", [](Set &s) { N_VAddConst(s.x[2], 0.125, s.z); }},
      {"linearcombination", [](Set &s) {
         double c[3] = {0.5, -0.25, 2.0};
         N_VLinearCombination(3, c, s.x, s.z);
       }},
      {"linearcombination accumulating", [](Set &s) {
         N_VScale(1.0, s.x[2], s.z);
         N_Vector X[3] = {s.z, s.x[0], s.x[1]};
         double c[3] = {1.0, 0.75, -0.5};
         N_VLinearCombination(3, c, X, s.z);
       }},
      {"scaleaddmulti", [](Set &s) {
         double a[2] = {0.5, -3.0};
         N_Vector Y[2] = {s.x[1], s.x[2]}, Z[2] = {s.z, s.x[2]};
         N_VScaleAddMulti(2, a, s.x[0], Y, Z);
         N_VLinearSum(1.0, s.z, 1e-3, s.x[2], s.z);  // both outputs into z
       }},
  };
  for (const auto &[name, op] : ops) {
    Set ref = Make(false);
    op(ref);
    const std::vector<double> want = Values(ref.zv);
    Free(ref);
    std::vector<double> got[2];
    for (int t = 1; t <= 2; ++t) {
      omp_set_num_threads(t);
      Set s = Make(true);
      op(s);
      got[t - 1] = Values(s.zv);
      Free(s);
    }
    EXPECT_EQ(got[0], got[1]) << name << ": 1 and 2 threads differ";
    double worst = 0;
    for (PetscInt i = 0; i < kN; ++i)
      worst = std::max(worst, std::fabs(got[0][i] - want[i]) / std::max(1.0, std::fabs(want[i])));
    EXPECT_LE(worst, 4e-16) << name << ": against SUNDIALS' operation";
  }
}

TEST_F(ThreadedNVector, WrmsNormMatchesSundialsToRoundOffAndIsTheSameOnOneAndTwoThreads) {
  Set ref = Make(false);
  const double want = N_VWrmsNorm(ref.x[0], ref.x[3]);
  const double want_local = N_VWSqrSumLocal(ref.x[1], ref.x[3]);
  Free(ref);
  double got[2], got_local[2];
  for (int t = 1; t <= 2; ++t) {
    omp_set_num_threads(t);
    Set s = Make(true);
    got[t - 1] = N_VWrmsNorm(s.x[0], s.x[3]);
    got_local[t - 1] = N_VWSqrSumLocal(s.x[1], s.x[3]);
    Free(s);
  }
  EXPECT_EQ(got[0], got[1]);
  EXPECT_EQ(got_local[0], got_local[1]);
  EXPECT_GT(want, 1.0);  // not vacuous
  EXPECT_LE(std::fabs(got[0] - want), 1e-13 * want);
  EXPECT_LE(std::fabs(got_local[0] - want_local), 1e-13 * want_local);
}

TEST_F(ThreadedNVector, RefusesAVectorThatIsNotPetsc) {
  EXPECT_NE(sphark::internal::UseThreadedVectorOps(nullptr), 0);
}

}  // namespace
