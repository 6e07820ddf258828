// sphark::Problem (include/sphark/problem.hpp) attached to a TS made here, as a user's program
// would: TSCreate, Problem::SetUpTS, TSSetFromOptions, one TSSolve. The final state must be
// bit-for-bit that of `sphark run` with the same options (F is a pure function of Y, so the same
// TS on the same F takes the same steps), for the default arkode, cvode, PETSc's rk, the
// basicsymplectic leapfrog, and IMEX runs (arkode -arkode_imex, arkimex). Also: particles from
// arrays, a user term, the auxiliaries after an evaluation, and the order errors.
#include <gtest/gtest.h>
#include <petscts.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "sphark/hydro_snapshot.hpp"
#include "sphark/problem.hpp"

namespace {

struct FinalState {
  double t = 0;
  std::vector<double> x, v, e;
};

class ProblemTest : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_EQ(PetscOptionsClear(nullptr), 0); }
  void TearDown() override { PetscOptionsClear(nullptr); }

  // The options of `sphark run -options_file options/SCENE.opts EXTRA`.
  static void Options(const std::string &scene, const std::string &extra) {
    const std::string file = std::string(SPHARK_SOURCE_DIR) + "/options/" + scene + ".opts";
    ASSERT_EQ(PetscOptionsInsertFile(PETSC_COMM_WORLD, nullptr, file.c_str(), PETSC_TRUE), 0);
    ASSERT_EQ(PetscOptionsInsertString(nullptr, extra.c_str()), 0);
  }

  // A user's program: the Problem from the options, the user's own TS, one TSSolve.
  static void SolveWithApi(const std::string &scene, const std::string &extra, FinalState *out) {
    Options(scene, extra);
    sphark::Problem problem;
    ASSERT_EQ(problem.SetFromOptions(), 0);
    ASSERT_EQ(problem.SetPhysicsFromOptions(), 0);
    char name[64] = "";
    PetscBool set;
    ASSERT_EQ(PetscOptionsGetString(nullptr, nullptr, "-scene", name, sizeof name, &set), 0);
    ASSERT_TRUE(set);
    ASSERT_EQ(problem.SetScene(name), 0);
    ASSERT_EQ(problem.SetParticlesFromScene(), 0);
    ASSERT_EQ(problem.SetUp(), 0);
    Vec Y;
    TS ts;
    ASSERT_EQ(problem.CreateState(&Y), 0);
    ASSERT_EQ(TSCreate(PETSC_COMM_WORLD, &ts), 0);
    ASSERT_EQ(problem.SetUpTS(ts, Y), 0);
    ASSERT_EQ(TSSetFromOptions(ts), 0);
    ASSERT_EQ(TSSolve(ts, Y), 0);
    PetscReal t;
    ASSERT_EQ(TSGetSolveTime(ts, &t), 0);
    sphark::ProblemStateView view;
    ASSERT_EQ(problem.ViewState(Y, &view), 0);
    out->t = t;
    out->x = view.parts.x;
    out->v = view.velocity;
    out->e = view.energy;
    TSDestroy(&ts);
    VecDestroy(&Y);
  }

  // `sphark run` with the same options: its last snapshot.
  static void SolveWithProgram(const std::string &scene, const std::string &extra, FinalState *out) {
    std::string tmpl = (std::filesystem::temp_directory_path() / "sphark_problem_XXXXXX").string();
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
    const std::string dir = tmpl;
    const std::string cmd = std::string(SPHARK_EXE) + " run -options_file " + SPHARK_SOURCE_DIR +
                            "/options/" + scene + ".opts " + extra + " -snapshot_dt 0 -sph_progress 0" +
                            " -snapshot_dir " + dir + " > " + dir + "/log.txt 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    ASSERT_EQ(PetscOptionsClear(nullptr), 0);
    Options(scene, extra);
    sphark::HydroOptions ho;
    ASSERT_EQ(sphark::HydroOptionsFromCommandLine(&ho), 0);
    sphark::HydroInitialState s;
    std::string last;
    for (const auto &f : std::filesystem::directory_iterator(dir))
      if (f.path().extension() == ".hdf5" && f.path().string() > last) last = f.path().string();
    ASSERT_EQ(sphark::HydroInitialStateRead(last, ho, &s), 0) << last;
    out->t = s.parts.time;
    out->x = s.parts.x;
    out->v = s.velocity;
    out->e = s.energy;
    std::filesystem::remove_all(dir);
    ASSERT_EQ(PetscOptionsClear(nullptr), 0);
  }

  static void ExpectSameBits(const std::string &scene, const std::string &extra) {
    FinalState api, program;
    SolveWithApi(scene, extra, &api);
    SolveWithProgram(scene, extra, &program);
    ASSERT_EQ(api.x.size(), program.x.size());
    EXPECT_EQ(api.t, program.t);
    size_t differ = 0;
    for (size_t i = 0; i < api.x.size(); ++i) differ += api.x[i] != program.x[i];
    for (size_t i = 0; i < api.v.size(); ++i) differ += api.v[i] != program.v[i];
    ASSERT_EQ(api.e.size(), program.e.size());
    for (size_t i = 0; i < api.e.size(); ++i) differ += api.e[i] != program.e[i];
    EXPECT_EQ(differ, 0u) << scene << " " << extra << ": values differing from sphark run's";
  }
};

TEST_F(ProblemTest, ArkodeSameAsSpharkRun) { ExpectSameBits("sod1d", "-scene_n 450"); }
TEST_F(ProblemTest, CvodeSameAsSpharkRun) { ExpectSameBits("sod1d", "-scene_n 450 -ts_type cvode"); }
TEST_F(ProblemTest, RkSameAsSpharkRun) { ExpectSameBits("sod1d", "-scene_n 450 -ts_type rk"); }
TEST_F(ProblemTest, LeapfrogSameAsSpharkRun) {
  ExpectSameBits("sod1d", "-scene_n 450 -ts_type basicsymplectic");
}
TEST_F(ProblemTest, ArkodeImexSameAsSpharkRun) { ExpectSameBits("diffusion1d", "-scene_n 100"); }
TEST_F(ProblemTest, ArkimexSameAsSpharkRun) {
  ExpectSameBits("diffusion1d", "-scene_n 100 -ts_type arkimex");
}
TEST_F(ProblemTest, FieldTolerancesSameAsSpharkRun) {
  ExpectSameBits("sod1d", "-scene_n 450 -sph_density continuity -sph_atol_v 1e-7 -sph_atol_e 1e-7");
}

// Particles from arrays: a uniform periodic 1-D gas at rest stays at rest; a constant user term
// g on the velocity gives v = g t and x = x0 + g t^2 / 2 (the hydro forces cancel by symmetry);
// the auxiliaries of the last evaluation are those of the uniform state.
static PetscErrorCode Gravity(const sphark::Problem &p, PetscReal, const PetscScalar *, PetscScalar *f,
                              void *ctx) {
  const double g = *(const double *)ctx;
  const sphark::StateLayout &L = p.layout();
  for (PetscInt a = 0; a < p.size(); ++a) f[(size_t)a * L.bs + L.v] += g;
  return 0;
}

TEST_F(ProblemTest, ArraysAndUserTerm) {
  const int n = 64;
  sphark::HydroInitialState s;
  s.parts.box.dim = 1;
  s.parts.box.lo[0] = 0, s.parts.box.len[0] = 1;
  s.parts.box.periodic[0] = true;
  for (int a = 0; a < n; ++a) {
    s.parts.x.insert(s.parts.x.end(), {(a + 0.5) / n, 0.0, 0.0});
    s.parts.mass.push_back(1.0 / n);
    s.parts.id.push_back(a);
    s.velocity.insert(s.velocity.end(), {0.0, 0.0, 0.0});
    s.energy.push_back(1.5);
  }
  sphark::HydroOptions ho;
  ho.gamma = 5.0 / 3.0;
  sphark::Problem problem;
  ASSERT_EQ(problem.SetPhysics(ho), 0);
  ASSERT_EQ(problem.SetParticles(s), 0);
  Vec Y = nullptr;
  TS ts = nullptr;
  EXPECT_NE(problem.CreateState(&Y), 0);  // before SetUp: an error, not a crash
  ASSERT_EQ(problem.SetUp(), 0);
  double g = 0.5;
  ASSERT_EQ(problem.AddTerm(Gravity, &g), 0);
  ASSERT_EQ(problem.CreateState(&Y), 0);
  ASSERT_EQ(TSCreate(PETSC_COMM_WORLD, &ts), 0);
  ASSERT_EQ(TSSetType(ts, TSRK), 0);
  ASSERT_EQ(problem.SetUpTS(ts, Y), 0);
  ASSERT_EQ(TSSetMaxTime(ts, 0.4), 0);
  ASSERT_EQ(TSSetFromOptions(ts), 0);
  ASSERT_EQ(TSSolve(ts, Y), 0);
  PetscReal t;
  ASSERT_EQ(TSGetSolveTime(ts, &t), 0);
  EXPECT_DOUBLE_EQ(t, 0.4);
  const PetscScalar *y;
  ASSERT_EQ(VecGetArrayRead(Y, &y), 0);
  const sphark::StateLayout &L = problem.layout();
  double dv = 0, dx = 0, de = 0;
  for (int a = 0; a < n; ++a) {
    dv = std::max(dv, std::fabs(y[a * L.bs + L.v] - g * t));
    dx = std::max(dx, std::fabs(y[a * L.bs + L.r] - ((a + 0.5) / n + 0.5 * g * t * t)));
    de = std::max(de, std::fabs(y[a * L.bs + L.e] - 1.5));
  }
  ASSERT_EQ(VecRestoreArrayRead(Y, &y), 0);
  EXPECT_LT(dv, 1e-12);
  EXPECT_LT(dx, 1e-12);
  EXPECT_LT(de, 1e-12);
  // The auxiliaries of the most recent evaluation: a uniform density (1 up to the kernel sum's
  // discretisation error) and P = (gamma - 1) rho e.
  const sphark::HydroAuxiliaries &aux = problem.hydro().last();
  ASSERT_EQ(aux.rho.size(), (size_t)n);
  for (int a = 0; a < n; ++a) {
    EXPECT_NEAR(aux.rho[a], aux.rho[0], 1e-12);
    EXPECT_NEAR(aux.rho[a], 1.0, 1e-3);
    EXPECT_NEAR(aux.pressure[a], (ho.gamma - 1) * aux.rho[a] * 1.5, 1e-12);
  }
  sphark::ProblemTotals tot;
  ASSERT_EQ(problem.Totals(Y, &tot), 0);
  EXPECT_NEAR(tot.mass, 1.0, 1e-14);
  EXPECT_NEAR(tot.momentum[0], g * t, 1e-12);
  TSDestroy(&ts);
  VecDestroy(&Y);
}

// The library's monitor: snapshots at the start, at the first step end at or after each multiple
// of snapshot_dt, and at the end; each at the time it says.
TEST_F(ProblemTest, MonitorWritesSnapshotsOnSchedule) {
  Options("sod1d", "-scene_n 198 -ts_type rk");
  std::string tmpl = (std::filesystem::temp_directory_path() / "sphark_monitor_XXXXXX").string();
  ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
  const std::string dir = tmpl;
  {
    sphark::Problem problem;
    ASSERT_EQ(problem.SetPhysicsFromOptions(), 0);
    ASSERT_EQ(problem.SetScene("sod1d"), 0);
    ASSERT_EQ(problem.SetParticlesFromScene(), 0);
    ASSERT_EQ(problem.SetUp(), 0);
    Vec Y;
    TS ts;
    ASSERT_EQ(problem.CreateState(&Y), 0);
    ASSERT_EQ(TSCreate(PETSC_COMM_WORLD, &ts), 0);
    ASSERT_EQ(problem.SetUpTS(ts, Y), 0);
    sphark::ProblemMonitorOptions mo;
    mo.every = 0;
    mo.snapshot_dir = dir;
    mo.snapshot_dt = 0.05;
    ASSERT_EQ(problem.SetMonitor(ts, mo), 0);
    ASSERT_EQ(TSSetFromOptions(ts), 0);
    ASSERT_EQ(TSSolve(ts, Y), 0);
    TSDestroy(&ts);
    VecDestroy(&Y);
  }
  sphark::HydroOptions ho;
  ASSERT_EQ(sphark::HydroOptionsFromCommandLine(&ho), 0);
  std::vector<double> times;
  for (int k = 0; k < 10; ++k) {
    char name[64];
    std::snprintf(name, sizeof name, "/sod1d_%04d.hdf5", k);
    if (!std::filesystem::exists(dir + name)) break;
    sphark::HydroInitialState s;
    ASSERT_EQ(sphark::HydroInitialStateRead(dir + name, ho, &s), 0);
    times.push_back(s.parts.time);
  }
  std::filesystem::remove_all(dir);
  ASSERT_EQ(times.size(), 5u);  // t = 0, >= 0.05, >= 0.1, >= 0.15, 0.2
  EXPECT_EQ(times[0], 0.0);
  for (int k = 1; k < 4; ++k) {
    EXPECT_GE(times[k], 0.05 * k * (1 - 1e-12));
    EXPECT_LT(times[k], 0.05 * k + 0.01);  // the step end right after it (steps ~1e-3 here)
  }
  EXPECT_DOUBLE_EQ(times[4], 0.2);
}

// A TS given SetUpTS but not TSSetFromOptions: a clear error at the first evaluation.
TEST_F(ProblemTest, SolveWithoutSetFromOptionsIsAnError) {
  Options("sod1d", "-scene_n 198");
  sphark::Problem problem;
  ASSERT_EQ(problem.SetPhysicsFromOptions(), 0);
  ASSERT_EQ(problem.SetScene("sod1d"), 0);
  ASSERT_EQ(problem.SetParticlesFromScene(), 0);
  ASSERT_EQ(problem.SetUp(), 0);
  Vec Y;
  TS ts;
  ASSERT_EQ(problem.CreateState(&Y), 0);
  ASSERT_EQ(TSCreate(PETSC_COMM_WORLD, &ts), 0);
  ASSERT_EQ(TSSetType(ts, TSRK), 0);
  ASSERT_EQ(problem.SetUpTS(ts, Y), 0);
  EXPECT_NE(TSSolve(ts, Y), 0);
  TSDestroy(&ts);
  VecDestroy(&Y);
}

}  // namespace
