// Individual time steps, the parts below the integrator:
//  * power-of-two levels from stable steps, the Saitoh & Makino (2009) limiter and the Durier &
//    Dalla Vecchia (2012) wake-up (include/sphark/rate_classes.hpp);
//  * F on an active subset (Hydro::RhsActive) equals the full F on its rows, leaves the other
//    rows alone, and costs pair evaluations in proportion to the active particles and their
//    neighbours, independent of N.
#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <vector>

#include "sphark/active_physics.hpp"
#include "sphark/hydro.hpp"
#include "sphark/rate_classes.hpp"

using namespace sphark;

namespace {

// Rows of a chain 0 - 1 - ... - (n-1): each particle lists its right neighbour.
struct Chain {
  std::vector<PetscInt> offset, index;
  explicit Chain(PetscInt n) {
    offset.push_back(0);
    for (PetscInt a = 0; a < n; ++a) {
      if (a + 1 < n) index.push_back(a + 1);
      offset.push_back((PetscInt)index.size());
    }
  }
  NeighbourRows rows() const { return {offset.data(), index.data()}; }
};

}  // namespace

TEST(RateClasses, LevelIsTheLongestPowerOfTwoStepNotAboveTheStableStep) {
  EXPECT_EQ(LevelOfStep(1.0, 1.0, 10), 0);
  EXPECT_EQ(LevelOfStep(3.0, 1.0, 10), 0);
  EXPECT_EQ(LevelOfStep(0.5, 1.0, 10), 1);
  EXPECT_EQ(LevelOfStep(0.4999, 1.0, 10), 2);
  EXPECT_EQ(LevelOfStep(0.25, 1.0, 10), 2);
  EXPECT_EQ(LevelOfStep(0.3, 1.0, 10), 2);
  EXPECT_EQ(LevelOfStep(1e-9, 1.0, 10), 10);
  EXPECT_EQ(LevelOfStep(0.0, 1.0, 10), 10);
  EXPECT_EQ(LevelOfStep(NAN, 1.0, 10), 10);
  // The property, over many steps: dt0 / 2^L <= dt < dt0 / 2^(L-1).
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-12, 0.5);
  for (int i = 0; i < 1000; ++i) {
    const double dt = std::pow(2.0, u(rng));
    const int L = LevelOfStep(dt, 1.0, 20);
    EXPECT_LE(std::ldexp(1.0, -L), dt);
    if (L > 0) EXPECT_GT(std::ldexp(1.0, -(L - 1)), dt);
  }
  const double dt[3] = {1.0, 0.1, 1e-9};
  int level[3];
  EXPECT_EQ(AssignLevels(dt, 3, 1.0, 8, level), 1) << "1e-9 is below the deepest level's step";
  EXPECT_EQ(level[0], 0);
  EXPECT_EQ(level[1], 4);
  EXPECT_EQ(level[2], 8);
}

TEST(RateClasses, LimiterKeepsNeighboursWithinTwoLevels) {
  const PetscInt n = 10;
  Chain chain(n);
  std::vector<int> level(n, 0);
  level[4] = 9;
  const PetscInt raised = LimitLevels(n, chain.rows(), 2, level.data());
  // 9 at particle 4, falling by 2 per neighbour on either side, never below the original 0.
  const std::vector<int> expected = {1, 3, 5, 7, 9, 7, 5, 3, 1, 0};
  EXPECT_EQ(level, expected);
  EXPECT_EQ(raised, 8);
  // Already limited levels are left alone.
  EXPECT_EQ(LimitLevels(n, chain.rows(), 2, level.data()), 0);
  EXPECT_EQ(level, expected);
}

TEST(RateClasses, WakeUpShortensAColdStepAtOnce) {
  // Two particles on a 6-level time line (base step 64 ticks). Particle 0 is cold: level 0, its
  // step [0, 64). Particle 1, its neighbour, is due at tick 16 and its new level is 5 (2 ticks).
  const int max_level = 6;
  std::vector<PetscInt> offset = {0, 1, 1}, index = {1};
  int level[2] = {0, 5};
  std::int64_t end[2] = {64, 16};
  bool due[2] = {false, true};
  const auto woken = WakeUp(2, {offset.data(), index.data()}, 2, max_level, 16, due, level, end);
  ASSERT_EQ(woken.size(), 1u);
  EXPECT_EQ(woken[0], 0);
  EXPECT_EQ(level[0], 3) << "at most 2 levels slower than the neighbour";
  EXPECT_EQ(end[0], 24) << "the next tick of level 3's grid (8 ticks) after tick 16";
  EXPECT_EQ(level[1], 5);
  EXPECT_EQ(end[1], 16) << "a due particle is not woken";
  // A neighbour within 2 levels wakes nobody.
  level[0] = 3;
  end[0] = 24;
  EXPECT_TRUE(WakeUp(2, {offset.data(), index.data()}, 2, max_level, 16, due, level, end).empty());
  EXPECT_EQ(end[0], 24);
  // Without the limiter's demand (max_diff 6) the cold particle would sleep on.
  level[0] = 0;
  end[0] = 64;
  EXPECT_TRUE(WakeUp(2, {offset.data(), index.data()}, 6, max_level, 16, due, level, end).empty());
  EXPECT_EQ(end[0], 64);
}

namespace {

// A jittered periodic lattice of side^3 particles at spacing 1/16, moving, with varied energy.
struct Lattice {
  Box box;
  StateLayout layout;
  std::vector<double> mass, y;
  Lattice(int side, unsigned seed) {
    const double dx = 1.0 / 16;
    box.dim = 3;
    for (int k = 0; k < 3; ++k) {
      box.lo[k] = 0;
      box.len[k] = side * dx;
      box.periodic[k] = true;
    }
    layout = StateLayout::Make(3, false, true);
    const PetscInt n = (PetscInt)side * side * side;
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-0.5, 0.5);
    mass.assign(n, dx * dx * dx);
    y.assign(n * layout.bs, 0);
    for (PetscInt a = 0; a < n; ++a) {
      PetscInt rest = a;
      double *ya = &y[a * layout.bs];
      for (int k = 0; k < 3; ++k, rest /= side) {
        ya[layout.r + k] = (rest % side + 0.5 + 0.2 * u(rng)) * dx;
        ya[layout.v + k] = 0.1 * u(rng);
      }
      ya[layout.e] = 1 + 0.5 * u(rng);
    }
  }
  // The k particles nearest the lattice point (0.3, 0.3, 0.3) (the same local set at any side).
  std::vector<PetscInt> Cluster(int side, int k) const {
    std::vector<PetscInt> out;
    const int c = (int)(0.3 * 16), w = (int)std::ceil(std::cbrt((double)k));
    for (int i = 0; i < w && (int)out.size() < k; ++i)
      for (int j = 0; j < w && (int)out.size() < k; ++j)
        for (int l = 0; l < w && (int)out.size() < k; ++l)
          out.push_back((PetscInt)(c + i) + side * ((c + j) + (PetscInt)side * (c + l)));
    return out;
  }

  // The lattice's positions, velocities and energies in a layout with more fields (a switch's
  // coefficient), those left 0.
  std::vector<double> StateIn(const StateLayout &lay) const {
    const size_t n = mass.size();
    std::vector<double> out(n * lay.bs, 0.0);
    for (size_t a = 0; a < n; ++a) {
      for (int k = 0; k < 3; ++k) {
        out[a * lay.bs + lay.r + k] = y[a * layout.bs + layout.r + k];
        out[a * lay.bs + lay.v + k] = y[a * layout.bs + layout.v + k];
      }
      out[a * lay.bs + lay.e] = y[a * layout.bs + layout.e];
    }
    return out;
  }
};

HydroOptions Physics() {
  HydroOptions o;
  o.gamma = 1.4;
  o.av_switch = ViscositySwitch::kBalsara;
  return o;
}

}  // namespace

TEST(RhsActive, EqualsFullRhsOnItsRowsAndLeavesTheOthers) {
  Lattice p(12, 5);
  const PetscInt n = (PetscInt)p.mass.size(), bs = p.layout.bs;
  Hydro full, part;
  ASSERT_EQ(full.Setup(Physics(), p.box, p.mass, p.layout), 0);
  ASSERT_EQ(part.Setup(Physics(), p.box, p.mass, p.layout), 0);
  std::vector<double> f(p.y.size()), g(p.y.size(), 12345.0);
  // Scattered active particles, with a previous state in between (the h guesses differ).
  std::vector<PetscInt> active;
  for (PetscInt a = 7; a < n; a += 37) active.push_back(a);
  std::vector<double> other = p.y;
  for (PetscInt a = 0; a < n; ++a) other[a * bs + p.layout.e] *= 1.3;
  ASSERT_EQ(part.Rhs(other.data(), f.data()), 0);
  ASSERT_EQ(full.Rhs(p.y.data(), f.data()), 0);
  ASSERT_EQ(part.RhsActive(p.y.data(), active.data(), (PetscInt)active.size(), g.data()), 0);
  std::vector<char> is_active(n, 0);
  for (PetscInt a : active) is_active[a] = 1;
  double scale = 0, worst = 0;
  for (double v : f) scale = std::max(scale, std::fabs(v));
  for (PetscInt a = 0; a < n; ++a)
    for (PetscInt j = 0; j < bs; ++j) {
      if (is_active[a])
        worst = std::max(worst, std::fabs(g[a * bs + j] - f[a * bs + j]));
      else
        ASSERT_EQ(g[a * bs + j], 12345.0) << "row " << a << " is not active";
    }
  // h converged to 1e-13 from other starting guesses: agreement to 1e-10 of the largest rate.
  EXPECT_LT(worst, 1e-10 * scale);
  std::printf("active rows: largest difference %.3g of the largest rate %.3g\n", worst, scale);
  for (PetscInt a : active)
    EXPECT_NEAR(part.last().v_sig[a], full.last().v_sig[a], 1e-10 * full.last().v_sig[a]);
}

// With SPHENIX's conductivity switch (alpha_u per particle in Y) the active rows, d alpha_u/dt
// included, are those of the full F: the switch's Laplacian of u reads rho and u of the set.
TEST(RhsActive, ConductionSwitchRowsEqualTheFullRhs) {
  Lattice p(12, 13);
  const PetscInt n = (PetscInt)p.mass.size();
  const StateLayout lay = StateLayout::Make(3, false, true, false, true);
  std::vector<double> y = p.StateIn(lay);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (PetscInt a = 0; a < n; ++a) {
    y[a * lay.bs + lay.alpha_u] = u(rng);
  }
  HydroOptions o = Physics();
  o.ac_switch = ConductionSwitch::kSphenix;
  Hydro full, part;
  ASSERT_EQ(full.Setup(o, p.box, p.mass, lay), 0);
  ASSERT_EQ(part.Setup(o, p.box, p.mass, lay), 0);
  std::vector<double> f(y.size()), g(y.size(), 12345.0);
  std::vector<PetscInt> active;
  for (PetscInt a = 5; a < n; a += 31) active.push_back(a);
  ASSERT_EQ(full.Rhs(y.data(), f.data()), 0);
  ASSERT_EQ(part.RhsActive(y.data(), active.data(), (PetscInt)active.size(), g.data()), 0);
  std::vector<char> is_active(n, 0);
  for (PetscInt a : active) is_active[a] = 1;
  double scale = 0, scale_u = 0, worst = 0, worst_u = 0;
  for (PetscInt a = 0; a < n; ++a) {
    scale_u = std::max(scale_u, std::fabs(f[a * lay.bs + lay.alpha_u]));
    for (int j = 0; j < lay.bs; ++j) {
      if (j != lay.alpha_u) scale = std::max(scale, std::fabs(f[a * lay.bs + j]));
      if (!is_active[a]) {
        ASSERT_EQ(g[a * lay.bs + j], 12345.0) << "row " << a << " is not active";
        continue;
      }
      const double d = std::fabs(g[a * lay.bs + j] - f[a * lay.bs + j]);
      if (j == lay.alpha_u) worst_u = std::max(worst_u, d);
      else worst = std::max(worst, d);
    }
  }
  ASSERT_GT(scale_u, 0.0);
  EXPECT_LT(worst, 1e-10 * scale);
  EXPECT_LT(worst_u, 1e-10 * scale_u);
  std::printf("sphenix switch, active rows: largest difference %.3g of %.3g, d alpha_u/dt %.3g of %.3g\n",
              worst, scale, worst_u, scale_u);
}

// With the Cullen & Dehnen switch (alpha per particle in Y) d alpha/dt of an active particle
// reads its neighbours' accelerations from f: given the full F's rows there, the active rows
// (d alpha/dt included) are the full F's; without them (others_in_f false) it is refused.
TEST(RhsActive, ViscositySwitchReadsTheNeighboursAccelerationsFromF) {
  Lattice p(12, 17);
  const PetscInt n = (PetscInt)p.mass.size();
  const StateLayout lay = StateLayout::Make(3, false, true, true, true);
  std::vector<double> y = p.StateIn(lay);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (PetscInt a = 0; a < n; ++a) {
    y[a * lay.bs + lay.alpha] = 0.1 + u(rng);
    y[a * lay.bs + lay.alpha_u] = u(rng);
  }
  HydroOptions o = Physics();
  o.av_switch = ViscositySwitch::kCullenDehnen;
  o.ac_switch = ConductionSwitch::kSphenix;
  Hydro full, part;
  ASSERT_EQ(full.Setup(o, p.box, p.mass, lay), 0);
  ASSERT_EQ(part.Setup(o, p.box, p.mass, lay), 0);
  std::vector<double> f(y.size());
  std::vector<PetscInt> active;
  for (PetscInt a = 2; a < n; a += 23) active.push_back(a);
  ASSERT_EQ(full.Rhs(y.data(), f.data()), 0);
  std::vector<double> g = f;  // the others' rows: their accelerations at this y
  for (PetscInt a : active)
    for (int j = 0; j < lay.bs; ++j) g[a * lay.bs + j] = 12345.0;
  PetscPushErrorHandler(PetscReturnErrorHandler, nullptr);
  const PetscErrorCode refused = part.RhsActive(y.data(), active.data(), (PetscInt)active.size(), g.data());
  PetscPopErrorHandler();
  EXPECT_EQ(refused, PETSC_ERR_SUP);
  ASSERT_EQ(part.RhsActive(y.data(), active.data(), (PetscInt)active.size(), g.data(), nullptr, true), 0);
  double scale_a = 0, worst_a = 0, scale = 0, worst = 0;
  for (PetscInt a = 0; a < n; ++a)
    for (int j = 0; j < lay.bs; ++j)
      (j == lay.alpha ? scale_a : scale) = std::max(j == lay.alpha ? scale_a : scale, std::fabs(f[a * lay.bs + j]));
  for (PetscInt a : active)
    for (int j = 0; j < lay.bs; ++j) {
      const double d = std::fabs(g[a * lay.bs + j] - f[a * lay.bs + j]);
      (j == lay.alpha ? worst_a : worst) = std::max(j == lay.alpha ? worst_a : worst, d);
    }
  ASSERT_GT(scale_a, 0.0);
  EXPECT_LT(worst, 1e-10 * scale);
  EXPECT_LT(worst_a, 1e-10 * scale_a);
  std::printf("cullen-dehnen switch, active rows: largest difference %.3g of %.3g, d alpha/dt %.3g of %.3g\n",
              worst, scale, worst_a, scale_a);
}

// The force pass of an active subset reads the list distances its own h solves stored, not
// those of an earlier state: after a full F at one state, an active F at moved positions (within
// the lists' skin, so no rebuild) must still equal the full F there.
TEST(RhsActive, ListDistancesAreThoseOfItsOwnState) {
  Lattice p(12, 11);
  const PetscInt n = (PetscInt)p.mass.size(), bs = p.layout.bs;
  Hydro full, part;
  ASSERT_EQ(full.Setup(Physics(), p.box, p.mass, p.layout), 0);
  ASSERT_EQ(part.Setup(Physics(), p.box, p.mass, p.layout), 0);
  std::vector<double> f(p.y.size()), g(p.y.size(), 0.0);
  ASSERT_EQ(part.Rhs(p.y.data(), f.data()), 0);  // lists and distances of the first state
  const PetscInt builds = part.rebuilds();
  std::vector<double> moved = p.y;
  for (PetscInt a = 0; a < n; ++a)
    for (int k = 0; k < 3; ++k) moved[a * bs + p.layout.r + k] += 0.02 * (1.0 / 16) * moved[a * bs + p.layout.v + k] / 0.05;
  std::vector<PetscInt> active;
  for (PetscInt a = 3; a < n; a += 29) active.push_back(a);
  ASSERT_EQ(part.RhsActive(moved.data(), active.data(), (PetscInt)active.size(), g.data()), 0);
  ASSERT_EQ(part.rebuilds(), builds) << "the move should stay within the skin";
  ASSERT_EQ(full.Rhs(moved.data(), f.data()), 0);
  double scale = 0, worst = 0;
  for (double v : f) scale = std::max(scale, std::fabs(v));
  for (PetscInt a : active)
    for (PetscInt j = 0; j < bs; ++j) worst = std::max(worst, std::fabs(g[a * bs + j] - f[a * bs + j]));
  EXPECT_LT(worst, 1e-10 * scale);
  std::printf("moved state, active rows: largest difference %.3g of the largest rate %.3g\n", worst, scale);
}

TEST(RhsActive, PairWorkIsProportionalToActiveParticlesNotToN) {
  const int k = 27;
  Hydro::ActiveCost cost[2];
  PetscInt entries[2], n[2];
  for (int i = 0; i < 2; ++i) {
    const int side = i == 0 ? 16 : 24;
    Lattice p(side, 7 + i);
    n[i] = (PetscInt)p.mass.size();
    Hydro hydro;
    ASSERT_EQ(hydro.Setup(Physics(), p.box, p.mass, p.layout), 0);
    std::vector<double> f(p.y.size());
    ASSERT_EQ(hydro.Rhs(p.y.data(), f.data()), 0);  // lists built for this state
    const auto cluster = p.Cluster(side, k);
    ASSERT_EQ(hydro.RhsActive(p.y.data(), cluster.data(), k, f.data(), &cost[i]), 0);
    // The same count for every particle active: what the whole F visits.
    std::vector<PetscInt> all(n[i]);
    for (PetscInt a = 0; a < n[i]; ++a) all[a] = a;
    Hydro::ActiveCost full;
    ASSERT_EQ(hydro.RhsActive(p.y.data(), all.data(), n[i], f.data(), &full), 0);
    EXPECT_EQ(full.solved, n[i]);
    entries[i] = full.force_pairs + full.density_pairs;
    const double per_particle = (double)full.force_pairs / n[i];  // list entries per particle
    // The force pass: the k lists; the h solves: the k particles and their list members.
    std::printf("N %d: k %d, solved %d, density pairs %d, force pairs %d; full F %d\n",
                (int)n[i], k, (int)cost[i].solved, (int)cost[i].density_pairs,
                (int)cost[i].force_pairs, (int)entries[i]);
    EXPECT_LE(cost[i].force_pairs, 1.3 * k * per_particle) << "side " << side;
    EXPECT_LE(cost[i].solved, k + cost[i].force_pairs);
    EXPECT_LE(cost[i].density_pairs, 1.3 * cost[i].solved * per_particle) << "side " << side;
  }
  // Work independent of N: 3.4 times the particles, the same pair counts within the jitter.
  EXPECT_NEAR((double)cost[1].force_pairs / cost[0].force_pairs, 1.0, 0.1);
  EXPECT_NEAR((double)cost[1].density_pairs / cost[0].density_pairs, 1.0, 0.1);
  // ... and a small fraction of the full F's.
  EXPECT_LT(cost[1].density_pairs + cost[1].force_pairs, 0.05 * entries[1]);
}

// The wake-up's relation r_ab < max(1.3 h_a, h_b) (ForEachWakeable): the filtered list where a's
// list covers 1.3 h_a, a tree query where it does not; both give the set of a search over all
// particles, on a moved state (lists kept from the earlier one). Skin 0.6: most lists cover the
// reach; skin 0.3: hardly any (the tree query).
TEST(RhsActive, WakeReachFromTheListsEqualsTheFullSearch) {
  for (double skin : {0.6, 0.3}) {
    Lattice p(10, 23);
    const PetscInt n = (PetscInt)p.mass.size(), bs = p.layout.bs;
    HydroOptions o = Physics();
    o.neighbour_skin = skin;
    Hydro hydro;
    ASSERT_EQ(hydro.Setup(o, p.box, p.mass, p.layout), 0);
    std::vector<double> f(p.y.size());
    ASSERT_EQ(hydro.Rhs(p.y.data(), f.data()), 0);
    const PetscInt builds = hydro.rebuilds();
    std::vector<double> moved = p.y;
    for (PetscInt a = 0; a < n; ++a)
      for (int k = 0; k < 3; ++k) moved[a * bs + p.layout.r + k] += 0.1 * (1.0 / 16) * moved[a * bs + p.layout.v + k] / 0.05;
    ASSERT_EQ(hydro.Rhs(moved.data(), f.data()), 0);  // every h fresh, the lists of the first state
    ASSERT_EQ(hydro.rebuilds(), builds) << "the move should stay within the skin";
    const double *x = hydro.wrapped_positions().data();
    const std::vector<double> &h = hydro.last().h;
    std::int64_t fallbacks = 0, nonempty = 0;
    for (PetscInt a = 0; a < n; ++a) {
      std::vector<PetscInt> got, want;
      ForEachWakeable(hydro, a, [&](PetscInt b) { got.push_back(b); }, &fallbacks);
      for (PetscInt b = 0; b < n; ++b) {
        const double r = std::max(kWakeReach * h[a], h[b]);
        if (b != a && hydro.box().distance2(&x[3 * (size_t)a], &x[3 * (size_t)b]) < r * r) want.push_back(b);
      }
      std::sort(got.begin(), got.end());
      ASSERT_EQ(got, want) << "particle " << a << ", skin " << skin;
      nonempty += !want.empty();
    }
    EXPECT_EQ(nonempty, n);
    if (skin > 0.5)
      EXPECT_LT(fallbacks, n / 2) << "most lists should cover the reach";
    else
      EXPECT_GT(fallbacks, n / 2) << "most lists should not cover the reach";
    std::printf("skin %.1f: wake reach of %d particles, %lld by the tree query\n", skin, (int)n, (long long)fallbacks);
  }
}

// The wake-up's spread (SpreadMaxOver), threaded and with the floors' tree pruning, against a
// search over all pairs: out[b] is the largest value of the sources a with
// r_ab < max(1.3 h_a, h_b) and value > floor[b], touched ascending and complete; on one and two
// threads, at skins 0.3 (tree queries) and 0.6 (lists).
TEST(RhsActive, WakeSpreadEqualsTheFullSearch) {
  for (double skin : {0.3, 0.6}) {
    Lattice p(10, 29);
    const PetscInt n = (PetscInt)p.mass.size(), bs = p.layout.bs;
    HydroOptions o = Physics();
    o.neighbour_skin = skin;
    Hydro hydro;
    ASSERT_EQ(hydro.Setup(o, p.box, p.mass, p.layout), 0);
    std::vector<double> f(p.y.size());
    ASSERT_EQ(hydro.Rhs(p.y.data(), f.data()), 0);
    std::vector<double> moved = p.y;
    for (PetscInt a = 0; a < n; ++a)
      for (int k = 0; k < 3; ++k) moved[a * bs + p.layout.r + k] += 0.1 * (1.0 / 16) * moved[a * bs + p.layout.v + k] / 0.05;
    ASSERT_EQ(hydro.Rhs(moved.data(), f.data()), 0);
    // Floors that grow along x (as levels do away from a blast), so that whole tree nodes hold
    // no particle a source can wake, with a quarter that cannot be woken at all.
    const double *x = hydro.wrapped_positions().data();
    auto band = [&](PetscInt a) { return (int)(12 * (x[3 * (size_t)a] - p.box.lo[0]) / p.box.len[0]); };
    std::mt19937_64 rng(5);
    std::vector<int> floor(n);
    for (PetscInt b = 0; b < n; ++b) floor[b] = rng() % 4 == 0 ? INT_MAX : band(b) + (int)(rng() % 2);
    std::vector<PetscInt> sources;
    std::vector<int> value;
    for (PetscInt a = 0; a < n; a += 2) {  // 500 sources: the threaded path
      sources.push_back(a);
      value.push_back(band(a) + (int)(rng() % 3));
    }
    const std::vector<double> &h = hydro.last().h;
    std::vector<int> want(n, INT_MIN);
    for (size_t i = 0; i < sources.size(); ++i) {
      const PetscInt a = sources[i];
      for (PetscInt b = 0; b < n; ++b) {
        const double r = std::max(kWakeReach * h[a], h[b]);
        if (b != a && value[i] > floor[b] && hydro.box().distance2(&x[3 * (size_t)a], &x[3 * (size_t)b]) < r * r)
          want[b] = std::max(want[b], value[i]);
      }
    }
    std::vector<PetscInt> want_touched;
    for (PetscInt b = 0; b < n; ++b)
      if (want[b] != INT_MIN) want_touched.push_back(b);
    ASSERT_GT(want_touched.size(), 50u);
    ASSERT_LT(want_touched.size(), (size_t)n);
    const int saved = omp_get_max_threads();
    for (int threads : {1, 2}) {
      omp_set_num_threads(threads);
      std::vector<int> out(n, INT_MIN);
      std::vector<PetscInt> touched;
      SpreadMaxOver(hydro, sources.data(), value.data(), (PetscInt)sources.size(), floor.data(), out.data(), &touched);
      EXPECT_EQ(out, want) << "skin " << skin << ", " << threads << " threads";
      EXPECT_EQ(touched, want_touched) << "skin " << skin << ", " << threads << " threads";
    }
    omp_set_num_threads(saved);
  }
}
