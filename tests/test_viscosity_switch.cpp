// The time-dependent viscosity switch (-sph_av_switch cullen-dehnen,
// src/physics/schemes/viscosity_switch.hpp) against exact solutions of its equations:
//  * at rest (div v = 0), d alpha/dt = -(alpha - alpha_min) l c / h exactly, per particle;
//  * in a 1-D converging flow v = -U sin(k x) of a cold gas at uniform pressure (no acceleration, alpha = 0 so
//    no viscosity), D = d(div v)/dt = -(dv/dx)^2 and d alpha/dt = (v_sig/h) alpha_max S/(c^2+S),
//    S = h^2 (U k cos k x)^2 where cos k x > 0; exactly 0 where the flow diverges;
//  * a 1-D sound wave integrated for four decay times: alpha - alpha_min falls as
//    exp(-l c t / h) (the wave's own alpha_loc is ~1e-7);
//  * with alpha varying between particles, momentum and energy are conserved to round-off.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "conservation_sums.hpp"
#include "periodic_lattice.hpp"
#include "sphark/hydro.hpp"

using namespace sphark;

namespace {

using testutil::Lattice;

// A periodic unit lattice of side^dim particles, at rest, e = 1.5, alpha = 1.
Lattice MakeLattice(int dim, PetscInt side) {
  Lattice p = testutil::PeriodicLattice(StateLayout::Make(dim, false, true, true), side);
  for (size_t a = 0; a < p.mass.size(); ++a) p.y[a * p.layout.bs + p.layout.alpha] = 1;
  return p;
}

HydroOptions SwitchOn() {
  HydroOptions o;
  o.gamma = 5.0 / 3.0;
  o.av_switch = ViscositySwitch::kCullenDehnen;
  o.av_alpha_max = 2;
  o.av_alpha_min = 0.05;
  o.av_decay_length = 0.25;
  return o;
}

}  // namespace

TEST(ViscositySwitch, DecaysAtTheStatedRateAtRest) {
  for (int dim = 1; dim <= 3; ++dim) {
    Lattice p = MakeLattice(dim, dim == 1 ? 64 : dim == 2 ? 24 : 10);
    std::mt19937_64 rng(7 + dim);
    std::uniform_real_distribution<double> u(0.1, 2.0);
    const int bs = p.layout.bs;
    for (size_t a = 0; a < p.mass.size(); ++a) p.y[a * bs + p.layout.alpha] = u(rng);
    const HydroOptions o = SwitchOn();
    Hydro hydro;
    ASSERT_EQ(hydro.Setup(o, p.box, p.mass, p.layout), 0);
    std::vector<double> f(p.y.size());
    ASSERT_EQ(hydro.Rhs(p.y.data(), f.data()), 0);
    const HydroAuxiliaries &aux = hydro.last();
    double worst = 0;
    for (size_t a = 0; a < p.mass.size(); ++a) {
      const double alpha = p.y[a * bs + p.layout.alpha];
      const double exact = -(alpha - o.av_alpha_min) * o.av_decay_length * aux.sound_speed[a] / aux.h[a];
      worst = std::max(worst, std::fabs(f[a * bs + p.layout.alpha] - exact) / std::fabs(exact));
    }
    EXPECT_LT(worst, 1e-14) << "dim " << dim;
  }
}

TEST(ViscositySwitch, RisesInAConvergingFlowAtTheIndicatorsRate) {
  const PetscInt n = 400;
  Lattice p = MakeLattice(1, n);
  const int bs = p.layout.bs;
  const double U = 0.5, k = 2 * M_PI;
  for (PetscInt a = 0; a < n; ++a) {
    p.y[a * bs + p.layout.v] = -U * std::sin(k * p.y[a * bs]);
    p.y[a * bs + p.layout.e] = 0.015;  // a cold gas (Mach ~4): alpha_loc up to ~0.03 alpha_max
    p.y[a * bs + p.layout.alpha] = 0;
  }
  HydroOptions o = SwitchOn();
  o.av_alpha_min = 0;
  Hydro hydro;
  ASSERT_EQ(hydro.Setup(o, p.box, p.mass, p.layout), 0);
  std::vector<double> f(p.y.size());
  ASSERT_EQ(hydro.Rhs(p.y.data(), f.data()), 0);
  const HydroAuxiliaries &aux = hydro.last();
  // The SPH gradient of a linear field on this lattice is kappa times the exact one (the
  // lattice sum of the kernel gradient's first moment, 1 + 6e-3 here): compare with it.
  double kappa = 0;
  {
    const double h = aux.h[0], dx = 1.0 / n;
    for (int j = -n / 2; j <= n / 2; ++j)
      if (j != 0) kappa -= p.mass[0] / aux.rho[0] * (j * dx) * hydro.kernel().dWdr(std::fabs(j * dx), h) * (j > 0 ? 1 : -1);
  }
  ASSERT_NEAR(kappa, 1.0, 0.02);
  std::printf("kappa - 1 = %.3e\n", kappa - 1);
  double worst = 0, largest = 0, diverging = 0;
  for (PetscInt a = 0; a < n; ++a) {
    const double x = p.y[a * bs], h = aux.h[a], c = aux.sound_speed[a];
    const double dvdx = -U * k * std::cos(k * x) * kappa;
    const double S = dvdx < 0 ? h * h * dvdx * dvdx : 0;
    const double exact = aux.v_sig[a] / h * o.av_alpha_max * S / (c * c + S);
    const double got = f[a * bs + p.layout.alpha];
    largest = std::max(largest, exact);
    if (dvdx < -1e-3 * U * k) worst = std::max(worst, std::fabs(got - exact));
    if (dvdx > 1e-3 * U * k) diverging = std::max(diverging, std::fabs(got));
  }
  ASSERT_GT(largest, 1.0) << "the test flow must trigger the switch";
  // Beyond kappa, the SPH estimate of dv/dx carries the kernel's O((k h)^2) smoothing, k h = 0.034.
  EXPECT_LT(worst, 1e-3 * largest);
  std::printf("worst deviation %.2e of the largest rate %.3f\n", worst / largest, largest);
  EXPECT_EQ(diverging, 0.0) << "alpha = alpha_min = 0 must stay 0 where the flow diverges";
}

TEST(ViscositySwitch, FallsToAlphaMinInASoundWaveAtTheStatedRate) {
  const PetscInt n = 200;
  Lattice p = MakeLattice(1, n);
  const int bs = p.layout.bs;
  const double A = 1e-4, k = 2 * M_PI, gamma = 5.0 / 3.0, e0 = 1.5;
  const double c0 = std::sqrt(gamma * (gamma - 1) * e0);
  for (PetscInt a = 0; a < n; ++a) {
    const double x = p.y[a * bs];
    p.y[a * bs + p.layout.v] = A * c0 * std::sin(k * x);
    p.y[a * bs + p.layout.e] = e0 * (1 + (gamma - 1) * A * std::sin(k * x));
  }
  const HydroOptions o = SwitchOn();
  Hydro hydro;
  ASSERT_EQ(hydro.Setup(o, p.box, p.mass, p.layout), 0);
  std::vector<double> f(p.y.size());
  ASSERT_EQ(hydro.Auxiliaries(p.y.data(), nullptr), 0);
  const double h0 = hydro.last().h[0];
  const double tau = h0 / (o.av_decay_length * c0);  // the decay time
  const double t_end = 4 * tau, dt_max = 0.1 * h0 / (2 * c0);
  const int steps = (int)std::ceil(t_end / dt_max);
  const double dt = t_end / steps;
  // Classical RK4.
  std::vector<double> k1(p.y.size()), k2(p.y.size()), k3(p.y.size()), k4(p.y.size()), tmp(p.y.size());
  for (int s = 0; s < steps; ++s) {
    ASSERT_EQ(hydro.Rhs(p.y.data(), k1.data()), 0);
    for (size_t i = 0; i < tmp.size(); ++i) tmp[i] = p.y[i] + 0.5 * dt * k1[i];
    ASSERT_EQ(hydro.Rhs(tmp.data(), k2.data()), 0);
    for (size_t i = 0; i < tmp.size(); ++i) tmp[i] = p.y[i] + 0.5 * dt * k2[i];
    ASSERT_EQ(hydro.Rhs(tmp.data(), k3.data()), 0);
    for (size_t i = 0; i < tmp.size(); ++i) tmp[i] = p.y[i] + dt * k3[i];
    ASSERT_EQ(hydro.Rhs(tmp.data(), k4.data()), 0);
    for (size_t i = 0; i < tmp.size(); ++i) p.y[i] += dt / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
  }
  const double expected = o.av_alpha_min + (1 - o.av_alpha_min) * std::exp(-4.0);
  double worst = 0;
  for (PetscInt a = 0; a < n; ++a)
    worst = std::max(worst, std::fabs(p.y[a * bs + p.layout.alpha] - expected) / (expected - o.av_alpha_min));
  // c and h vary by ~1e-4 along the wave, so the decay rates by as much.
  EXPECT_LT(worst, 2e-3) << "alpha - alpha_min must decay as exp(-l c t / h)";
  std::printf("alpha after 4 decay times: expected %.6f, worst relative deviation %.2e\n", expected, worst);
}

TEST(ViscositySwitch, ConservesMomentumAndEnergyToRoundOff) {
  for (int dim = 1; dim <= 3; ++dim) {
    Lattice p = MakeLattice(dim, dim == 1 ? 128 : dim == 2 ? 24 : 9);
    const int bs = p.layout.bs;
    std::mt19937_64 rng(3 + dim);
    std::uniform_real_distribution<double> u(0, 1);
    const PetscInt n = (PetscInt)p.mass.size();
    for (PetscInt a = 0; a < n; ++a) {
      for (int k = 0; k < dim; ++k) {
        p.y[a * bs + k] += 0.3 / std::pow((double)n, 1.0 / dim) * (u(rng) - 0.5);
        p.y[a * bs + p.layout.v + k] = u(rng) - 0.5;
      }
      p.y[a * bs + p.layout.e] = 1 + u(rng);
      p.y[a * bs + p.layout.alpha] = 2 * u(rng);
    }
    Hydro hydro;
    ASSERT_EQ(hydro.Setup(SwitchOn(), p.box, p.mass, p.layout), 0);
    std::vector<double> f(p.y.size());
    ASSERT_EQ(hydro.Rhs(p.y.data(), f.data()), 0);
    const testutil::ConservationSums c = testutil::SumRates(p.layout, p.mass, p.y.data(), f.data());
    const double *mom = c.momentum;
    const double mom_scale = c.momentum_scale, dE = c.energy, dE_scale = c.energy_scale;
    for (int k = 0; k < dim; ++k) EXPECT_LT(std::fabs(mom[k]), 1e-12 * mom_scale) << "dim " << dim;
    EXPECT_LT(std::fabs(dE), 1e-12 * dE_scale) << "dim " << dim;
  }
}

TEST(ViscositySwitch, LayoutMustMatchTheSwitch) {
  Lattice p = MakeLattice(1, 32);
  Hydro hydro;
  HydroOptions o;  // no switch, but the layout has alpha
  PetscPushErrorHandler(PetscReturnErrorHandler, nullptr);
  EXPECT_NE(hydro.Setup(o, p.box, p.mass, p.layout), 0);
  PetscPopErrorHandler();
}
