// SPH across MPI ranks (include/sphark/distributed_hydro.hpp), run by ctest under
// `mpiexec -n 2` and `mpiexec -n 4 --oversubscribe` (tests/CMakeLists.txt). Every rank also
// computes the one-rank answer on PETSC_COMM_SELF, and the distributed runs use the first k
// ranks (k = 2 .. the launcher's count), so one launch checks 1, 2, 3 and 4 ranks.
//   * F on a distributed state equals F on one rank, for owners chosen at random (every rank's
//     particles interleaved with every other's), along the curve, with a rank that owns
//     nothing, and for a periodic wrap across ranks: random and clustered positions.
//   * Final states of whole runs (Sod 1-D and 3-D, Sedov 2-D, a sound wave) agree with one
//     rank's to 1e-12: positions and energies relative to their largest magnitude, velocities
//     relative to the largest signal speed |v| + c (the test reports when they are bit for bit).
//   * F agrees with one rank's to 20 x the h tolerance (the h solve's Newton iterations start
//     from guesses that depend on the local set; the pair sums are in global order).
//   * Migration: a periodic advection in which every particle changes owner several times
//     conserves mass, momentum and energy across each move to round-off and ends where the
//     one-rank run ends.
//   * The ghost pattern holds every pair that can interact (brute force over all pairs).
//   * IMEX runs with the implicit physics (conduction; viscosity with heating) agree with one
//     rank's as the explicit runs do.
//   * SPHENIX's switches (the viscosity alpha of Cullen & Dehnen's form, the conductivity
//     alpha_u) in F and in whole runs agree with one rank's as the rest of F does.
//   * The IAD scheme (-sph_scheme iad, with -sph_av_reconstruct): F as above, and the shipped
//     Gresho vortex and Kelvin-Helmholtz files' runs agree with one rank's as the rest do.
//   * The coloured Jacobian (-sph_implicit_jacobian coloring) on the distributed matrix: a
//     backward-Euler run takes the one-rank Newton and linear iterations and ends where it ends.
//   * `sphark relax` (RelaxGlass on a communicator) ends where one rank ends.
//   * PETSc's TSMPRK on two classes (-ts_type mprk): the same classes (every particle's, in
//     global order), the same buffer and split sizes, the same rows of F computed, and final
//     states as above; a migration carries the splits (the advection with fixed classes).
//   * Rate classes (-ts_type mri, MRIStep on F of an active subset): Sedov 3-D with two and with
//     three classes (a wake-up redo in the first) ends where one rank ends, with the same slow,
//     fast and redone steps, woken particles and particle updates per class; a migrating run
//     matches one rank's as the other types do.
//   * IMEX-MRI (-ts_type mri with implicit conduction): Sedov 3-D ends where one rank ends, to
//     the run's own rounding sensitivity (its Newton solves amplify the h solve's stopping point).
#include <gtest/gtest.h>
#include <petscts.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "parallel/gather.hpp"
#include "sphark/distributed_hydro.hpp"
#include "sphark/glass.hpp"
#include "sphark/multirate.hpp"
#include "sphark/problem.hpp"
#include "sphark/timebins.hpp"

namespace {

int WorldRank() {
  int r;
  MPI_Comm_rank(PETSC_COMM_WORLD, &r);
  return r;
}
int WorldSize() {
  int s;
  MPI_Comm_size(PETSC_COMM_WORLD, &s);
  return s;
}

// The first k ranks of the world (MPI_COMM_NULL on the others).
MPI_Comm FirstRanks(int k) {
  MPI_Comm c;
  MPI_Comm_split(PETSC_COMM_WORLD, WorldRank() < k ? 0 : MPI_UNDEFINED, WorldRank(), &c);
  return c;
}

// max |a - b| / max |a|, and whether every value is identical.
double RelDiff(const std::vector<double> &a, const std::vector<double> &b, bool *identical) {
  double num = 0, den = 0;
  *identical = a.size() == b.size();
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) {
    num = std::max(num, std::fabs(a[i] - b[i]));
    den = std::max(den, std::fabs(a[i]));
    if (a[i] != b[i]) *identical = false;
  }
  return a.size() == b.size() ? (den > 0 ? num / den : num) : INFINITY;
}

// --- F on a distributed state ---------------------------------------------------------------

struct Particles {
  sphark::Box box;
  std::vector<double> y, mass;  // state rows (bs each) and masses, global order
  sphark::StateLayout layout;
};

Particles RandomParticles(int dim, int n, bool clustered, unsigned seed) {
  Particles p;
  p.box.dim = dim;
  for (int k = 0; k < 3; ++k) p.box.periodic[k] = k < dim;
  p.layout = sphark::StateLayout::Make(dim, false, true, false);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> g(0, 0.08);
  const int bs = p.layout.bs;
  p.y.assign((size_t)n * bs, 0.0);
  p.mass.assign(n, 1.0 / n);
  for (int a = 0; a < n; ++a) {
    for (int k = 0; k < dim; ++k) {
      // clustered: half the particles in a Gaussian blob that straddles the periodic corner
      double x = clustered && a % 2 ? std::fmod(1 + g(rng), 1.0) : u(rng);
      p.y[(size_t)a * bs + p.layout.r + k] = x;
      p.y[(size_t)a * bs + p.layout.v + k] = 0.3 * std::sin(6.283 * x) + 0.1 * (u(rng) - 0.5);
    }
    p.y[(size_t)a * bs + p.layout.e] = 1 + 0.5 * u(rng);
  }
  return p;
}

// The same particles with SPHENIX's two switches in the state: the viscosity alpha and the
// conductivity alpha_u of each particle at random in [0.1, 1.6) and [0, 0.5).
Particles WithSwitches(const Particles &p, unsigned seed) {
  Particles q = p;
  q.layout = sphark::StateLayout::Make(p.layout.dim, false, true, true, true);
  const size_t n = p.mass.size();
  const int bs = q.layout.bs;
  q.y.assign(n * bs, 0.0);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  for (size_t a = 0; a < n; ++a) {
    std::copy(&p.y[a * p.layout.bs], &p.y[(a + 1) * p.layout.bs], &q.y[a * bs]);
    q.y[a * bs + q.layout.alpha] = 0.1 + 1.5 * u(rng);
    q.y[a * bs + q.layout.alpha_u] = 0.5 * u(rng);
  }
  return q;
}

// Column c of the rows of f (bs values each).
std::vector<double> Column(const std::vector<double> &f, int bs, int c) {
  std::vector<double> out(f.size() / bs);
  for (size_t i = 0; i < out.size(); ++i) out[i] = f[i * bs + c];
  return out;
}

// F of every particle on one rank and on the ranks of comm with owner[a] the rank of particle
// a; returns the largest relative difference (and whether it is bit for bit) on every rank.
// With the switches in the layout (WithSwitches): -sph_av_switch cullen-dehnen and
// -sph_ac_switch sphenix, and their rates d alpha/dt, d alpha_u/dt compared column by column
// (relative to each column's largest value) besides the whole of F.
// iad: -sph_scheme iad (1), with -sph_av_reconstruct (2).
void CompareRhs(const Particles &p, const std::vector<int> &owner, MPI_Comm comm, const char *what, int iad = 0) {
  int rank, size;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  sphark::HydroOptions ho;
  ho.av_switch = sphark::ViscositySwitch::kBalsara;
  if (iad > 0) ho.scheme = sphark::Scheme::kIad;
  ho.av_reconstruct = iad > 1 ? PETSC_TRUE : PETSC_FALSE;
  if (p.layout.HasAlpha()) ho.av_switch = sphark::ViscositySwitch::kCullenDehnen;
  if (p.layout.HasAlphaU()) ho.ac_switch = sphark::ConductionSwitch::kSphenix;
  const int bs = p.layout.bs;
  const PetscInt n = (PetscInt)p.mass.size();
  // One rank: all particles.
  sphark::Hydro one;
  ASSERT_EQ(one.Setup(ho, p.box, p.mass, p.layout), 0);
  std::vector<double> f1((size_t)n * bs);
  ASSERT_EQ(one.Rhs(p.y.data(), f1.data()), 0);
  // Distributed.
  std::vector<double> mass, y;
  std::vector<std::int64_t> gid;
  for (PetscInt a = 0; a < n; ++a)
    if (owner[a] == rank) {
      gid.push_back(a);
      mass.push_back(p.mass[a]);
      y.insert(y.end(), &p.y[(size_t)a * bs], &p.y[(size_t)(a + 1) * bs]);
    }
  sphark::Hydro local;
  ASSERT_EQ(local.Setup(ho, p.box, {}, p.layout, true), 0);
  sphark::DistributedHydro dist;
  ASSERT_EQ(dist.Setup(comm, &local, ho, p.box, p.layout, mass, gid), 0);
  std::vector<double> f(y.size());
  for (int call = 0; call < 2; ++call) {  // a second call reuses the pattern
    ASSERT_EQ(dist.Rhs(y.data(), f.data()), 0);
    std::vector<double> ref;
    for (size_t i = 0; i < gid.size(); ++i) ref.insert(ref.end(), &f1[gid[i] * bs], &f1[(gid[i] + 1) * bs]);
    // The whole of F, then the switches' columns on their own scales (the largest over all
    // ranks: a rank's own rows may hold none of the large rates).
    std::vector<std::pair<std::vector<double>, std::vector<double>>> parts{{ref, f}};
    if (p.layout.HasAlpha()) parts.push_back({Column(ref, bs, p.layout.alpha), Column(f, bs, p.layout.alpha)});
    if (p.layout.HasAlphaU()) parts.push_back({Column(ref, bs, p.layout.alpha_u), Column(f, bs, p.layout.alpha_u)});
    double diff[3] = {0, 0, 0};
    int all_same = 1;
    for (size_t k = 0; k < parts.size(); ++k) {
      double num = 0, den = 0;
      for (size_t i = 0; i < parts[k].first.size(); ++i) {
        num = std::max(num, std::fabs(parts[k].first[i] - parts[k].second[i]));
        den = std::max(den, std::fabs(parts[k].first[i]));
        if (parts[k].first[i] != parts[k].second[i]) all_same = 0;
      }
      double in[2] = {num, den}, out[2];
      MPI_Allreduce(in, out, 2, MPI_DOUBLE, MPI_MAX, comm);
      diff[k] = out[1] > 0 ? out[0] / out[1] : out[0];
    }
    MPI_Allreduce(MPI_IN_PLACE, &all_same, 1, MPI_INT, MPI_MIN, comm);
    // The h solve stops at a relative change below -sph_h_tol = 1e-13 from guesses that
    // depend on the local set: h agrees to that, F to a small multiple of it.
    EXPECT_LE(diff[0], 20 * ho.h_tol) << what << " on " << size << " ranks, call " << call;
    EXPECT_LE(diff[1], 20 * ho.h_tol) << what << " d alpha/dt on " << size << " ranks, call " << call;
    EXPECT_LE(diff[2], 20 * ho.h_tol) << what << " d alpha_u/dt on " << size << " ranks, call " << call;
    char rates[64] = "";
    if (parts.size() > 1) std::snprintf(rates, sizeof rates, ", d alpha/dt %.2e, d alpha_u/dt %.2e", diff[1], diff[2]);
    if (rank == 0 && call == 0)
      std::printf("  F %-34s %d ranks: max rel. difference %.2e%s%s (%lld ghosts on rank 0)\n", what, size,
                  diff[0], rates, all_same ? " (bit for bit)" : "", (long long)dist.ghosts());
  }
  // The CFL limit is the one-rank one (an MPI minimum: exact given the same h and v_sig).
  double dt1, dt;
  ASSERT_EQ(one.CflTimeStep(p.y.data(), &dt1), 0);
  ASSERT_EQ(dist.CflTimeStep(y.data(), &dt), 0);
  EXPECT_NEAR(dt, dt1, 1e-13 * dt1) << what;
}

TEST(Parallel, RhsEqualsOneRank) {
  for (int k = 2; k <= WorldSize(); ++k) {
    MPI_Comm comm = FirstRanks(k);
    if (comm != MPI_COMM_NULL) {
      for (int dim = 2; dim <= 3; ++dim)
        for (int clustered = 0; clustered < 2; ++clustered) {
          const int n = dim == 2 ? 900 : 1500;
          Particles p = RandomParticles(dim, n, clustered, 17 + dim + 3 * clustered);
          std::string tag = std::to_string(dim) + "-D " + (clustered ? "clustered" : "random");
          // Owners at random: every rank's particles interleaved with every other's.
          std::mt19937 rng(5);
          std::vector<int> owner(n);
          for (int a = 0; a < n; ++a) owner[a] = (int)(rng() % k);
          CompareRhs(p, owner, comm, (tag + ", random owners").c_str());
          CompareRhs(p, owner, comm, (tag + ", random owners, IAD + rec.").c_str(), 2);
          // Along the curve, rank 0 owning nothing (a rank with no particles).
          std::vector<double> x(3 * (size_t)n, 0.0);
          for (int a = 0; a < n; ++a)
            for (int d = 0; d < dim; ++d) x[3 * (size_t)a + d] = p.y[(size_t)a * p.layout.bs + d];
          const auto keys = sphark::MortonKeys(x.data(), n, dim);
          std::vector<std::uint64_t> order(n);
          std::vector<int> idx(n);
          for (int a = 0; a < n; ++a) idx[a] = a;
          std::sort(idx.begin(), idx.end(), [&](int a, int b) { return keys[a] < keys[b]; });
          for (int i = 0; i < n; ++i) owner[idx[i]] = 1 + (int)((long)i * (k - 1) / n);
          CompareRhs(p, owner, comm, (tag + ", curve, rank 0 empty").c_str());
          // Slabs in x: the periodic wrap joins the first and the last rank.
          for (int a = 0; a < n; ++a) owner[a] = std::min(k - 1, (int)(p.y[(size_t)a * p.layout.bs] * k));
          CompareRhs(p, owner, comm, (tag + ", slabs across the wrap").c_str());
          CompareRhs(WithSwitches(p, 29 + dim), owner, comm, (tag + ", slabs, switches").c_str());
          // The IAD scheme: the ghosts' matrices C_a (and velocity gradients) from their owners.
          CompareRhs(p, owner, comm, (tag + ", slabs, IAD").c_str(), 1);
          CompareRhs(WithSwitches(p, 31 + dim), owner, comm, (tag + ", slabs, IAD + rec., sw.").c_str(), 2);
        }
      MPI_Comm_free(&comm);
    }
    MPI_Barrier(PETSC_COMM_WORLD);
  }
}

// Every rank's local set from BuildGhostPattern holds every particle b that can pair with one
// of its owned particles a (minimum-image |x_a - x_b| < max(R_a, R_b), brute force over all
// pairs), owners from the recursive bisection, radii varying 3-fold between particles; the
// local set is sorted by global index. Reports the ghosts against the pairs' minimum.
TEST(Parallel, GhostPatternHoldsEveryPair) {
  for (int k = 2; k <= WorldSize(); ++k) {
    MPI_Comm comm = FirstRanks(k);
    if (comm != MPI_COMM_NULL) {
      for (int clustered = 0; clustered < 2; ++clustered) {
        const int n = 2000, dim = 3;
        Particles p = RandomParticles(dim, n, clustered, 41 + clustered);
        std::vector<double> x(3 * (size_t)n, 0.0), radius(n);
        std::mt19937 rng(9);
        for (int a = 0; a < n; ++a) {
          for (int d = 0; d < dim; ++d) x[3 * (size_t)a + d] = p.y[(size_t)a * p.layout.bs + d];
          radius[a] = 0.04 + 0.08 * (double)(rng() % 1000) / 1000;
        }
        std::vector<int> owner;
        ASSERT_EQ(sphark::AssignOwnersOrb(k, p.box, x.data(), n, {}, &owner), 0);
        int rank;
        MPI_Comm_rank(comm, &rank);
        std::vector<double> x_own, r_own;
        std::vector<std::int64_t> gid;
        for (int a = 0; a < n; ++a)
          if (owner[a] == rank) {
            x_own.insert(x_own.end(), &x[3 * (size_t)a], &x[3 * (size_t)a + 3]);
            r_own.push_back(radius[a]);
            gid.push_back(a);
          }
        sphark::GhostPattern pattern;
        ASSERT_EQ(sphark::BuildGhostPattern(comm, p.box, x_own.data(), r_own, gid, &pattern), 0);
        EXPECT_TRUE(std::is_sorted(pattern.gid.begin(), pattern.gid.end()));
        long needed = 0, missing = 0;
        for (int b = 0; b < n; ++b) {
          if (owner[b] == rank) continue;
          bool pairs = false;
          for (size_t i = 0; i < gid.size() && !pairs; ++i) {
            const double r = std::max(radius[b], r_own[i]);
            pairs = p.box.distance2(&x[3 * (size_t)b], &x_own[3 * i]) < r * r;
          }
          if (!pairs) continue;
          ++needed;
          missing += !std::binary_search(pattern.gid.begin(), pattern.gid.end(), (std::int64_t)b);
        }
        EXPECT_EQ(missing, 0) << k << " ranks, rank " << rank;
        const long ghosts = (long)pattern.gid.size() - (long)gid.size();
        long sums[2] = {needed, ghosts};
        MPI_Allreduce(MPI_IN_PLACE, sums, 2, MPI_LONG, MPI_SUM, comm);
        // Boxes of at least 16 particles with their largest radius import more than the pairs
        // need (1.5 to 2.1 times here).
        EXPECT_LT(sums[1], 2.5 * sums[0]) << k << " ranks";
        if (rank == 0)
          printf("  pattern %s 3-D, %d ranks: %ld ghosts for %ld that pair (%.2f)\n", clustered ? "clustered" : "random",
                 k, sums[1], sums[0], (double)sums[1] / std::max(sums[0], 1L));
      }
      MPI_Comm_free(&comm);
    }
    MPI_Barrier(PETSC_COMM_WORLD);
  }
}

// --- Whole runs ------------------------------------------------------------------------------

struct Final {
  std::vector<double> x, v, e, alpha, alpha_u;  // alpha, alpha_u: the switches' (or empty)
  double speed = 0;  // the largest signal speed |v| + c
  PetscInt steps = 0;
  PetscBool kdk = PETSC_FALSE;  // -ts_type kdkbins: its counters (summed over the ranks)
  sphark::TimeBinStats bins;
  PetscBool mri = PETSC_FALSE;  // -ts_type mri: its counters (summed over the ranks)
  sphark::MultirateStats mr;
  PetscInt newton = 0, linear = 0;  // the TS's nonlinear (SNES) and linear (KSP) iterations
  PetscInt colours = 0;             // the coloured Jacobian's colours (0 without it)
  sphark::ProblemMprkSplit mprk;    // -ts_type mprk: its splits (ratio 0 without it) ...
  std::vector<double> mprk_class;   // ... and every particle's class in global order (1 fast)
};

// This rank's values (one per owned particle) of every particle in global order. Collective.
std::vector<double> GlobalOrder(MPI_Comm comm, const sphark::Problem &problem, const std::vector<int> &mine) {
  std::vector<double> v(mine.begin(), mine.end());
  int size;
  MPI_Comm_size(comm, &size);
  if (size > 1) EXPECT_EQ(sphark::GatherGlobalOrder(comm, problem.global_indices(), 1, &v), 0);
  return v;
}

// `sphark run -options_file options/SCENE.opts EXTRA` through a Problem on comm: the final
// state of every particle in global order.
void Run(MPI_Comm comm, const std::string &scene, const std::string &extra, Final *out) {
  ASSERT_EQ(PetscOptionsClear(nullptr), 0);
  const std::string file = std::string(SPHARK_SOURCE_DIR) + "/options/" + scene + ".opts";
  ASSERT_EQ(PetscOptionsInsertFile(PETSC_COMM_SELF, nullptr, file.c_str(), PETSC_TRUE), 0);
  ASSERT_EQ(PetscOptionsInsertString(nullptr, extra.c_str()), 0);
  sphark::Problem problem(comm);
  ASSERT_EQ(problem.SetFromOptions(), 0);
  ASSERT_EQ(problem.SetPhysicsFromOptions(), 0);
  char name[64] = "";
  PetscBool set;
  ASSERT_EQ(PetscOptionsGetString(nullptr, nullptr, "-scene", name, sizeof name, &set), 0);
  ASSERT_EQ(problem.SetScene(name), 0);
  ASSERT_EQ(problem.SetParticlesFromScene(), 0);
  ASSERT_EQ(problem.SetUp(), 0);
  Vec Y;
  TS ts;
  ASSERT_EQ(problem.CreateState(&Y), 0);
  ASSERT_EQ(TSCreate(comm, &ts), 0);
  ASSERT_EQ(problem.SetUpTS(ts, Y), 0);
  ASSERT_EQ(TSSetFromOptions(ts), 0);
  ASSERT_EQ(TSSolve(ts, Y), 0);
  ASSERT_EQ(TSGetStepNumber(ts, &out->steps), 0);
  ASSERT_EQ(sphark::GetTimeBinStats(ts, &out->bins, &out->kdk), 0);
  ASSERT_EQ(sphark::GetMultirateStats(ts, &out->mr, &out->mri), 0);
  ASSERT_EQ(TSGetSNESIterations(ts, &out->newton), 0);
  ASSERT_EQ(TSGetKSPIterations(ts, &out->linear), 0);
  {
    PetscInt evaluations, rebuilds;
    problem.ColouringStats(&evaluations, &out->colours, &rebuilds);
  }
  out->mprk = problem.mprk_split();
  if (out->mprk.ratio > 0) out->mprk_class = GlobalOrder(comm, problem, out->mprk.classes);
  sphark::ProblemStateView view;
  ASSERT_EQ(problem.ViewState(Y, &view), 0);
  out->x = view.parts.x;
  out->v = view.velocity;
  out->e = view.energy;
  out->alpha = view.alpha;
  out->alpha_u = view.alpha_u;
  for (size_t a = 0; a < view.aux.sound_speed.size(); ++a) {
    const double *v = &view.velocity[3 * a];
    out->speed = std::max(out->speed, std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) + view.aux.sound_speed[a]);
  }
  TSDestroy(&ts);
  VecDestroy(&Y);
}

// The largest differences of b from a: positions and energies relative to their largest
// magnitude, velocities relative to the largest signal speed |v| + c (in a sound wave v is a
// small perturbation whose forces are differences of O(P/h) terms, so max |v| is no scale),
// the switches' coefficients (O(1), at least 0) relative to their largest; *same: bit for bit.
struct Differences {
  double d[5] = {0, 0, 0, 0, 0};  // x, v / (|v| + c), e, alpha, alpha_u
  bool same = true;
};
Differences Compare(const Final &a, const Final &b) {
  Differences r;
  bool s[5];
  r.d[0] = RelDiff(a.x, b.x, &s[0]);
  r.d[2] = RelDiff(a.e, b.e, &s[2]);
  r.d[3] = RelDiff(a.alpha, b.alpha, &s[3]);
  r.d[4] = RelDiff(a.alpha_u, b.alpha_u, &s[4]);
  s[1] = a.v.size() == b.v.size();
  for (size_t i = 0; i < a.v.size() && i < b.v.size(); ++i) {
    r.d[1] = std::max(r.d[1], std::fabs(a.v[i] - b.v[i]) / a.speed);
    s[1] = s[1] && a.v[i] == b.v[i];
  }
  if (!s[1]) r.d[1] = std::max(r.d[1], a.v.size() == b.v.size() ? 0.0 : INFINITY);
  for (bool x : s) r.same = r.same && x;
  return r;
}

// Runs SCENE on 1 rank and on the first k ranks, k = 2 .. the launch's count, and compares the
// final states: every field to 1e-12 and the same number of steps. round_off_limited: a scene
// whose one-rank result itself moves by more than that under a perturbation at the rounding
// level of h (the h solve's stopping point: the same run at -sph_h_tol 2e-14 instead of 1e-13,
// which is what the rank count changes too, the h solve's guesses coming from the local set;
// e.g. the Cullen-Dehnen switch's shock indicator is 0 where div v >= 0, so a div v that
// rounding puts on either side of 0 moves alpha): each field then to 10 times that one-rank
// change, when it exceeds 1e-12. alpha_tol: the tolerance of the viscosity switch's alpha
// (its local target alpha_max S / (c^2 + S) has the slope alpha_max / c^2 at small S, large in
// a cold gas, and a jump at div v = 0).
void CompareRuns(const std::string &scene, const std::string &extra, bool round_off_limited = false,
                 double alpha_tol = 1e-12, bool iterations = false) {
  Final one;
  Run(PETSC_COMM_SELF, scene, extra, &one);
  double tol[5] = {1e-12, 1e-12, 1e-12, alpha_tol, 1e-12};
  Differences sens;
  if (round_off_limited) {
    Final moved;
    Run(PETSC_COMM_SELF, scene, extra + " -sph_h_tol 2e-14", &moved);
    sens = Compare(one, moved);
    for (int i = 0; i < 5; ++i) tol[i] = std::max(tol[i], 10 * sens.d[i]);
    if (WorldRank() == 0)
      std::printf("  run %-12s 1 rank at -sph_h_tol 2e-14 against 1e-13: x %.1e, v/(|v|+c) %.1e, e %.1e, "
                  "alpha %.1e, alpha_u %.1e\n",
                  scene.c_str(), sens.d[0], sens.d[1], sens.d[2], sens.d[3], sens.d[4]);
  }
  static const char *names[5] = {"positions", "velocities", "energies", "viscosity alpha", "conductivity alpha_u"};
  for (int k = 2; k <= WorldSize(); ++k) {
    MPI_Comm comm = FirstRanks(k);
    if (comm != MPI_COMM_NULL) {
      Final many;
      Run(comm, scene, extra, &many);
      const Differences r = Compare(one, many);
      for (int i = 0; i < 5; ++i) EXPECT_LE(r.d[i], tol[i]) << scene << " " << names[i] << " on " << k << " ranks";
      EXPECT_EQ(one.steps, many.steps) << scene << " on " << k << " ranks";
      // Individual time steps: the same active sets and levels (the same particle updates,
      // wake-ups and steps begun per level; the h solves are the active ones' list members, a
      // cost that depends on the lists' skin, so not compared).
      EXPECT_EQ(one.kdk, many.kdk);
      if (one.kdk && many.kdk) {
        EXPECT_EQ(one.bins.particle_updates, many.bins.particle_updates) << scene << " on " << k << " ranks";
        EXPECT_EQ(one.bins.woken, many.bins.woken) << scene << " on " << k << " ranks";
        EXPECT_EQ(one.bins.per_level, many.bins.per_level) << scene << " on " << k << " ranks";
        if (WorldRank() == 0)
          std::printf("  run %-12s %d ranks, kdkbins: %lld particle updates, %lld wake-ups (one rank: %lld, %lld)\n",
                      scene.c_str(), k, (long long)many.bins.particle_updates, (long long)many.bins.woken,
                      (long long)one.bins.particle_updates, (long long)one.bins.woken);
      }
      // TSMPRK: the same classes particle by particle, the same splits and rows of F computed.
      EXPECT_EQ(one.mprk.ratio, many.mprk.ratio) << scene << " on " << k << " ranks";
      if (one.mprk.ratio > 0) {
        EXPECT_EQ(one.mprk_class, many.mprk_class) << scene << ": the classes differ on " << k << " ranks";
        EXPECT_EQ(one.mprk.slow, many.mprk.slow) << scene << " on " << k << " ranks";
        EXPECT_EQ(one.mprk.buffer, many.mprk.buffer) << scene << " on " << k << " ranks";
        EXPECT_EQ(one.mprk.fast, many.mprk.fast) << scene << " on " << k << " ranks";
        EXPECT_EQ(one.mprk.updates, many.mprk.updates) << scene << " on " << k << " ranks";
        // The step is r min_a dt_a: h, hence dt_a, agrees to the h tolerance (1e-13), not bit for bit.
        EXPECT_NEAR(many.mprk.dt, one.mprk.dt, 1e-12 * one.mprk.dt) << scene << " on " << k << " ranks";
        size_t same = 0;
        for (size_t a = 0; a < one.mprk_class.size() && a < many.mprk_class.size(); ++a)
          same += one.mprk_class[a] == many.mprk_class[a];
        if (WorldRank() == 0)
          std::printf("  run %-12s %d ranks, mprk: slow %lld / buffer %lld / fast %lld, %lld particle updates, "
                      "%zu of %zu classes as on one rank (one rank: %lld / %lld / %lld, %lld)\n",
                      scene.c_str(), k, (long long)many.mprk.slow, (long long)many.mprk.buffer,
                      (long long)many.mprk.fast, (long long)many.mprk.updates, same, one.mprk_class.size(),
                      (long long)one.mprk.slow, (long long)one.mprk.buffer, (long long)one.mprk.fast,
                      (long long)one.mprk.updates);
      }
      // Rate classes: the same classes and steps (the same slow, fast and redone steps, woken
      // particles, F evaluations and rows of F per class; the particle counts are sums over
      // the ranks, each rank's own rows).
      EXPECT_EQ(one.mri, many.mri);
      if (one.mri && many.mri) {
        const sphark::MultirateStats &a = one.mr, &b = many.mr;
        EXPECT_EQ(a.slow_steps, b.slow_steps) << scene << " on " << k << " ranks";
        EXPECT_EQ(a.redone, b.redone) << scene << " on " << k << " ranks";
        EXPECT_EQ(a.woken, b.woken) << scene << " on " << k << " ranks";
        EXPECT_EQ(a.fast_steps, b.fast_steps) << scene << " on " << k << " ranks";
        EXPECT_EQ(a.slow_evals, b.slow_evals) << scene << " on " << k << " ranks";
        EXPECT_EQ(a.fast_evals, b.fast_evals) << scene << " on " << k << " ranks";
        EXPECT_EQ(a.particle_updates, b.particle_updates) << scene << " on " << k << " ranks";
        EXPECT_EQ(a.full_rhs_rows, b.full_rhs_rows) << scene << " on " << k << " ranks";
        for (int c = 0; c < sphark::kMaxClasses; ++c) {
          EXPECT_EQ(a.class_steps[c], b.class_steps[c]) << scene << " class " << c << " on " << k << " ranks";
          EXPECT_EQ(a.class_evals[c], b.class_evals[c]) << scene << " class " << c << " on " << k << " ranks";
          EXPECT_EQ(a.class_particles[c], b.class_particles[c]) << scene << " class " << c << " on " << k << " ranks";
        }
        if (WorldRank() == 0)
          std::printf("  run %-12s %d ranks, mri: %lld slow steps (%lld redone, %lld woken), %lld fast steps, "
                      "%lld particle updates (one rank: %lld, %lld, %lld, %lld, %lld)\n",
                      scene.c_str(), k, (long long)b.slow_steps, (long long)b.redone, (long long)b.woken,
                      (long long)b.fast_steps, (long long)b.particle_updates, (long long)a.slow_steps,
                      (long long)a.redone, (long long)a.woken, (long long)a.fast_steps, (long long)a.particle_updates);
      }
      if (iterations) {  // the same Newton and linear iterations (PC and Jacobian as one rank's)
        EXPECT_EQ(one.newton, many.newton) << scene << " Newton iterations on " << k << " ranks";
        EXPECT_EQ(one.linear, many.linear) << scene << " linear iterations on " << k << " ranks";
      }
      char switches[64] = "";
      if (!one.alpha.empty()) std::snprintf(switches, sizeof switches, ", alpha %.1e", r.d[3]);
      if (!one.alpha_u.empty())
        std::snprintf(switches + std::strlen(switches), sizeof switches - std::strlen(switches), ", alpha_u %.1e", r.d[4]);
      if (one.newton > 0)
        std::snprintf(switches + std::strlen(switches), sizeof switches - std::strlen(switches),
                      ", %lld/%lld Newton, %lld/%lld linear its", (long long)many.newton, (long long)one.newton,
                      (long long)many.linear, (long long)one.linear);
      if (one.colours > 0)
        std::snprintf(switches + std::strlen(switches), sizeof switches - std::strlen(switches), ", %lld/%lld colours",
                      (long long)many.colours, (long long)one.colours);
      if (WorldRank() == 0)
        std::printf("  run %-12s %d ranks, %lld steps: max rel. difference x %.1e, v/(|v|+c) %.1e, e %.1e%s%s\n",
                    scene.c_str(), k, (long long)many.steps, r.d[0], r.d[1], r.d[2], switches,
                    r.same ? " (bit for bit)" : "");
      MPI_Comm_free(&comm);
    }
    MPI_Barrier(PETSC_COMM_WORLD);
  }
  PetscOptionsClear(nullptr);
}

TEST(Parallel, Sod1DIndependentOfRanks) { CompareRuns("sod1d", "-scene_n 450 -ts_max_time 0.1"); }
TEST(Parallel, Sod3DIndependentOfRanks) { CompareRuns("sod3d", "-scene_nl 12 -ts_max_time 0.04"); }
TEST(Parallel, Sedov2DIndependentOfRanks) { CompareRuns("sedov2d", "-scene_n 32 -ts_max_time 0.01"); }
TEST(Parallel, SoundWaveIndependentOfRanks) { CompareRuns("soundwave1d", "-scene_n 64 -ts_max_time 0.3"); }
// SPHENIX's two switches, each a field of Y: the viscosity alpha (its rate reads the
// neighbours' accelerations, exchanged after the force pass) and the conductivity alpha_u. F
// with them agrees with one rank's to rounding (RhsEqualsOneRank); whole runs as far as the
// switch lets rounding grow: on one rank, -sph_h_tol 2e-14 instead of 1e-13 moves Sod 1-D's
// alpha by 1e-12 and Sod 3-D's by 1.7e-6 (an indicator that rounding puts on either side of
// div v = 0), and Sedov's alpha differs by up to 6.3e-12 on 3 ranks (1e-15 on 2 and 4).
TEST(Parallel, SwitchesSod1DIndependentOfRanks) {
  CompareRuns("sod1d", "-scene_n 450 -ts_max_time 0.1 -sph_av_switch cullen-dehnen -sph_ac_switch sphenix", true);
}
TEST(Parallel, SwitchesSedov2DIndependentOfRanks) {
  CompareRuns("sedov2d", "-scene_n 32 -ts_max_time 0.01 -sph_av_switch cullen-dehnen -sph_ac_switch sphenix",
              false, 1e-10);
}
TEST(Parallel, SwitchesSod3DIndependentOfRanks) {
  CompareRuns("sod3d", "-scene_nl 12 -ts_max_time 0.04 -sph_av_switch cullen-dehnen", true);
}
// IMEX (ARKODE's ARKStep, the implicit part by Newton-Krylov on the distributed Vec): heat
// conduction in a static medium, and viscosity with its heating in a moving one.
TEST(Parallel, ImexDiffusionIndependentOfRanks) { CompareRuns("diffusion1d", "-scene_n 200 -ts_max_time 0.05"); }
TEST(Parallel, ImexShearWaveIndependentOfRanks) { CompareRuns("shearwave2d", "-scene_n 16 -ts_max_time 0.02"); }

// Individual time steps (-ts_type kdkbins, F on an active subset with ghosts): Sedov 3-D as
// shipped (-ts_type auto picks kdkbins at CFL 0.2 on every rank count; SPHENIX's conductivity
// switch) and Sedov 2-D, explicitly, with and without SPHENIX's viscosity switch (its rate reads
// the neighbours' accelerations of their last kick, exchanged with the ghosts).
TEST(Parallel, KdkSedov3DIndependentOfRanks) { CompareRuns("sedov3d", "-scene_n 12 -ts_max_time 0.05"); }
TEST(Parallel, KdkSedov2DIndependentOfRanks) {
  CompareRuns("sedov2d", "-scene_n 32 -ts_max_time 0.02 -ts_type kdkbins -sph_cfl 0.2");
}
// Rate classes (-ts_type mri): Sedov 3-D at 12^3 (SPHENIX's conductivity switch as shipped) with
// two classes, where -mr_wake 1 makes one slow step be taken again for 48 woken particles, and
// with three classes at ratio 3. The classes come from reductions over the ranks (the smallest
// stable step, the cost estimate's level counts, the classes in use, the limiter's sweeps, the
// woken count): one left out gives other classes or steps on some rank count.
TEST(Parallel, MriSedov3DIndependentOfRanks) {
  CompareRuns("sedov3d", "-scene_n 12 -ts_max_time 0.05 -ts_type mri -sph_cfl 0.3 -mr_wake 1");
}
TEST(Parallel, MriThreeClassesSedov3DIndependentOfRanks) {
  CompareRuns("sedov3d", "-scene_n 12 -ts_max_time 0.05 -ts_type mri -sph_cfl 0.3 -mr_classes 3 -mr_ratio 3");
}
// IMEX-MRI: implicit conduction in the slowest class (the IFunction's frozen geometry from the
// current positions, its Newton-Krylov solves on the distributed Vec). The Newton iterations
// amplify the h solve's stopping point: one rank at -sph_h_tol 2e-14 instead of 1e-13 moves v by
// 3.9e-11, and 2 and 3 ranks by 2.7e-11 and 2.3e-11, so the comparison is round-off limited.
TEST(Parallel, ImexMriSedov3DIndependentOfRanks) {
  CompareRuns("sedov3d",
              "-scene_n 12 -ts_max_time 0.02 -ts_type mri -sph_cfl 0.3 -sph_conductivity 0.05 "
              "-sph_implicit_geometry current",
              true);
}
// MultirateMRI on DistributedActivePhysics with owners chosen here: x slabs of the periodic
// cube (halves on 2 ranks, halves and a rank that owns nothing on 3, thirds and an empty rank on
// 4), a hot spot (e 100 times the rest, 8 particles) just below x = 1/2, so that one rank holds every fast
// particle and the limiter must raise particles of its neighbour rank through pairs across the
// cut (a rank's own finest level is not the global one) and an empty rank takes part in every
// collective call. Final state to 1e-12 and the same counters as one rank's MultirateMRI.
void MriOwnersRun(MPI_Comm comm, const Particles &p, const std::vector<int> &owner, int classes,
                  std::vector<double> *final_y, sphark::MultirateStats *stats) {
  int rank;
  MPI_Comm_rank(comm, &rank);
  sphark::HydroOptions ho;
  ho.cfl = 0.3;
  sphark::MultirateOptions mo;
  mo.classes = classes;
  mo.wake_safety = 1;
  const int bs = p.layout.bs;
  std::vector<double> mass, y;
  std::vector<std::int64_t> gid;
  for (size_t a = 0; a < p.mass.size(); ++a)
    if (owner[a] == rank) {
      gid.push_back((std::int64_t)a);
      mass.push_back(p.mass[a]);
      y.insert(y.end(), &p.y[a * bs], &p.y[(a + 1) * bs]);
    }
  sphark::Hydro local;
  ASSERT_EQ(local.Setup(ho, p.box, {}, p.layout, true), 0);
  sphark::DistributedHydro dist;
  ASSERT_EQ(dist.Setup(comm, &local, ho, p.box, p.layout, mass, gid), 0);
  sphark::DistributedActivePhysics phys(&dist);
  Vec v;
  ASSERT_EQ(VecCreateMPI(comm, (PetscInt)y.size(), PETSC_DETERMINE, &v), 0);
  double *pv;
  ASSERT_EQ(VecGetArray(v, &pv), 0);
  std::copy(y.begin(), y.end(), pv);
  ASSERT_EQ(VecRestoreArray(v, &pv), 0);
  {
    sphark::MultirateMRI mri;
    ASSERT_EQ(mri.Setup(&phys, mo, v, 0.0), 0);
    ASSERT_EQ(mri.Evolve(0.02), 0);
    *stats = mri.stats();
    ASSERT_EQ(sphark::SumMultirateStats(phys, stats), 0);
  }
  // The rows in global order on every rank.
  const PetscScalar *pr;
  ASSERT_EQ(VecGetArrayRead(v, &pr), 0);
  std::vector<double> mine((size_t)p.mass.size() * bs, 0.0);
  for (size_t i = 0; i < gid.size(); ++i) std::copy(&pr[i * bs], &pr[(i + 1) * bs], &mine[(size_t)gid[i] * bs]);
  ASSERT_EQ(VecRestoreArrayRead(v, &pr), 0);
  final_y->resize(mine.size());
  MPI_Allreduce(mine.data(), final_y->data(), (int)mine.size(), MPI_DOUBLE, MPI_SUM, comm);
  VecDestroy(&v);
}

TEST(Parallel, MriOwnersAcrossTheFastRegion) {
  const int nl = 12, n = nl * nl * nl;
  Particles p;
  p.box.dim = 3;
  for (int k = 0; k < 3; ++k) p.box.periodic[k] = true;
  p.layout = sphark::StateLayout::Make(3, false, true, false);
  const int bs = p.layout.bs;
  p.y.assign((size_t)n * bs, 0.0);
  p.mass.assign(n, 1.0 / n);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  for (int a = 0; a < n; ++a) {
    const int idx[3] = {a % nl, (a / nl) % nl, a / (nl * nl)};
    double r2 = 0;
    for (int k = 0; k < 3; ++k) {
      const double x = (idx[k] + 0.5 + u(rng)) / nl;
      p.y[(size_t)a * bs + p.layout.r + k] = x;
      const double c = k == 0 ? 0.40 : 0.5;
      r2 += (x - c) * (x - c);
    }
    p.y[(size_t)a * bs + p.layout.e] = r2 < 0.09 * 0.09 ? 100.0 : 1.0;
  }
  for (int classes : {2, 3}) {
    std::vector<double> y1;
    sphark::MultirateStats s1;
    {
      std::vector<int> all(n, 0);
      MriOwnersRun(PETSC_COMM_SELF, p, all, classes, &y1, &s1);
    }
    for (int k = 2; k <= WorldSize(); ++k) {
      MPI_Comm comm = FirstRanks(k);
      if (comm != MPI_COMM_NULL) {
        const int slabs = std::max(2, k - 1);
        std::vector<int> owner(n);
        for (int a = 0; a < n; ++a)
          owner[a] = std::min(slabs - 1, (int)(p.y[(size_t)a * bs + p.layout.r] * slabs));
        std::vector<double> y;
        sphark::MultirateStats s;
        MriOwnersRun(comm, p, owner, classes, &y, &s);
        bool same;
        const double d = RelDiff(y1, y, &same);
        EXPECT_LE(d, 1e-12) << classes << " classes on " << k << " ranks";
        EXPECT_EQ(s1.slow_steps, s.slow_steps) << classes << " classes on " << k << " ranks";
        EXPECT_EQ(s1.redone, s.redone) << classes << " classes on " << k << " ranks";
        EXPECT_EQ(s1.woken, s.woken) << classes << " classes on " << k << " ranks";
        EXPECT_EQ(s1.fast_steps, s.fast_steps) << classes << " classes on " << k << " ranks";
        EXPECT_EQ(s1.particle_updates, s.particle_updates) << classes << " classes on " << k << " ranks";
        for (int c = 0; c < sphark::kMaxClasses; ++c)
          EXPECT_EQ(s1.class_particles[c], s.class_particles[c]) << classes << " classes, class " << c << " on " << k << " ranks";
        if (WorldRank() == 0)
          std::printf("  mri, hot spot at a rank cut, %d classes, %d ranks (%d slabs): %lld slow steps (%lld redone, "
                      "%lld woken), %lld fast steps, %lld particle updates, fast class %.1f (one rank: %lld, %lld, "
                      "%lld, %lld, %lld); state to %.1e%s\n",
                      classes, k, slabs, (long long)s.slow_steps, (long long)s.redone, (long long)s.woken,
                      (long long)s.fast_steps, (long long)s.particle_updates,
                      s.slow_steps ? (double)s.fast_particle_steps / s.slow_steps : 0.0, (long long)s1.slow_steps,
                      (long long)s1.redone, (long long)s1.woken, (long long)s1.fast_steps,
                      (long long)s1.particle_updates, d, same ? " (bit for bit)" : "");
        MPI_Comm_free(&comm);
      }
      MPI_Barrier(PETSC_COMM_WORLD);
    }
  }
}

TEST(Parallel, KdkSwitchesSedov2DIndependentOfRanks) {
  CompareRuns("sedov2d", "-scene_n 32 -ts_max_time 0.02 -ts_type kdkbins -sph_cfl 0.2 -sph_av_switch cullen-dehnen -sph_ac_switch sphenix");
}

// The IAD scheme with the viscosity on reconstructed velocities: each ghost's matrix C_a and
// velocity gradient come from its owner (a ghost's own gather set is cut at the layer's edge).
// The shipped files options/gresho.opts (Wendland C4, ARKODE at 1e-2) and options/kh2d.opts
// (quintic, Balsara, -ts_type auto choosing ARKODE at 1e-3), shortened.
// PETSc's TSMPRK on two classes (-ts_type mprk, src/problem/problem_mprk.cpp): the classes
// from the stable steps at the start, the buffer two hops around the fast class, every split's
// rows through DistributedHydro::RhsActive. Sedov 3-D (fast centre, buffer shell, slow rest)
// with 2a22, and Sedov 2-D with 2a32 (ratio 3) and p2 (every slow particle in one split).
TEST(Parallel, MprkSedov3DIndependentOfRanks) {
  CompareRuns("sedov3d", "-scene_n 12 -ts_max_time 0.02 -ts_type mprk -sph_cfl 0.3");
}
TEST(Parallel, MprkSedov2DIndependentOfRanks) {
  CompareRuns("sedov2d", "-scene_n 32 -ts_max_time 0.01 -ts_type mprk -ts_mprk_type 2a32 -sph_cfl 0.3");
  CompareRuns("sedov2d", "-scene_n 32 -ts_max_time 0.01 -ts_type mprk -ts_mprk_type p2 -sph_cfl 0.3");
}

TEST(Parallel, IadGreshoIndependentOfRanks) { CompareRuns("gresho", "-scene_n 16 -ts_max_time 0.3"); }
TEST(Parallel, IadKelvinHelmholtzIndependentOfRanks) { CompareRuns("kh2d", "-scene_n 16 -ts_max_time 0.2"); }

// The coloured finite-difference Jacobian (-sph_implicit_jacobian coloring) of a fully implicit
// type on the distributed matrix: backward Euler on Sod 1-D, GMRES with a Jacobi PC (ILU, the
// one-rank default, is block Jacobi ILU on several ranks: another preconditioner).
TEST(Parallel, ColouredJacobianIndependentOfRanks) {
  CompareRuns("sod1d", "-scene_n 198 -ts_type beuler -ts_max_time 0.02 -sph_implicit_jacobian coloring -pc_type jacobi",
              false, 1e-12, true);
}

// `sphark relax` (RelaxGlass on a communicator): a 2-D random start relaxed by damped SPH for
// 60 steps on 1 and on 2..4 ranks ends at the same positions (minimum-image differences, relative
// to the box) and the same density noise: to 1e-12, or to 10 times the one-rank run's own change
// when its h moves at its rounding level (-sph_h_tol 2e-14 instead of 1e-13), if that is larger
// (a random start's close pairs amplify rounding).
TEST(Parallel, GlassRelaxationIndependentOfRanks) {
  sphark::GlassOptions o;
  o.dim = 2;
  o.n = 24;
  o.max_steps = 60;
  o.v_tol = 0;
  o.monitor_every = 0;
  sphark::ParticleSet one, moved;
  sphark::GlassReport rep1, rep_moved;
  ASSERT_EQ(sphark::RelaxGlass(PETSC_COMM_SELF, o, &one, &rep1), 0);
  // The one-rank run's own sensitivity to h at its rounding level (as CompareRuns).
  auto max_dx = [&](const sphark::ParticleSet &a, const sphark::ParticleSet &b) {
    double dx = 0;
    for (PetscInt i = 0; i < a.size(); ++i)
      for (int d = 0; d < o.dim; ++d) {
        const double u = std::fabs(a.x[3 * (size_t)i + d] - b.x[3 * (size_t)i + d]);
        dx = std::max(dx, std::min(u, 1 - u));  // (the unit box)
      }
    return dx;
  };
  {
    sphark::GlassOptions p = o;
    p.h_tol = 2e-14;
    ASSERT_EQ(sphark::RelaxGlass(PETSC_COMM_SELF, p, &moved, &rep_moved), 0);
  }
  const double sens = max_dx(one, moved), sens_rms = std::fabs(rep_moved.rho_rms / rep1.rho_rms - 1);
  const double tol = std::max(1e-12, 10 * sens), tol_rms = std::max(1e-12, 10 * sens_rms);
  if (WorldRank() == 0)
    std::printf("  relax 2-D 24^2, 1 rank at h_tol 2e-14 against 1e-13: positions %.1e, rms density error %.1e\n",
                sens, sens_rms);
  for (int k = 2; k <= WorldSize(); ++k) {
    MPI_Comm comm = FirstRanks(k);
    if (comm != MPI_COMM_NULL) {
      sphark::ParticleSet many;
      sphark::GlassReport rep;
      ASSERT_EQ(sphark::RelaxGlass(comm, o, &many, &rep), 0);
      ASSERT_EQ(many.size(), one.size());
      const double dx = max_dx(one, many);
      const double drms = std::fabs(rep.rho_rms / rep1.rho_rms - 1);
      EXPECT_LE(dx, tol) << k << " ranks";
      EXPECT_LE(drms, tol_rms) << k << " ranks";
      EXPECT_EQ(rep.steps, rep1.steps) << k << " ranks";
      if (WorldRank() == 0)
        std::printf("  relax 2-D 24^2, %lld steps, %d ranks: positions to %.1e, rms density error %.4e (%.1e from one rank's)\n",
                    (long long)rep.steps, k, dx, rep.rho_rms, drms);
      MPI_Comm_free(&comm);
    }
    MPI_Barrier(PETSC_COMM_WORLD);
  }
}

// --- Migration ----------------------------------------------------------------------------

// A periodic 1-D gas advected at about one box length per unit time (a sound wave on a uniform
// flow): over t in [0, 2.4] in 24 segments every particle crosses every rank's slab more than
// twice. Between segments Problem::Migrate moves the particles to their new owners and
// restarts the TS; the one-rank run restarts its TS at the same times (TSReset), so both take
// the same steps.
void Advect(MPI_Comm comm, const char *type, double cfl, std::vector<double> *final_v, std::vector<double> *final_x,
            int *min_changes, int *migrations, double *conservation, double h_tol = 0) {
  const int n = 120;
  sphark::HydroInitialState s;
  s.parts.box.dim = 1;
  s.parts.box.len[0] = 1;
  s.parts.box.periodic[0] = true;
  s.parts.resize(n);
  s.velocity.assign(3 * n, 0.0);
  s.energy.assign(n, 1.0);
  for (int a = 0; a < n; ++a) {
    const double x = (a + 0.5) / n;
    s.parts.x[3 * a] = x;
    s.parts.mass[a] = 1.0 / n;
    s.velocity[3 * a] = 1 + 0.01 * std::sin(2 * M_PI * x);
    s.energy[a] = 1 + 0.01 * std::sin(2 * M_PI * x);
  }
  sphark::HydroOptions ho;
  ho.gamma = 5.0 / 3.0;
  if (cfl > 0) ho.cfl = cfl;
  if (h_tol > 0) ho.h_tol = h_tol;
  sphark::Problem problem(comm);
  ASSERT_EQ(problem.SetPhysics(ho), 0);
  ASSERT_EQ(problem.SetParticles(s), 0);
  ASSERT_EQ(problem.SetUp(), 0);
  const bool mprk = std::strcmp(type, TSMPRK) == 0;
  if (mprk) {  // uniform stable steps: fixed classes, the particles first at 1/4 <= x < 1/2 fast
    std::vector<int> cls;
    for (auto g : problem.global_indices()) cls.push_back(g >= n / 4 && g < n / 2);
    ASSERT_EQ(problem.SetMprkClasses(cls), 0);
  }
  Vec Y;
  TS ts;
  ASSERT_EQ(problem.CreateState(&Y), 0);
  ASSERT_EQ(TSCreate(comm, &ts), 0);
  ASSERT_EQ(TSSetType(ts, TSRK), 0);
  ASSERT_EQ(problem.SetUpTS(ts, Y), 0);
  ASSERT_EQ(TSSetType(ts, type), 0);  // after SetUpTS, which registers sphark's types
  ASSERT_EQ(TSSetFromOptions(ts), 0);
  int size;
  MPI_Comm_size(comm, &size);
  std::vector<int> owner_prev, changes(n, 0);
  auto owners = [&](std::vector<int> *own) {
    const auto &gid = problem.global_indices();
    std::vector<int> mine(n, -1), all(n);
    int rank;
    MPI_Comm_rank(comm, &rank);
    for (auto g : gid) mine[g] = rank;
    MPI_Allreduce(mine.data(), all.data(), n, MPI_INT, MPI_MAX, comm);
    *own = all;
  };
  owners(&owner_prev);
  *migrations = 0;
  *conservation = 0;
  sphark::Problem::MigrateOptions mo;
  for (int k = 1; k <= 24; ++k) {
    ASSERT_EQ(TSSetMaxTime(ts, 0.1 * k), 0);
    ASSERT_EQ(TSSolve(ts, Y), 0);
    sphark::ProblemTotals before, after;
    ASSERT_EQ(problem.Totals(Y, &before), 0);
    PetscBool moved = PETSC_FALSE;
    if (size > 1) {
      ASSERT_EQ(problem.Migrate(ts, &Y, mo, &moved), 0);
    } else if (!mprk) {  // the same restart as a migration's (TSMPRK: one step, a fixed step
                         // and no history, so a restart changes nothing; its splits are the
                         // Problem's, set again by Migrate only)
      PetscReal t, dt;
      PetscInt step;
      TSGetTime(ts, &t), TSGetTimeStep(ts, &dt), TSGetStepNumber(ts, &step);
      ASSERT_EQ(TSReset(ts), 0);
      TSSetSolution(ts, Y), TSSetTime(ts, t), TSSetTimeStep(ts, dt), TSSetStepNumber(ts, step);
    }
    ASSERT_EQ(problem.Totals(Y, &after), 0);
    // The move itself changes nothing but the order of the sums.
    *conservation = std::max({*conservation, std::fabs(after.mass - before.mass) / before.mass,
                              std::fabs(after.momentum[0] - before.momentum[0]) / std::fabs(before.momentum[0]),
                              std::fabs(after.energy() - before.energy()) / before.energy()});
    *migrations += moved ? 1 : 0;
    std::vector<int> now;
    owners(&now);
    for (int a = 0; a < n; ++a) {
      EXPECT_GE(now[a], 0) << "particle " << a << " has no owner after segment " << k;
      changes[a] += now[a] != owner_prev[a];
    }
    owner_prev = now;
  }
  *min_changes = *std::min_element(changes.begin(), changes.end());
  sphark::ProblemStateView view;
  ASSERT_EQ(problem.ViewState(Y, &view), 0);
  *final_v = view.velocity;
  *final_x = view.parts.x;
  TSDestroy(&ts);
  VecDestroy(&Y);
}

// type: the TS type (kdkbins: a new time line in every segment, all bins synchronised at its
// end, where the particles migrate), cfl its -sph_cfl (0: the default). round_off_limited: the
// final state to 10 times the one-rank run's own change when its h moves at its rounding level
// (h_tol 2e-14 instead of 1e-13, as CompareRuns), when that exceeds 1e-12.
void MigrationMatchesOneRank(const char *type, double cfl, bool round_off_limited = false) {
  ASSERT_EQ(PetscOptionsClear(nullptr), 0);
  std::vector<double> v1, x1;
  int changes1, migrations1;
  double cons1;
  Advect(PETSC_COMM_SELF, type, cfl, &v1, &x1, &changes1, &migrations1, &cons1);
  double tol_v = 1e-12, tol_x = 1e-12;
  if (round_off_limited) {
    std::vector<double> v2, x2;
    int changes2, migrations2;
    double cons2;
    Advect(PETSC_COMM_SELF, type, cfl, &v2, &x2, &changes2, &migrations2, &cons2, 2e-14);
    bool sv, sx;
    const double sens_v = RelDiff(v1, v2, &sv), sens_x = RelDiff(x1, x2, &sx);
    tol_v = std::max(tol_v, 10 * sens_v);
    tol_x = std::max(tol_x, 10 * sens_x);
    if (WorldRank() == 0)
      std::printf("  advection (%s) 1 rank at h_tol 2e-14 against 1e-13: x %.1e, v %.1e\n", type, sens_x, sens_v);
  }
  for (int k = 2; k <= WorldSize(); ++k) {
    MPI_Comm comm = FirstRanks(k);
    if (comm != MPI_COMM_NULL) {
      std::vector<double> v, x;
      int changes, migrations;
      double cons;
      Advect(comm, type, cfl, &v, &x, &changes, &migrations, &cons);
      bool sv, sx;
      const double dv = RelDiff(v1, v, &sv), dx = RelDiff(x1, x, &sx);
      EXPECT_LE(dv, tol_v) << k << " ranks";
      EXPECT_LE(dx, tol_x) << k << " ranks";
      EXPECT_GE(changes, 2) << "every particle should change owner at least twice on " << k << " ranks";
      EXPECT_LE(cons, 1e-14) << "mass, momentum, energy across the migrations on " << k << " ranks";
      if (WorldRank() == 0)
        std::printf("  advection (%s) %d ranks: %d migrations, each particle changed owner >= %d times, totals "
                    "across migrations to %.1e, final x %.1e v %.1e from one rank%s\n",
                    type, k, migrations, changes, cons, dx, dv, sv && sx ? " (bit for bit)" : "");
      MPI_Comm_free(&comm);
    }
    MPI_Barrier(PETSC_COMM_WORLD);
  }
}

TEST(Parallel, MigrationConservesAndMatchesOneRank) { MigrationMatchesOneRank(TSRK, 0); }
TEST(Parallel, KdkMigrationConservesAndMatchesOneRank) { MigrationMatchesOneRank("kdkbins", 0.25); }
TEST(Parallel, MriMigrationConservesAndMatchesOneRank) { MigrationMatchesOneRank("mri", 0.3, true); }
TEST(Parallel, MprkMigrationConservesAndMatchesOneRank) { MigrationMatchesOneRank(TSMPRK, 0); }

}  // namespace
