// The SPH right-hand side against brute force and exact identities:
//  * F from the tree traversal equals an O(N^2) evaluation of the same formulas;
//  * sum_a m_a dv_a/dt = 0 (momentum) and dE/dt = sum_a m_a (v_a . dv_a/dt + de_a/dt) = 0 with
//    summation density, to round-off;
//  * h_a = eta (m_a / rho_a)^(1/d) holds to the h tolerance; F is pure; threads change nothing;
//  * a uniform lattice at rest has density 1 and no acceleration.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <random>
#include <vector>

#include "conservation_sums.hpp"
#include "sphark/hydro.hpp"

using namespace sphark;

namespace {

struct Problem {
  Box box;
  StateLayout layout;
  std::vector<double> mass, y;
};

Problem RandomProblem(int dim, PetscInt n, bool periodic, bool energy, bool continuity,
                      unsigned seed) {
  Problem p;
  p.box.dim = dim;
  for (int k = 0; k < 3; ++k) {
    p.box.lo[k] = k < dim ? -0.3 * k : 0;
    p.box.len[k] = k < dim ? 1.0 + 0.25 * k : 0;
    p.box.periodic[k] = periodic && k < dim;
  }
  p.layout = StateLayout::Make(dim, continuity, energy);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  p.mass.resize(n);
  p.y.assign(n * p.layout.bs, 0);
  double volume = 1;
  for (int k = 0; k < dim; ++k) volume *= p.box.len[k];
  for (PetscInt a = 0; a < n; ++a) {
    p.mass[a] = volume / n * (0.7 + 0.6 * u(rng));
    double *ya = &p.y[a * p.layout.bs];
    for (int k = 0; k < dim; ++k) {
      ya[p.layout.r + k] = p.box.lo[k] + p.box.len[k] * u(rng);
      ya[p.layout.v + k] = u(rng) - 0.5;
    }
    if (continuity) ya[p.layout.rho] = 0.8 + 0.4 * u(rng);
    if (energy) ya[p.layout.e] = 1 + u(rng);
  }
  return p;
}

HydroOptions AllPhysicsOn() {
  HydroOptions o;
  o.gamma = 1.4;
  o.av_alpha = 1;
  o.av_beta = 2;
  o.ac_alpha = 1;
  o.av_switch = ViscositySwitch::kBalsara;
  return o;
}

// O(N^2) evaluation of the same equations, with h by bisection over all particles.
std::vector<double> BruteForceRhs(const Problem &p, const HydroOptions &o, const Kernel &kern,
                                  double eta) {
  const PetscInt n = (PetscInt)p.mass.size();
  const int d = p.box.dim, bs = p.layout.bs;
  auto X = [&](PetscInt a, int k) { return p.box.wrap(k, p.y[a * bs + p.layout.r + k]); };
  auto V = [&](PetscInt a, int k) { return p.y[a * bs + p.layout.v + k]; };
  std::vector<double> r(n * n), h(n), rho(n), omega(n, 1), P(n), c(n), e(n, 0), f(n, 1);
  for (PetscInt a = 0; a < n; ++a)
    for (PetscInt b = 0; b < n; ++b) {
      double s = 0;
      for (int k = 0; k < d; ++k) s += std::pow(p.box.delta(k, X(a, k), X(b, k)), 2);
      r[a * n + b] = std::sqrt(s);
    }
  for (PetscInt a = 0; a < n; ++a) {
    auto sum = [&](double hh, double *drho) {
      double s = 0, ds = 0;
      for (PetscInt b = 0; b < n; ++b) {
        s += p.mass[b] * kern.W(r[a * n + b], hh);
        ds += p.mass[b] * kern.dWdh(r[a * n + b], hh);
      }
      if (drho) *drho = ds;
      return s;
    };
    if (p.layout.HasDensity()) {
      rho[a] = p.y[a * bs + p.layout.rho];
      h[a] = eta * std::pow(p.mass[a] / rho[a], 1.0 / d);
    } else {
      // g(h) = rho(h) - m (eta/h)^d changes sign once: bisect to the last bit.
      double lo = 1e-6, hi = 1.0;
      while (sum(hi, nullptr) - p.mass[a] * std::pow(eta / hi, d) < 0) hi *= 2;
      for (int it = 0; it < 200; ++it) {
        const double mid = 0.5 * (lo + hi);
        (sum(mid, nullptr) - p.mass[a] * std::pow(eta / mid, d) < 0 ? lo : hi) = mid;
      }
      h[a] = 0.5 * (lo + hi);
      double drho;
      rho[a] = sum(h[a], &drho);
      omega[a] = 1 + h[a] / (d * rho[a]) * drho;
    }
    if (p.layout.HasEnergy()) {
      e[a] = p.y[a * bs + p.layout.e];
      P[a] = (o.gamma - 1) * rho[a] * e[a];
      c[a] = std::sqrt(o.gamma * P[a] / rho[a]);
    } else {
      P[a] = o.cs * o.cs * rho[a];
      c[a] = o.cs;
    }
  }
  if (o.av_switch == ViscositySwitch::kBalsara)
    for (PetscInt a = 0; a < n; ++a) {
      double div = 0, curl[3] = {0, 0, 0};
      for (PetscInt b = 0; b < n; ++b) {
        const double rr = r[a * n + b];
        if (b == a || rr >= h[a]) continue;
        double dx[3] = {0, 0, 0}, dv[3] = {0, 0, 0};
        for (int k = 0; k < d; ++k) {
          dx[k] = p.box.delta(k, X(a, k), X(b, k));
          dv[k] = V(a, k) - V(b, k);
        }
        const double g = p.mass[b] * kern.dWdr(rr, h[a]) / rr;
        div -= g * (dv[0] * dx[0] + dv[1] * dx[1] + dv[2] * dx[2]);
        curl[0] -= g * (dv[1] * dx[2] - dv[2] * dx[1]);
        curl[1] -= g * (dv[2] * dx[0] - dv[0] * dx[2]);
        curl[2] -= g * (dv[0] * dx[1] - dv[1] * dx[0]);
      }
      const double ad = std::fabs(div) / rho[a];
      const double ac = std::sqrt(curl[0] * curl[0] + curl[1] * curl[1] + curl[2] * curl[2]) / rho[a];
      f[a] = ad / (ad + ac + 1e-4 * c[a] / h[a]);
    }
  std::vector<double> F(n * bs, 0);
  for (PetscInt a = 0; a < n; ++a) {
    double acc[3] = {0, 0, 0}, dedt = 0, drho = 0;
    for (PetscInt b = 0; b < n; ++b) {
      const double rr = r[a * n + b];
      if (b == a || rr == 0) continue;
      double dx[3] = {0, 0, 0}, dv[3] = {0, 0, 0}, vr = 0;
      for (int k = 0; k < d; ++k) {
        dx[k] = p.box.delta(k, X(a, k), X(b, k));
        dv[k] = V(a, k) - V(b, k);
        vr += dv[k] * dx[k];
      }
      const double ga = kern.dWdr(rr, h[a]) / rr, gb = kern.dWdr(rr, h[b]) / rr;
      const double pa = P[a] / (omega[a] * rho[a] * rho[a]);
      const double pb = P[b] / (omega[b] * rho[b] * rho[b]);
      const double rho_ab = 0.5 * (rho[a] + rho[b]), w = vr / rr;
      double pi = 0;
      if (w < 0) pi = -0.5 * o.av_alpha * 0.5 * (f[a] + f[b]) * (c[a] + c[b] - o.av_beta * w) * w / rho_ab;
      const double gbar = 0.5 * (ga + gb);
      for (int k = 0; k < d; ++k)
        acc[k] -= p.mass[b] * (pa * ga + pb * gb + pi * gbar) * dx[k];
      dedt += p.mass[b] * (pa * vr * ga + 0.5 * pi * vr * gbar);
      drho += p.mass[b] * vr * ga;
      if (p.layout.HasEnergy() && o.ac_alpha > 0)
        dedt += p.mass[b] * o.ac_alpha * std::sqrt(std::fabs(P[a] - P[b]) / rho_ab) * (e[a] - e[b]) /
                rho_ab * gbar * rr;
    }
    for (int k = 0; k < d; ++k) {
      F[a * bs + p.layout.r + k] = V(a, k);
      F[a * bs + p.layout.v + k] = acc[k];
    }
    if (p.layout.HasDensity()) F[a * bs + p.layout.rho] = drho;
    if (p.layout.HasEnergy()) F[a * bs + p.layout.e] = dedt;
  }
  return F;
}

double MaxAbs(const std::vector<double> &v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::fabs(x));
  return m;
}

}  // namespace

class HydroBruteForce : public ::testing::TestWithParam<std::tuple<int, bool, bool, bool>> {};

TEST_P(HydroBruteForce, TraversalEqualsAllPairsSum) {
  const auto [dim, periodic, energy, continuity] = GetParam();
  const PetscInt n = dim == 1 ? 120 : dim == 2 ? 300 : 500;
  Problem p = RandomProblem(dim, n, periodic, energy, continuity, 11 + dim);
  HydroOptions o = AllPhysicsOn();
  if (!energy) o.eos = EquationOfState::kIsothermal;
  if (continuity) o.density = DensityMethod::kContinuity;
  Hydro hydro;
  ASSERT_EQ(hydro.Setup(o, p.box, p.mass, p.layout), 0);
  std::vector<double> f(p.y.size());
  ASSERT_EQ(hydro.Rhs(p.y.data(), f.data()), 0);
  const std::vector<double> ref = BruteForceRhs(p, o, hydro.kernel(), hydro.eta());
  // Compare each field against its own scale.
  const int bs = p.layout.bs;
  for (int c = 0; c < bs; ++c) {
    double scale = 0, err = 0;
    for (PetscInt a = 0; a < n; ++a) {
      scale = std::max(scale, std::fabs(ref[a * bs + c]));
      err = std::max(err, std::fabs(f[a * bs + c] - ref[a * bs + c]));
    }
    EXPECT_LE(err, 1e-12 * scale) << "component " << c << " of " << bs << ", dim " << dim;
  }
}

INSTANTIATE_TEST_SUITE_P(
    AllCases, HydroBruteForce,
    ::testing::Values(std::make_tuple(1, true, true, false), std::make_tuple(2, true, true, false),
                      std::make_tuple(3, true, true, false), std::make_tuple(2, false, true, false),
                      std::make_tuple(3, false, false, false), std::make_tuple(2, true, true, true),
                      std::make_tuple(3, true, false, true)));

TEST(Hydro, ConservesMomentumAndEnergyToRoundOff) {
  for (int dim = 1; dim <= 3; ++dim)
    for (bool periodic : {true, false}) {
      Problem p = RandomProblem(dim, 800, periodic, true, false, 3 + dim);
      Hydro hydro;
      ASSERT_EQ(hydro.Setup(AllPhysicsOn(), p.box, p.mass, p.layout), 0);
      std::vector<double> f(p.y.size());
      ASSERT_EQ(hydro.Rhs(p.y.data(), f.data()), 0);
      const int bs = p.layout.bs;
      const testutil::ConservationSums c = testutil::SumRates(p.layout, p.mass, p.y.data(), f.data());
      const double *mom = c.momentum;
      const double mom_scale = c.momentum_scale, dE = c.energy, dE_scale = c.energy_scale;
      for (int k = 0; k < dim; ++k)
        EXPECT_LT(std::fabs(mom[k]), 1e-12 * mom_scale) << "dim " << dim << " axis " << k;
      EXPECT_LT(std::fabs(dE), 1e-10 * dE_scale) << "dim " << dim << " periodic " << periodic;
      std::printf("dim %d periodic %d: |sum m a| / sum |m a| = %.2e, |dE/dt| / scale = %.2e\n",
                  dim, periodic, std::fabs(mom[0]) / mom_scale, std::fabs(dE) / dE_scale);
    }
}

TEST(Hydro, SmoothingLengthSatisfiesItsDefinition) {
  Problem p = RandomProblem(3, 2000, true, true, false, 5);
  HydroOptions o = AllPhysicsOn();
  Hydro hydro;
  ASSERT_EQ(hydro.Setup(o, p.box, p.mass, p.layout), 0);
  HydroAuxiliaries aux;
  ASSERT_EQ(hydro.Auxiliaries(p.y.data(), &aux), 0);
  double worst = 0;
  for (PetscInt a = 0; a < 2000; ++a)
    worst = std::max(worst, std::fabs(aux.h[a] / (hydro.eta() * std::cbrt(p.mass[a] / aux.rho[a])) - 1));
  EXPECT_LT(worst, 1e-12);
  EXPECT_NEAR(hydro.eta(), 2.254, 0.001) << "SWIFT's eta for the cubic spline in 3-D";
}

TEST(Hydro, IsPureAndThreadIndependent) {
  Problem p = RandomProblem(3, 6000, true, true, false, 9);
  Problem q = RandomProblem(3, 6000, true, true, false, 10);
  Hydro hydro;
  ASSERT_EQ(hydro.Setup(AllPhysicsOn(), p.box, p.mass, p.layout), 0);
  std::vector<double> f1(p.y.size()), f2(p.y.size()), f3(p.y.size()), g(p.y.size());
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  ASSERT_EQ(hydro.Rhs(p.y.data(), f1.data()), 0);
  omp_set_num_threads(std::max(2, threads));
  ASSERT_EQ(hydro.Rhs(q.y.data(), g.data()), 0);  // another state in between
  ASSERT_EQ(hydro.Rhs(p.y.data(), f2.data()), 0);
  ASSERT_EQ(hydro.Rhs(p.y.data(), f3.data()), 0);
  omp_set_num_threads(threads);
  EXPECT_EQ(f1, f2) << "1 thread and 2 threads must agree bit for bit";
  EXPECT_EQ(f2, f3) << "F must not depend on earlier calls";
}

TEST(Hydro, UniformLatticeAtRestIsInEquilibrium) {
  for (int dim = 1; dim <= 3; ++dim) {
    const PetscInt side = dim == 1 ? 64 : dim == 2 ? 32 : 12;
    Problem p;
    p.box.dim = dim;
    for (int k = 0; k < dim; ++k) p.box.periodic[k] = true;
    p.layout = StateLayout::Make(dim, false, true);
    PetscInt n = 1;
    for (int k = 0; k < dim; ++k) n *= side;
    p.mass.assign(n, 1.0 / n);
    p.y.assign(n * p.layout.bs, 0);
    for (PetscInt a = 0; a < n; ++a) {
      PetscInt rest = a;
      for (int k = 0; k < dim; ++k, rest /= side)
        p.y[a * p.layout.bs + k] = (rest % side + 0.5) / side;
      p.y[a * p.layout.bs + p.layout.e] = 1.5;
    }
    Hydro hydro;
    ASSERT_EQ(hydro.Setup(AllPhysicsOn(), p.box, p.mass, p.layout), 0);
    std::vector<double> f(p.y.size());
    ASSERT_EQ(hydro.Rhs(p.y.data(), f.data()), 0);
    double rho_err = 0;
    for (double rho : hydro.last().rho) rho_err = std::max(rho_err, std::fabs(rho - 1));
    EXPECT_LT(rho_err, 0.01) << "dim " << dim;
    EXPECT_LT(MaxAbs(f), 1e-10) << "dim " << dim << ": a lattice at rest has no forces";
  }
}

// Verlet lists reused between calls give F bit for bit equal to a search at every call
// (-sph_neighbour_skin 0), over a sequence of slightly moved states, some particles crossing a
// periodic face, then a move past the skin, and an expansion (h grows); the reused lists are
// rebuilt exactly when the skin criterion requires it. Run with 2 threads for the reused lists
// and 1 for the fresh ones: thread counts must not matter either.
TEST(Hydro, ReusedNeighbourListsEqualFreshSearch) {
  Problem p = RandomProblem(3, 6000, true, true, false, 11);
  const int bs = p.layout.bs;
  // Particle 0 just below the upper x face, moving up: it crosses during the small moves.
  p.y[p.layout.r] = p.box.lo[0] + p.box.len[0] - 1e-4;
  p.y[p.layout.v] = 0.4;
  HydroOptions reuse_opts = AllPhysicsOn(), fresh_opts = AllPhysicsOn();
  reuse_opts.neighbour_skin = 0.2;
  fresh_opts.neighbour_skin = 0;
  Hydro reuse, fresh;
  ASSERT_EQ(reuse.Setup(reuse_opts, p.box, p.mass, p.layout), 0);
  ASSERT_EQ(fresh.Setup(fresh_opts, p.box, p.mass, p.layout), 0);
  const int threads = omp_get_max_threads();
  std::vector<double> y = p.y, f1(y.size()), f2(y.size());
  auto drift = [&](double dt) {
    for (PetscInt a = 0; a < 6000; ++a)
      for (int k = 0; k < 3; ++k) y[a * bs + p.layout.r + k] += dt * y[a * bs + p.layout.v + k];
  };
  auto compare = [&](const char *what) {
    omp_set_num_threads(1);
    ASSERT_EQ(fresh.Rhs(y.data(), f1.data()), 0);
    omp_set_num_threads(std::max(2, threads));
    ASSERT_EQ(reuse.Rhs(y.data(), f2.data()), 0);
    omp_set_num_threads(threads);
    EXPECT_EQ(f1, f2) << what << ": reused lists must give the F of a fresh search";
    EXPECT_EQ(fresh.last().h, reuse.last().h) << what;
    EXPECT_EQ(fresh.gather().offset, reuse.gather().offset) << what;
    EXPECT_EQ(fresh.gather().index, reuse.gather().index) << what;
    EXPECT_EQ(fresh.scatter().index, reuse.scatter().index) << what;
  };
  compare("initial state");
  const PetscInt built = reuse.rebuilds();
  EXPECT_GE(built, 1);
  // Small moves (at most 0.0009 per step, against a skin of 0.2 h >= 0.015): lists reused.
  bool crossed = false;
  for (int step = 0; step < 4; ++step) {
    drift(0.001);
    crossed = crossed || y[p.layout.r] >= p.box.lo[0] + p.box.len[0];
    compare("small move");
  }
  EXPECT_TRUE(crossed) << "particle 0 should have crossed the periodic face";
  EXPECT_EQ(reuse.rebuilds(), built) << "small moves must not rebuild the lists";
  EXPECT_GE(fresh.rebuilds(), 5) << "skin 0 rebuilds at every call";
  // The same state again: nothing moved, nothing rebuilt.
  compare("repeated state");
  EXPECT_EQ(reuse.rebuilds(), built);
  // A move past the skin (up to 0.04): must rebuild.
  drift(0.05);
  compare("large move");
  EXPECT_GT(reuse.rebuilds(), built) << "a move past the skin must rebuild the lists";
  const PetscInt built2 = reuse.rebuilds();
  // Expansion by 8% about the centre of the box with tiny moves: h grows past the lists.
  for (PetscInt a = 0; a < 6000; ++a)
    for (int k = 0; k < 3; ++k) {
      double &x = y[a * bs + p.layout.r + k];
      const double c = p.box.lo[k] + 0.5 * p.box.len[k];
      x = c + 1.08 * (p.box.wrap(k, x) - c);
    }
  compare("expansion");
  EXPECT_GT(reuse.rebuilds(), built2) << "h growing past the skin must rebuild the lists";
}
