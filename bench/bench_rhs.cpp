// Benchmark of one evaluation of the SPH right-hand side F(Y): time per particle per F for a
// 3-D periodic lattice perturbed by 5% of the spacing (a glass-like set), cubic spline with
// about 60 neighbours inside h (eta = (60 / V_3)^(1/3)), ideal gas with viscosity and
// conductivity on, N = 10^4, 10^5, 10^6, 1 and 2 threads; memory per particle; the number of
// Verlet-list rebuilds per F. BM_RhsMoving drifts the particles between calls. Figures, not a
// test. BM_RhsSod3D is F as a CFL-limited run calls it: the 3-D Sod tube of options/sod3d.opts
// stepped by Bogacki-Shampine's stages at the CFL limit (CFL 0.8), so the particles move as
// far per evaluation as in the shipped run and the Verlet lists are rebuilt as often.
//
//   build/bench/bench_rhs [--benchmark_filter=...]
#include <benchmark/benchmark.h>
#include <omp.h>
#include <petscsys.h>
#include <sys/resource.h>

#include <cmath>
#include <memory>
#include <string>
#include <random>
#include <vector>

#include "sphark/hydro.hpp"
#include "sphark/scene.hpp"

using namespace sphark;

namespace {

struct Lattice {
  Box box;
  StateLayout layout;
  std::vector<double> mass, y;
};

Lattice MakeLattice(PetscInt n_target) {
  Lattice L;
  const PetscInt side = (PetscInt)std::lround(std::cbrt((double)n_target));
  const PetscInt n = side * side * side;
  L.box.dim = 3;
  for (int k = 0; k < 3; ++k) L.box.periodic[k] = true;
  L.layout = StateLayout::Make(3, false, true);
  L.mass.assign(n, 1.0 / n);
  L.y.assign(n * L.layout.bs, 0.0);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  for (PetscInt a = 0; a < n; ++a) {
    const PetscInt idx[3] = {a % side, (a / side) % side, a / (side * side)};
    double *ya = &L.y[a * L.layout.bs];
    for (int k = 0; k < 3; ++k) {
      ya[L.layout.r + k] = std::fmod((idx[k] + 0.5 + u(rng)) / side + 1.0, 1.0);
      ya[L.layout.v + k] = 0.1 * u(rng);
    }
    ya[L.layout.e] = 1.0 + u(rng);
  }
  return L;
}

long MaxRssKiB() {
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss;
}

void BM_Rhs(benchmark::State &state) {
  const Lattice L = MakeLattice(state.range(0));
  const PetscInt n = (PetscInt)L.mass.size();
  omp_set_num_threads((int)state.range(1));
  HydroOptions o;
  o.eta = std::cbrt(60.0 / UnitBallVolume(3));
  Hydro hydro;
  const long rss0 = MaxRssKiB();
  if (hydro.Setup(o, L.box, L.mass, L.layout)) state.SkipWithError("setup failed");
  std::vector<double> f(L.y.size());
  if (hydro.Rhs(L.y.data(), f.data())) state.SkipWithError("F failed");  // warm-up
  const PetscInt builds0 = hydro.rebuilds();
  for (auto _ : state) {
    if (hydro.Rhs(L.y.data(), f.data())) state.SkipWithError("F failed");
    benchmark::DoNotOptimize(f.data());
  }
  // Rebuilds of the neighbour structure per F inside the timed loop (0: the lists were reused).
  state.counters["rebuilds_per_F"] =
      benchmark::Counter((double)(hydro.rebuilds() - builds0), benchmark::Counter::kAvgIterations);
  double ngb = 0;
  for (PetscInt a = 0; a < n; ++a)
    ngb += UnitBallVolume(3) * std::pow(hydro.last().h[a], 3) * hydro.last().rho[a] / L.mass[a];
  state.counters["N"] = n;
  state.counters["threads"] = (double)state.range(1);
  state.counters["neighbours"] = ngb / n;
  state.counters["us_per_particle"] = benchmark::Counter(
      (double)n / 1e6, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["bytes_per_particle"] = 1024.0 * (double)(MaxRssKiB() - rss0) / n;
}

// The same with the particles drifting between evaluations, each F a step of 0.01 h for the
// fastest particle (a stage of a CFL-limited step moves particles about that much): the cost
// of F including the Verlet-list rebuilds the motion triggers (rebuilds_per_F).
void BM_RhsMoving(benchmark::State &state) {
  Lattice L = MakeLattice(state.range(0));
  const PetscInt n = (PetscInt)L.mass.size();
  omp_set_num_threads((int)state.range(1));
  HydroOptions o;
  o.eta = std::cbrt(60.0 / UnitBallVolume(3));
  Hydro hydro;
  if (hydro.Setup(o, L.box, L.mass, L.layout)) state.SkipWithError("setup failed");
  std::vector<double> f(L.y.size());
  if (hydro.Rhs(L.y.data(), f.data())) state.SkipWithError("F failed");  // warm-up
  double vmax = 0, hmin = INFINITY;
  for (PetscInt a = 0; a < n; ++a) {
    hmin = std::min(hmin, hydro.last().h[a]);
    for (int k = 0; k < 3; ++k) vmax = std::max(vmax, std::fabs(L.y[a * L.layout.bs + L.layout.v + k]));
  }
  const double dt = 0.01 * hmin / (std::sqrt(3.0) * vmax);
  const PetscInt builds0 = hydro.rebuilds();
  for (auto _ : state) {
    for (PetscInt a = 0; a < n; ++a)
      for (int k = 0; k < 3; ++k)
        L.y[a * L.layout.bs + L.layout.r + k] += dt * L.y[a * L.layout.bs + L.layout.v + k];
    if (hydro.Rhs(L.y.data(), f.data())) state.SkipWithError("F failed");
    benchmark::DoNotOptimize(f.data());
  }
  state.counters["N"] = n;
  state.counters["threads"] = (double)state.range(1);
  state.counters["rebuilds_per_F"] =
      benchmark::Counter((double)(hydro.rebuilds() - builds0), benchmark::Counter::kAvgIterations);
  state.counters["us_per_particle"] = benchmark::Counter(
      (double)n / 1e6, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

// The 3-D Sod tube (the sod3d scene, -scene_nl from the argument) stepped by the Bogacki-Shampine
// 3(2) stages at dt = the CFL limit (CFL 0.7, eta 2.4, gamma 1.4, as options/sod3d.opts ships): one
// benchmark iteration is one F at the next stage, so the timed F see the motion, the list
// rebuilds and the h changes of a production run. Every 3 stages the step is completed.
void BM_RhsSod3D(benchmark::State &state) {
  const PetscInt nl = state.range(0);
  omp_set_num_threads((int)state.range(1));
  PetscOptionsSetValue(nullptr, "-scene_nl", std::to_string(nl).c_str());
  std::unique_ptr<Scene> scene;
  HydroOptions o;
  o.gamma = 1.4;
  o.cfl = 0.7;
  o.eta = 2.4;
  HydroInitialState init;
  if (SceneCreate("sod3d", &scene) || scene->SetFromOptions() || scene->SetPhysics(o) ||
      scene->Initialise(o, &init))
    state.SkipWithError("scene failed");
  PetscOptionsClearValue(nullptr, "-scene_nl");
  const PetscInt n = init.parts.size();
  const StateLayout L = StateLayout::Make(3, false, true);
  std::vector<double> y(n * L.bs), f(y.size()), z(y.size());
  for (PetscInt a = 0; a < n; ++a)
    for (int k = 0; k < 3; ++k) {
      y[a * L.bs + L.r + k] = init.parts.x[3 * a + k];
      y[a * L.bs + L.v + k] = init.velocity[3 * a + k];
      y[a * L.bs + L.e] = init.energy[a];
    }
  Hydro hydro;
  if (hydro.Setup(o, init.parts.box, init.parts.mass, L)) state.SkipWithError("setup failed");
  // Bogacki-Shampine 3(2): c = 0, 1/2, 3/4, 1 (FSAL); the stage states from y and the stages k.
  std::vector<std::vector<double>> k(4, std::vector<double>(y.size()));
  const double a[4][3] = {{0, 0, 0}, {0.5, 0, 0}, {0, 0.75, 0}, {2.0 / 9, 1.0 / 3, 4.0 / 9}};
  double dt = 0;
  int stage = 0;
  if (hydro.Rhs(y.data(), k[0].data()) || hydro.CflTimeStep(y.data(), &dt)) state.SkipWithError("F failed");
  const PetscInt builds0 = hydro.rebuilds();
  long evaluations = 0;
  for (auto _ : state) {
    stage = stage % 3 + 1;  // stages 1, 2, 3 of each step (stage 0 is the last one, FSAL)
    for (size_t i = 0; i < y.size(); ++i) {
      double s = y[i];
      for (int j = 0; j < stage; ++j) s += dt * a[stage][j] * k[j][i];
      z[i] = s;
    }
    if (hydro.Rhs(z.data(), k[stage].data())) state.SkipWithError("F failed");
    ++evaluations;
    if (stage == 3) {  // the step is complete: z is y_(n+1), k[3] its F; the next step's limit
      y = z;
      std::swap(k[0], k[3]);
      if (hydro.CflTimeStep(y.data(), &dt)) state.SkipWithError("CFL failed");
    }
  }
  state.counters["N"] = n;
  state.counters["threads"] = (double)state.range(1);
  state.counters["rebuilds_per_F"] =
      benchmark::Counter((double)(hydro.rebuilds() - builds0), benchmark::Counter::kAvgIterations);
  state.counters["us_per_particle"] = benchmark::Counter(
      (double)n / 1e6, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  (void)evaluations;
}

}  // namespace

BENCHMARK(BM_RhsSod3D)
    ->ArgsProduct({{24, 32}, {1, 2}})
    ->ArgNames({"nL", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(45);

BENCHMARK(BM_RhsMoving)
    ->ArgsProduct({{10000, 100000}, {1, 2}})
    ->ArgNames({"N", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

BENCHMARK(BM_Rhs)
    ->ArgsProduct({{10000, 100000, 1000000}, {1, 2}})
    ->ArgNames({"N", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);
