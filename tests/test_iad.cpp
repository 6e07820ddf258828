// The IAD scheme (-sph_scheme iad, src/physics/schemes/iad/) against exact properties:
//  * the IAD gradient C_a sum_b V_b (f_b - f_a) (x_b - x_a) W_ab reproduces every linear field
//    to round-off on a random (disordered) particle set with random volumes, 1-, 2-, 3-D, at
//    every particle, including those at the edge of an open box;
//  * total momentum and energy are conserved to round-off by F with every term on (viscosity,
//    Balsara switch, conductivity, reconstruction), periodic and open, 1-, 2-, 3-D;
//  * with -sph_av_reconstruct the viscosity vanishes (to round-off) in a linear velocity field
//    that converges, where the unreconstructed one does not; at a velocity jump (colliding
//    streams) it stays on;
//  * the van Leer limiter's values.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "physics/schemes/iad/iad_iact.hpp"
#include "conservation_sums.hpp"
#include "sphark/hydro.hpp"
#include "sphark/kernel.hpp"

using namespace sphark;

namespace {

struct Problem {
  Box box;
  StateLayout layout;
  std::vector<double> mass, y;
};

// n random particles in a box of sides 1, 1.25, 1.5 (periodic or open), random masses,
// velocities, energies.
Problem RandomProblem(int dim, PetscInt n, bool periodic, unsigned seed) {
  Problem p;
  p.box.dim = dim;
  for (int k = 0; k < 3; ++k) {
    p.box.lo[k] = 0;
    p.box.len[k] = k < dim ? 1.0 + 0.25 * k : 0;
    p.box.periodic[k] = periodic && k < dim;
  }
  p.layout = StateLayout::Make(dim, false, true);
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
    ya[p.layout.e] = 1 + u(rng);
  }
  return p;
}

HydroOptions Iad(bool reconstruct) {
  HydroOptions o;
  o.scheme = Scheme::kIad;
  o.av_reconstruct = reconstruct ? PETSC_TRUE : PETSC_FALSE;
  o.gamma = 1.4;
  return o;
}

// The linearly exact gradient on one particle set, through the pure functions.
template <int D>
double LinearFieldError(unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  const int n = 400;
  std::vector<double> x(3 * n, 0.0), vol(n);
  for (int a = 0; a < n; ++a) {
    for (int k = 0; k < D; ++k) x[3 * a + k] = u(rng);
    vol[a] = (0.5 + u(rng)) / n;
  }
  // A linear vector field f = f0 + G x with a random G.
  double G[3][3] = {}, f0[3] = {};
  for (int i = 0; i < D; ++i) {
    f0[i] = u(rng) - 0.5;
    for (int j = 0; j < D; ++j) G[i][j] = 4 * (u(rng) - 0.5);
  }
  auto field = [&](int a, int i) {
    double s = f0[i];
    for (int j = 0; j < D; ++j) s += G[i][j] * x[3 * a + j];
    return s;
  };
  Kernel kernel;
  EXPECT_EQ(Kernel::Create("wendland4", D, &kernel), 0);
  const double h = D == 1 ? 0.05 : D == 2 ? 0.2 : 0.35;
  double err = 0, scale = 0;
  for (int a = 0; a < n; ++a) {
    double tau[iad::kMat] = {}, B[iad::kMat] = {}, C[iad::kMat], grad[iad::kMat];
    for (int b = 0; b < n; ++b) {
      double dx[3] = {0, 0, 0}, r2 = 0;
      for (int k = 0; k < D; ++k) {
        dx[k] = x[3 * a + k] - x[3 * b + k];
        r2 += dx[k] * dx[k];
      }
      const double q = std::sqrt(r2) / h;
      if (b == a || q >= 1) continue;
      double f, df;
      kernel.profile(q, &f, &df);
      const double v_w = vol[b] * kernel.sigma() / std::pow(h, D) * f;
      iad::AddMatrixTerm<D>(v_w, dx, tau);
      double dfab[3] = {0, 0, 0};
      for (int i = 0; i < D; ++i) dfab[i] = field(a, i) - field(b, i);
      iad::AddGradientTerm<D>(v_w, dfab, dx, B);
    }
    EXPECT_TRUE(iad::InvertMatrix<D>(tau, C)) << "particle " << a;
    iad::IadGradient<D>(B, C, grad);
    for (int i = 0; i < D; ++i)
      for (int j = 0; j < D; ++j) {
        err = std::max(err, std::fabs(grad[3 * i + j] - G[i][j]));
        scale = std::max(scale, std::fabs(G[i][j]));
      }
  }
  return err / scale;
}

// Velocity of particle a set to v0 + U x (a linear field), returned per particle in y.
void SetLinearVelocity(Problem &p, const double (&U)[3][3]) {
  const int bs = p.layout.bs, d = p.box.dim;
  for (size_t a = 0; a < p.mass.size(); ++a)
    for (int i = 0; i < d; ++i) {
      double v = 0.1 * (i + 1);
      for (int j = 0; j < d; ++j) v += U[i][j] * p.y[a * bs + p.layout.r + j];
      p.y[a * bs + p.layout.v + i] = v;
    }
}

// |f(alpha) - f(0)| summed over the accelerations and de/dt: the viscosity's part of F.
double ViscosityPart(const Problem &p, HydroOptions o) {
  std::vector<double> f1(p.y.size()), f0(p.y.size());
  Hydro hydro;
  o.av_alpha = 1;
  EXPECT_EQ(hydro.Setup(o, p.box, p.mass, p.layout), 0);
  EXPECT_EQ(hydro.Rhs(p.y.data(), f1.data()), 0);
  o.av_alpha = 0;
  Hydro off;
  EXPECT_EQ(off.Setup(o, p.box, p.mass, p.layout), 0);
  EXPECT_EQ(off.Rhs(p.y.data(), f0.data()), 0);
  double s = 0;
  for (size_t c = 0; c < f1.size(); ++c) s += std::fabs(f1[c] - f0[c]);
  return s;
}

}  // namespace

TEST(Iad, LinearFieldsAreExactOnADisorderedSet) {
  const double e1 = LinearFieldError<1>(11), e2 = LinearFieldError<2>(12), e3 = LinearFieldError<3>(13);
  std::printf("largest relative error of the IAD gradient of a linear field: 1-D %.1e, 2-D %.1e, 3-D %.1e\n",
              e1, e2, e3);
  EXPECT_LT(e1, 1e-12);
  EXPECT_LT(e2, 1e-12);
  EXPECT_LT(e3, 1e-12);
}

TEST(Iad, ConservesMomentumAndEnergyToRoundOff) {
  for (int dim = 1; dim <= 3; ++dim)
    for (bool periodic : {true, false})
      for (bool reconstruct : {false, true}) {
        Problem p = RandomProblem(dim, 600, periodic, 3 + dim);
        HydroOptions o = Iad(reconstruct);
        o.av_switch = ViscositySwitch::kBalsara;
        o.ac_alpha = 1;
        Hydro hydro;
        ASSERT_EQ(hydro.Setup(o, p.box, p.mass, p.layout), 0);
        std::vector<double> f(p.y.size());
        ASSERT_EQ(hydro.Rhs(p.y.data(), f.data()), 0);
        const int bs = p.layout.bs;
        const testutil::ConservationSums c = testutil::SumRates(p.layout, p.mass, p.y.data(), f.data());
        const double *mom = c.momentum;
        const double mom_scale = c.momentum_scale, dE = c.energy, dE_scale = c.energy_scale;
        for (int k = 0; k < dim; ++k)
          EXPECT_LT(std::fabs(mom[k]), 1e-13 * mom_scale) << "dim " << dim << " axis " << k;
        EXPECT_LT(std::fabs(dE), 1e-13 * dE_scale) << "dim " << dim << " periodic " << periodic;
        std::printf("dim %d periodic %d reconstruct %d: |sum m a| / scale = %.1e, |dE/dt| / scale = %.1e\n",
                    dim, periodic, reconstruct, std::fabs(mom[0]) / mom_scale, std::fabs(dE) / dE_scale);
      }
}

TEST(Iad, ReconstructedViscosityVanishesInALinearFlow) {
  // A converging (and shearing) linear velocity field on a disordered set in an open box: every
  // pair approaches along some direction, so the unreconstructed viscosity acts.
  for (int dim = 1; dim <= 3; ++dim) {
    Problem p = RandomProblem(dim, dim == 1 ? 200 : dim == 2 ? 600 : 1500, false, 20 + dim);
    const double U[3][3] = {{-1.0, 0.3, 0.2}, {0.4, -0.8, 0.1}, {-0.2, 0.5, -0.6}};
    SetLinearVelocity(p, U);
    HydroOptions o = Iad(false);
    o.ac_alpha = 0;
    // About 28 neighbours in 2-D: at the default 15, one corner particle of this set has a
    // singular moment matrix (the isotropic fallback, not linearly exact there).
    if (dim == 2) o.eta = 3.0;
    const double plain = ViscosityPart(p, o);
    o.av_reconstruct = PETSC_TRUE;
    const double rec = ViscosityPart(p, o);
    std::printf("dim %d: viscosity part of F in a linear flow, reconstructed / not = %.1e / %.3g\n",
                dim, rec, plain);
    EXPECT_GT(plain, 0.1);
    EXPECT_LT(rec, 1e-12 * plain) << "dim " << dim;
  }
}

TEST(Iad, ReconstructedViscosityStaysOnAtAVelocityJump) {
  // Colliding streams, v = +1 for x < 1/2 and -1 beyond, on a 1-D periodic lattice (the second
  // jump at x = 0 diverges): the viscous heating with reconstruction against without.
  Problem p;
  p.box.dim = 1;
  p.box.periodic[0] = true;
  p.layout = StateLayout::Make(1, false, true);
  const PetscInt n = 200;
  p.mass.assign(n, 1.0 / n);
  p.y.assign(n * p.layout.bs, 0);
  for (PetscInt a = 0; a < n; ++a) {
    const double x = (a + 0.5) / n;
    p.y[a * p.layout.bs + p.layout.r] = x;
    p.y[a * p.layout.bs + p.layout.v] = x < 0.5 ? 1 : -1;
    p.y[a * p.layout.bs + p.layout.e] = 1;
  }
  HydroOptions o = Iad(false);
  o.ac_alpha = 0;
  const double plain = ViscosityPart(p, o);
  o.av_reconstruct = PETSC_TRUE;
  const double rec = ViscosityPart(p, o);
  std::printf("viscosity part of F at a velocity jump, reconstructed / not = %.4g\n", rec / plain);
  EXPECT_GT(rec, 0.25 * plain);  // measured 0.33
}

TEST(Iad, VanLeerLimiter) {
  EXPECT_EQ(iad::VanLeerLimiter(1.0, 1.0), 1.0);
  EXPECT_EQ(iad::VanLeerLimiter(-1.0, 1.0), 0.0);
  EXPECT_EQ(iad::VanLeerLimiter(0.0, 1.0), 0.0);
  EXPECT_EQ(iad::VanLeerLimiter(0.0, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(iad::VanLeerLimiter(3.0, 1.0), 4 * 3.0 / 16);  // 4A / (1 + A)^2, A = 3
  EXPECT_DOUBLE_EQ(iad::VanLeerLimiter(3.0, 1.0), iad::VanLeerLimiter(1.0, 3.0));
}

TEST(Iad, OptionsAreChecked) {
  Problem p = RandomProblem(2, 100, true, 1);
  HydroOptions o;
  o.av_reconstruct = PETSC_TRUE;  // with the classic scheme
  Hydro hydro;
  PetscPushErrorHandler(PetscReturnErrorHandler, nullptr);
  EXPECT_NE(hydro.Setup(o, p.box, p.mass, p.layout), 0);
  PetscPopErrorHandler();
}
