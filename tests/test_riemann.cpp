// The exact Riemann solver (Toro 2009, chapter 4) against published values and exact identities:
//  * Sod's star state to 16 digits, and Toro's five tests (Table 4.1) against the star values
//    he tabulates (Table 4.3), to his printed digits;
//  * the Sod solution at t = 0.2 against the reference table tests/data/sod_exact_t0.2.csv
//    (201 points, written by tests/data/make_sod_reference.py in 50-digit arithmetic);
//  * Rankine-Hugoniot conditions across every sampled shock; p/rho^gamma, the Riemann
//    invariant and the characteristic u -+ a = x/t through every rarefaction fan;
//  * mirror symmetry, Galilean invariance, a uniform state and a lone contact;
//  * invalid data (rho <= 0, p <= 0, gamma <= 1, NaN) and a vacuum return an error code.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "sphark/riemann.hpp"

using namespace sphark;

namespace {

constexpr double kGamma = 1.4;

// A Riemann problem from Toro (2009) Table 4.1 with the star values of his Table 4.3, as
// printed, and the number of decimals printed for each value.
struct ToroTest {
  const char *name;
  GasState left, right;
  double p, u, rho_l, rho_r;   // Table 4.3.
  int dp, du, drho_l, drho_r;  // Printed decimals of p, u, rho*_L, rho*_R.
};

// Test 5 (the collision of the blast waves of tests 3 and 4) is tabulated from the unrounded
// star states of tests 3 and 4; Table 4.1 prints them to 6 digits, which moves u* by 2.4e-5
// (8.689774 instead of 8.689755): the solver is checked on both data.
const std::vector<ToroTest> &ToroTests() {
  // clang-format off
  static const std::vector<ToroTest> tests = {
      //  name            left (rho, u, p)             right (rho, u, p)
      //                  p*       u*        rho*_L   rho*_R   decimals
      {"1 Sod",           {1, 0, 1},                   {0.125, 0, 0.1},
                          0.30313, 0.92745,  0.42632, 0.26557, 5, 5, 5, 5},
      {"2 123 problem",   {1, -2, 0.4},                {1, 2, 0.4},
                          0.00189, 0.00000,  0.02185, 0.02185, 5, 5, 5, 5},
      {"3 left blast",    {1, 0, 1000},                {1, 0, 0.01},
                          460.894, 19.5975,  0.57506, 5.99924, 3, 4, 5, 5},
      {"4 right blast",   {1, 0, 0.01},                {1, 0, 100},
                          46.0950, -6.19633, 5.99242, 0.57511, 4, 5, 5, 5},
      {"5 collision",     {5.99924, 19.5975, 460.894}, {5.99242, -6.19633, 46.0950},
                          1691.64, 8.68975,  14.2823, 31.0426, 2, 5, 4, 4},
  };
  // clang-format on
  return tests;
}

// Correctly rounded to the printed decimals: within half a unit of the last digit.
double PrintedTolerance(double value, int decimals) {
  return 0.5 * std::pow(10.0, -decimals) * (1 + 1e-9) + 1e-14 * std::fabs(value);
}

RiemannExact Solve(const GasState &l, const GasState &r, double gamma = kGamma) {
  RiemannExact rs;
  EXPECT_EQ(RiemannExact::Create(l, r, gamma, &rs), 0);
  return rs;
}

double Entropy(const GasState &s, double gamma) {
  return s.p / std::pow(s.rho, gamma);
}

bool SameState(const GasState &a, const GasState &b) {
  return a.rho == b.rho && a.u == b.u && a.p == b.p;
}

// Locate the jump of the sampled state between speeds a < b (one jump between them, a not on
// it) by bisection on S = x/t.
double LocateJump(const RiemannExact &rs, double a, double b) {
  const GasState sa = rs.SampleSpeed(a);
  for (int i = 0; i < 200 && b - a > 1e-15 * std::fabs(a + b); ++i) {
    const double m = 0.5 * (a + b);
    (SameState(rs.SampleSpeed(m), sa) ? a : b) = m;
  }
  return 0.5 * (a + b);
}

// Rankine-Hugoniot conditions for a shock at speed s between states ahead and behind: the
// fluxes of mass, momentum and energy in the shock frame are continuous.
void ExpectRankineHugoniot(const GasState &q1, const GasState &q2, double s, double gamma) {
  const double w1 = q1.u - s, w2 = q2.u - s;
  const double m1 = q1.rho * w1, m2 = q2.rho * w2;
  const double scale_m =
      std::fabs(q1.rho * q1.u) + std::fabs(q2.rho * q2.u) + std::fabs(s) * (q1.rho + q2.rho);
  EXPECT_NEAR(m1, m2, 1e-13 * scale_m) << "mass flux";
  const double f1 = m1 * w1 + q1.p, f2 = m2 * w2 + q2.p;
  EXPECT_NEAR(f1, f2, 1e-13 * (std::fabs(f1) + std::fabs(f2))) << "momentum flux";
  // Energy: the stagnation enthalpy h + w^2/2 is continuous (m1 = m2 != 0).
  const double h1 = gamma / (gamma - 1) * q1.p / q1.rho + 0.5 * w1 * w1;
  const double h2 = gamma / (gamma - 1) * q2.p / q2.rho + 0.5 * w2 * w2;
  EXPECT_NEAR(h1, h2, 1e-13 * (h1 + h2)) << "energy flux";
  // A physical shock compresses the gas that crosses it (q1 ahead, q2 behind).
  EXPECT_GT(q2.p, q1.p);
  EXPECT_GT(q2.rho, q1.rho);
}

// Speeds bracketing the wave on side K: one strictly beyond it (outside the Lax bounds
// u_K -+ a_K and u* -+ a*_K of every wave speed), and u*, in the star region.
struct Bracket {
  double outside, star;
};

Bracket SideBracket(const RiemannExact &rs, bool left_side) {
  const double g = rs.gamma();
  const GasState k = left_side ? rs.left() : rs.right();
  const double rho_star = left_side ? rs.rho_star_left() : rs.rho_star_right();
  const double sign = left_side ? -1 : 1;
  const double a_k = std::sqrt(g * k.p / k.rho), a_star = std::sqrt(g * rs.p_star() / rho_star);
  const double bound = std::max(sign * (k.u + sign * a_k), sign * (rs.u_star() + sign * a_star));
  return {sign * (bound + 1), rs.u_star()};
}

// Checks the identities of a left or right wave: Rankine-Hugoniot for a shock; isentropy, the
// Riemann invariant and the characteristic speed for a rarefaction fan.
void ExpectWaveIdentities(const RiemannExact &rs, bool left_side) {
  const double g = rs.gamma();
  const GasState data = left_side ? rs.left() : rs.right();
  const double sign = left_side ? -1 : 1;  // Direction from the contact towards the data.
  const Bracket br = SideBracket(rs, left_side);
  const double rho_star = left_side ? rs.rho_star_left() : rs.rho_star_right();
  if (rs.p_star() > data.p) {
    SCOPED_TRACE(left_side ? "left shock" : "right shock");
    // The sampled solution jumps once between the star state and the data.
    // (Start the right search just beyond the contact, which S = u* samples as left.)
    const double past_contact = br.star + 1e-9 * (1 + std::fabs(br.star));
    const double s =
        left_side ? LocateJump(rs, br.outside, br.star) : LocateJump(rs, past_contact, br.outside);
    const double eps = 1e-9 * (1 + std::fabs(s));
    const GasState ahead = rs.SampleSpeed(s + sign * eps);
    const GasState behind = rs.SampleSpeed(s - sign * eps);
    EXPECT_TRUE(SameState(ahead, data));
    EXPECT_DOUBLE_EQ(behind.rho, rho_star);
    EXPECT_DOUBLE_EQ(behind.p, rs.p_star());
    EXPECT_DOUBLE_EQ(behind.u, rs.u_star());
    ExpectRankineHugoniot(ahead, behind, s, g);
  } else {
    SCOPED_TRACE(left_side ? "left rarefaction" : "right rarefaction");
    const double a_k = std::sqrt(g * data.p / data.rho);
    const double head = data.u + sign * a_k;
    const double a_star = std::sqrt(g * rs.p_star() / rho_star);
    const double tail = rs.u_star() + sign * a_star;
    EXPECT_LT(sign * tail, sign * head);
    // The star state on the contact side of the tail is isentropic with the data.
    EXPECT_NEAR(Entropy({rho_star, 0, rs.p_star()}, g), Entropy(data, g), 1e-13 * Entropy(data, g));
    const double invariant = data.u - sign * 2 * a_k / (g - 1);
    for (int i = 0; i <= 64; ++i) {
      const double s = tail + (head - tail) * i / 64.0;
      const GasState q = rs.SampleSpeed(s);
      const double a = std::sqrt(g * q.p / q.rho);
      // Isentropic: p/rho^gamma is that of the data throughout the fan.
      EXPECT_NEAR(Entropy(q, g), Entropy(data, g), 1e-13 * Entropy(data, g)) << "S = " << s;
      // The Riemann invariant u -+ 2a/(gamma-1) carried from the data.
      EXPECT_NEAR(q.u - sign * 2 * a / (g - 1), invariant, 1e-13 * (std::fabs(invariant) + a_k));
      // Self-similar: the fan is the characteristic family u -+ a = x/t.
      EXPECT_NEAR(q.u + sign * a, s, 1e-13 * (std::fabs(s) + a_k));
    }
    // Continuous at the head and tail.
    const GasState at_head = rs.SampleSpeed(head - sign * 1e-12 * a_k);
    EXPECT_NEAR(at_head.rho, data.rho, 1e-9 * data.rho);
    const GasState at_tail = rs.SampleSpeed(tail + sign * 1e-12 * a_k);
    EXPECT_NEAR(at_tail.rho, rho_star, 1e-9 * rho_star);
  }
}

std::string ReferencePath() {
  return std::string(SPHARK_SOURCE_DIR) + "/tests/data/sod_exact_t0.2.csv";
}

}  // namespace

TEST(RiemannExact, SodStarStateToSixteenDigits) {
  const RiemannExact rs = Solve({1, 0, 1}, {0.125, 0, 0.1});
  std::printf("Sod: p* = %.17g  u* = %.17g  rho*L = %.17g  rho*R = %.17g  (%d Newton steps)\n",
              rs.p_star(), rs.u_star(), rs.rho_star_left(), rs.rho_star_right(), rs.iterations());
  EXPECT_NEAR(rs.p_star(), 0.30313017805064679, 2e-16);
  // The same star state in 40-digit arithmetic (mpmath findroot on eqs. 4.5-4.9), to 20 digits.
  EXPECT_NEAR(rs.p_star(), 0.30313017805064682386, 2e-16);
  EXPECT_NEAR(rs.u_star(), 0.92745262004894994908, 4e-16);
  EXPECT_NEAR(rs.rho_star_left(), 0.42631942817849519385, 4e-16);
  EXPECT_NEAR(rs.rho_star_right(), 0.26557371170530706471, 4e-16);
  EXPECT_DOUBLE_EQ(rs.InternalEnergy({1, 0, 1}), 2.5);
  EXPECT_DOUBLE_EQ(rs.InternalEnergy({0.125, 0, 0.1}), 2.0);
}

void ExpectTable43(const RiemannExact &rs, const ToroTest &t) {
  std::printf("Toro test %-14s p* = %.10g  u* = %.10g  rho*L = %.10g  rho*R = %.10g  (%d)\n",
              t.name, rs.p_star(), rs.u_star(), rs.rho_star_left(), rs.rho_star_right(),
              rs.iterations());
  EXPECT_NEAR(rs.p_star(), t.p, PrintedTolerance(t.p, t.dp));
  EXPECT_NEAR(rs.u_star(), t.u, PrintedTolerance(t.u, t.du));
  EXPECT_NEAR(rs.rho_star_left(), t.rho_l, PrintedTolerance(t.rho_l, t.drho_l));
  EXPECT_NEAR(rs.rho_star_right(), t.rho_r, PrintedTolerance(t.rho_r, t.drho_r));
}

TEST(RiemannExact, ToroTable43StarValues) {
  const std::vector<ToroTest> &tests = ToroTests();
  for (int i = 0; i < 4; ++i) {
    SCOPED_TRACE(tests[i].name);
    ExpectTable43(Solve(tests[i].left, tests[i].right), tests[i]);
  }
  // Test 5 from the unrounded star states of tests 3 and 4: Toro's printed digits exactly.
  const RiemannExact t3 = Solve(tests[2].left, tests[2].right);
  const RiemannExact t4 = Solve(tests[3].left, tests[3].right);
  const GasState left{t3.rho_star_right(), t3.u_star(), t3.p_star()};
  const GasState right{t4.rho_star_left(), t4.u_star(), t4.p_star()};
  SCOPED_TRACE(tests[4].name);
  ExpectTable43(Solve(left, right), tests[4]);
  // From Table 4.1's 6-digit data: the input rounding (relative 1e-6) moves the star state
  // by a few parts in 1e6.
  const RiemannExact t5 = Solve(tests[4].left, tests[4].right);
  EXPECT_NEAR(t5.p_star(), tests[4].p, 5e-6 * tests[4].p);
  EXPECT_NEAR(t5.u_star(), tests[4].u, 5e-6 * tests[4].u);
  EXPECT_NEAR(t5.rho_star_left(), tests[4].rho_l, 5e-6 * tests[4].rho_l);
  EXPECT_NEAR(t5.rho_star_right(), tests[4].rho_r, 5e-6 * tests[4].rho_r);
}

TEST(RiemannExact, SodReferenceTable) {
  const std::string path = ReferencePath();
  std::ifstream in(path);
  ASSERT_TRUE(in) << "reference table not found: " << path << " (it ships with the sources)";
  const RiemannExact rs = Solve({1, 0, 1}, {0.125, 0, 0.1});
  std::string line;
  int rows = 0;
  bool star_checked = false;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    if (line[0] == '#') {
      // The header carries the star state: "p*=0.30313017805065 u*=0.92745262004895".
      const size_t ip = line.find("p*="), iu = line.find("u*=");
      if (ip != std::string::npos && iu != std::string::npos) {
        EXPECT_NEAR(rs.p_star(), std::stod(line.substr(ip + 3)), 1e-14);
        EXPECT_NEAR(rs.u_star(), std::stod(line.substr(iu + 3)), 1e-14);
        star_checked = true;
      }
      continue;
    }
    double x, rho, v, p;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf", &x, &rho, &v, &p), 4) << line;
    const GasState q = rs.Sample(x, 0.2, 1.0);
    // The table prints 14 decimals.
    EXPECT_NEAR(q.rho, rho, 1e-13) << "x = " << x;
    EXPECT_NEAR(q.u, v, 1e-13) << "x = " << x;
    EXPECT_NEAR(q.p, p, 1e-13) << "x = " << x;
    ++rows;
  }
  EXPECT_TRUE(star_checked) << "no p*=, u*= in the header of " << path;
  EXPECT_EQ(rows, 201);
}

TEST(RiemannExact, SodWaveStructure) {
  // Sod: left rarefaction, contact, right shock; the seven regions in order at t = 0.2.
  const RiemannExact rs = Solve({1, 0, 1}, {0.125, 0, 0.1});
  const GasState far_l = rs.Sample(0.5, 0.2, 1), far_r = rs.Sample(1.5, 0.2, 1);
  EXPECT_TRUE(SameState(far_l, {1, 0, 1}));
  EXPECT_TRUE(SameState(far_r, {0.125, 0, 0.1}));
  const GasState star_l = rs.Sample(1.1, 0.2, 1), star_r = rs.Sample(1.3, 0.2, 1);
  EXPECT_DOUBLE_EQ(star_l.rho, rs.rho_star_left());
  EXPECT_DOUBLE_EQ(star_r.rho, rs.rho_star_right());
  EXPECT_EQ(star_l.p, star_r.p);
  EXPECT_EQ(star_l.u, star_r.u);
  // The contact moves at u*.
  const double contact = LocateJump(rs, 0.5, 1.5);
  EXPECT_NEAR(contact, rs.u_star(), 1e-14);
  // Density falls monotonically through the fan.
  double prev = 1;
  for (double x = 0.7; x < 1.0; x += 0.001) {
    const double rho = rs.Sample(x, 0.2, 1).rho;
    EXPECT_LE(rho, prev);
    prev = rho;
  }
}

TEST(RiemannExact, ShockAndRarefactionIdentities) {
  for (const ToroTest &t : ToroTests()) {
    SCOPED_TRACE(t.name);
    const RiemannExact rs = Solve(t.left, t.right);
    ExpectWaveIdentities(rs, true);
    ExpectWaveIdentities(rs, false);
  }
  // Strong and weak shocks, and a different gamma.
  ExpectWaveIdentities(Solve({1, 0, 1e5}, {1, 0, 1e-5}), false);
  ExpectWaveIdentities(Solve({1, 0, 1.01}, {1, 0, 1}), false);
  ExpectWaveIdentities(Solve({1, 0, 1}, {0.125, 0, 0.1}, 5.0 / 3), true);
  ExpectWaveIdentities(Solve({1, 0, 1}, {0.125, 0, 0.1}, 5.0 / 3), false);
}

TEST(RiemannExact, MirrorSymmetry) {
  // Reflect x -> -x: swap the sides and negate the velocities.
  for (const ToroTest &t : ToroTests()) {
    SCOPED_TRACE(t.name);
    const RiemannExact rs = Solve(t.left, t.right);
    const RiemannExact mr =
        Solve({t.right.rho, -t.right.u, t.right.p}, {t.left.rho, -t.left.u, t.left.p});
    EXPECT_NEAR(mr.p_star(), rs.p_star(), 1e-14 * rs.p_star());
    const double uscale = 1e-14 * (std::fabs(t.left.u) + std::fabs(t.right.u) + 1);
    EXPECT_NEAR(mr.u_star(), -rs.u_star(), uscale);
    EXPECT_NEAR(mr.rho_star_left(), rs.rho_star_right(), 1e-14 * rs.rho_star_right());
    EXPECT_NEAR(mr.rho_star_right(), rs.rho_star_left(), 1e-14 * rs.rho_star_left());
    // Sample off the waves' own positions (a shock sampled exactly on itself may fall either
    // side in the two problems).
    for (int i = -50; i <= 50; ++i) {
      const double d = 0.0137 * i + 0.00061;
      const GasState a = rs.Sample(0.5 + d, 0.035, 0.5);
      const GasState b = mr.Sample(0.5 - d, 0.035, 0.5);
      EXPECT_NEAR(b.rho, a.rho, 1e-12 * a.rho) << "d = " << d;
      EXPECT_NEAR(b.u, -a.u, 1e-12 * (std::fabs(a.u) + 1)) << "d = " << d;
      EXPECT_NEAR(b.p, a.p, 1e-12 * a.p) << "d = " << d;
    }
  }
}

TEST(RiemannExact, GalileanInvariance) {
  // Adding V to both velocities moves the whole solution at V.
  const double v = -3.25;
  for (const ToroTest &t : ToroTests()) {
    SCOPED_TRACE(t.name);
    const RiemannExact rs = Solve(t.left, t.right);
    const RiemannExact mv =
        Solve({t.left.rho, t.left.u + v, t.left.p}, {t.right.rho, t.right.u + v, t.right.p});
    EXPECT_NEAR(mv.p_star(), rs.p_star(), 1e-14 * rs.p_star());
    EXPECT_NEAR(mv.u_star(), rs.u_star() + v, 1e-13 * (std::fabs(rs.u_star()) + 4));
    for (int i = -40; i <= 40; ++i) {
      const double s = 0.731 * i + 0.0123;
      const GasState a = rs.SampleSpeed(s), b = mv.SampleSpeed(s + v);
      EXPECT_NEAR(b.rho, a.rho, 1e-12 * a.rho) << "S = " << s;
      EXPECT_NEAR(b.u, a.u + v, 1e-12 * (std::fabs(a.u) + 4)) << "S = " << s;
      EXPECT_NEAR(b.p, a.p, 1e-12 * a.p) << "S = " << s;
    }
  }
}

TEST(RiemannExact, UniformStateAndLoneContact) {
  // Equal states: nothing happens.
  const RiemannExact uni = Solve({0.7, 0.3, 2.5}, {0.7, 0.3, 2.5});
  EXPECT_NEAR(uni.p_star(), 2.5, 1e-15 * 2.5);
  EXPECT_NEAR(uni.u_star(), 0.3, 1e-15);
  for (double x : {-5.0, -0.1, 0.0, 0.1, 5.0}) {
    const GasState q = uni.Sample(x, 1, 0);
    EXPECT_NEAR(q.rho, 0.7, 1e-15);
    EXPECT_NEAR(q.u, 0.3, 1e-15);
    EXPECT_NEAR(q.p, 2.5, 1e-14);
  }
  // Equal p and u, different densities: a contact at u, no other waves.
  const RiemannExact con = Solve({1, -0.5, 1}, {0.1, -0.5, 1});
  EXPECT_NEAR(con.p_star(), 1, 1e-15);
  EXPECT_NEAR(con.u_star(), -0.5, 1e-15);
  EXPECT_NEAR(con.rho_star_left(), 1, 1e-15);
  EXPECT_NEAR(con.rho_star_right(), 0.1, 1e-15);
  EXPECT_NEAR(con.Sample(-0.5 - 1e-9, 1, 0).rho, 1, 1e-15);
  EXPECT_NEAR(con.Sample(-0.5 + 1e-9, 1, 0).rho, 0.1, 1e-15);
}

TEST(RiemannExact, InvalidDataIsAnError) {
  RiemannExact rs;
  const GasState ok{1, 0, 1};
  EXPECT_NE(RiemannExact::Create({-1, 0, 1}, ok, kGamma, &rs), 0);    // Negative density.
  EXPECT_NE(RiemannExact::Create(ok, {0, 0, 1}, kGamma, &rs), 0);     // Zero density.
  EXPECT_NE(RiemannExact::Create(ok, {1, 0, -0.1}, kGamma, &rs), 0);  // Negative pressure.
  EXPECT_NE(RiemannExact::Create({1, 0, 0}, ok, kGamma, &rs), 0);     // Zero pressure.
  EXPECT_NE(RiemannExact::Create({NAN, 0, 1}, ok, kGamma, &rs), 0);
  EXPECT_NE(RiemannExact::Create(ok, {1, INFINITY, 1}, kGamma, &rs), 0);
  EXPECT_NE(RiemannExact::Create(ok, ok, 1.0, &rs), 0);  // gamma = 1.
  EXPECT_NE(RiemannExact::Create(ok, ok, 0.5, &rs), 0);  // gamma < 1.
  EXPECT_NE(RiemannExact::Create(ok, ok, NAN, &rs), 0);
  EXPECT_NE(RiemannExact::Create(ok, ok, kGamma, nullptr), 0);
  // Toro's vacuum-generating data (section 4.6): u_R - u_L beyond 2(a_L + a_R)/(gamma - 1).
  EXPECT_NE(RiemannExact::Create({1, -20, 0.4}, {1, 20, 0.4}, kGamma, &rs), 0);
  EXPECT_NE(RiemannExact::Create({1, -20, 1}, {0.125, 20, 0.1}, kGamma, &rs), 0);
  // Just inside the positivity condition (eq. 4.40) is still a solution, with tiny p*.
  const double a = std::sqrt(kGamma * 0.4);
  const double crit = 2 * 2 * a / (kGamma - 1);
  EXPECT_EQ(RiemannExact::Create({1, -0.49 * crit, 0.4}, {1, 0.49 * crit, 0.4}, kGamma, &rs), 0);
  EXPECT_GT(rs.p_star(), 0);
  EXPECT_LT(rs.p_star(), 1e-3 * 0.4);
  EXPECT_NEAR(rs.u_star(), 0, 1e-14);
  EXPECT_NE(RiemannExact::Create({1, -0.51 * crit, 0.4}, {1, 0.51 * crit, 0.4}, kGamma, &rs), 0);
}
