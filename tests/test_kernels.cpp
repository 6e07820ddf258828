// test_kernels.cpp — tests of the smoothing kernels (sphark/kernel.hpp), every kernel in 1, 2
// and 3 dimensions: normalisation against closed forms and by an independent quadrature in r,
// derivatives against finite differences, sign and monotonicity, compact support, the tables
// against the formulas they were expanded from, the errors of Kernel::Create, and the
// compile-time evaluators of the hot loops (ProfileFor) against Kernel::profile bit for bit.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <utility>
#include <cmath>
#include <numbers>
#include <string>
#include <tuple>
#include <vector>

#include "kernels/kernel_fixed.hpp"
#include "sphark/kernel.hpp"

namespace sphark {
namespace {

constexpr double kPi = std::numbers::pi;

const std::vector<std::string> kAllKernels = {"cubic",     "quintic", "wendland2", "wendland4",
                                              "wendland6", "tophat",  "gaussian"};

// Interior branch points of each profile in q (written down here, not read from the table).
std::vector<double> BranchPoints(const std::string &name) {
  if (name == "cubic") return {0.5};
  if (name == "quintic") return {1.0 / 3.0, 2.0 / 3.0};
  return {};
}

// The profiles as written in the papers, for q in [0, 1).
double ReferenceProfile(const std::string &name, int dim, double q) {
  auto pos5 = [](double x) { return x > 0 ? std::pow(x, 5) : 0.0; };
  const double u = 1 - q;
  if (name == "cubic") return q <= 0.5 ? 6 * q * q * q - 6 * q * q + 1 : 2 * u * u * u;
  if (name == "quintic") {
    const double s = 3 * q;
    return pos5(3 - s) - 6 * pos5(2 - s) + 15 * pos5(1 - s);
  }
  if (name == "wendland2")
    return dim == 1 ? std::pow(u, 3) * (1 + 3 * q) : std::pow(u, 4) * (1 + 4 * q);
  if (name == "wendland4")
    return dim == 1 ? std::pow(u, 5) * (1 + 5 * q + 8 * q * q)
                    : std::pow(u, 6) * (1 + 6 * q + 35.0 / 3.0 * q * q);
  if (name == "wendland6")
    return dim == 1 ? std::pow(u, 7) * (1 + 7 * q + 19 * q * q + 21 * q * q * q)
                    : std::pow(u, 8) * (1 + 8 * q + 25 * q * q + 32 * q * q * q);
  if (name == "tophat") return 1.0;
  if (name == "gaussian") return std::exp(-9 * q * q) - std::exp(-9.0);
  ADD_FAILURE() << "no reference profile for " << name;
  return 0;
}

// sigma_d in closed form: the literature values (M6 and the truncated Gaussian rescaled or
// integrated by hand for support h).
double ExpectedSigma(const std::string &name, int dim) {
  const int i = dim - 1;
  if (name == "cubic") return std::array{4.0 / 3.0, 40 / (7 * kPi), 8 / kPi}[i];
  // M6 with support 3h has 1/120, 7/(478 pi), 1/(120 pi); support h multiplies by 3^d.
  if (name == "quintic") return std::array{3.0 / 120.0, 63 / (478 * kPi), 27 / (120 * kPi)}[i];
  // Dehnen & Aly 2012, Table 1.
  if (name == "wendland2") return std::array{5.0 / 4.0, 7 / kPi, 21 / (2 * kPi)}[i];
  if (name == "wendland4") return std::array{3.0 / 2.0, 9 / kPi, 495 / (32 * kPi)}[i];
  if (name == "wendland6") return std::array{55.0 / 32.0, 78 / (7 * kPi), 1365 / (64 * kPi)}[i];
  if (name == "tophat") return 1 / UnitBallVolume(dim);
  if (name == "gaussian") {
    // int_0^1 (exp(-9 q^2) - exp(-9)) q^(d-1) dq with erf.
    const double e9 = std::exp(-9.0), erf3 = std::erf(3.0), sp = std::sqrt(kPi);
    const double m[3] = {sp / 6 * erf3 - e9, (1 - e9) / 18 - e9 / 2,
                         sp / 108 * erf3 - e9 / 18 - e9 / 3};
    const double area[3] = {2, 2 * kPi, 4 * kPi};
    return 1 / (area[i] * m[i]);
  }
  ADD_FAILURE() << "no expected sigma for " << name;
  return 0;
}

// Composite Simpson on [a, b] with n (even) intervals; the ends are taken as the limits from
// inside, so that a jump there (top hat at |r| = h) is not sampled.
template <class F>
double Simpson(F f, double a, double b, int n) {
  const double dx = (b - a) / n;
  double s = f(std::nextafter(a, b)) + f(std::nextafter(b, a));
  for (int k = 1; k < n; ++k) s += (k % 2 ? 4 : 2) * f(a + k * dx);
  return s * dx / 3;
}

class KernelTest : public ::testing::TestWithParam<std::tuple<std::string, int>> {
 protected:
  void SetUp() override {
    name_ = std::get<0>(GetParam());
    dim_ = std::get<1>(GetParam());
    ASSERT_EQ(Kernel::Create(name_.c_str(), dim_, &k_), 0);
  }
  // r values in (0, h) at least margin * h away from the branch points and from h.
  std::vector<double> SampleRadii(double h, double margin, int n) const {
    std::vector<double> r;
    for (int i = 0; i < n; ++i) {
      const double q = (i + 0.371) / n;
      bool ok = q < 1 - margin;
      for (double qb : BranchPoints(name_)) ok = ok && std::abs(q - qb) > margin;
      if (ok) r.push_back(q * h);
    }
    return r;
  }
  std::string name_;
  int dim_ = 0;
  Kernel k_;
};

TEST_P(KernelTest, Accessors) {
  EXPECT_EQ(k_.name(), name_);
  EXPECT_EQ(k_.dim(), dim_);
  EXPECT_GT(std::string(k_.description()).size(), 0u);
}

// sigma_d computed by Create against closed forms (the brief's cubic values among them).
TEST_P(KernelTest, SigmaMatchesClosedForm) {
  const double expected = ExpectedSigma(name_, dim_);
  EXPECT_NEAR(k_.sigma(), expected, 1e-14 * expected) << name_ << " d=" << dim_;
}

// int W dV = 1 by composite Simpson in r, split at the branch points, with h = 0.7.
TEST_P(KernelTest, NormalisedByQuadrature) {
  const double h = 0.7;
  std::vector<double> edges = {0.0};
  for (double qb : BranchPoints(name_)) edges.push_back(qb * h);
  edges.push_back(h);
  double integral = 0;
  for (size_t i = 0; i + 1 < edges.size(); ++i) {
    if (dim_ == 1) {
      // int_{-h}^{h} W(|x|) dx as the two halves [-b, -a] and [a, b].
      integral +=
          Simpson([&](double x) { return k_.W(std::abs(x), h); }, -edges[i + 1], -edges[i], 4000);
      integral += Simpson([&](double x) { return k_.W(x, h); }, edges[i], edges[i + 1], 4000);
    } else {
      const double area = dim_ == 2 ? 2 * kPi : 4 * kPi;
      integral += area * Simpson([&](double r) { return k_.W(r, h) * std::pow(r, dim_ - 1); },
                                 edges[i], edges[i + 1], 4000);
    }
  }
  EXPECT_NEAR(integral, 1.0, 1e-9) << name_ << " d=" << dim_;
}

// dW/dr and dW/dh against central differences, for two smoothing lengths.
TEST_P(KernelTest, DerivativesMatchFiniteDifferences) {
  for (double h : {0.7, 2.3}) {
    const double d = 1e-5 * h;
    // Natural size of dW/dr and dW/dh: sigma / h^(d+1).
    const double scale = k_.sigma() / std::pow(h, dim_ + 1);
    for (double r : SampleRadii(h, 1e-4, 997)) {
      const double fd_r = (k_.W(r + d, h) - k_.W(r - d, h)) / (2 * d);
      const double fd_h = (k_.W(r, h + d) - k_.W(r, h - d)) / (2 * d);
      const double dr = k_.dWdr(r, h), dh = k_.dWdh(r, h);
      EXPECT_NEAR(dr, fd_r, 1e-7 * scale + 1e-6 * std::abs(dr)) << name_ << " r/h=" << r / h;
      EXPECT_NEAR(dh, fd_h, 1e-7 * scale + 1e-6 * std::abs(dh)) << name_ << " r/h=" << r / h;
    }
  }
}

// eval() returns exactly W() and dWdr(); profile() is W scaled back.
TEST_P(KernelTest, EvalConsistent) {
  const double h = 1.3;
  for (double r : SampleRadii(h, 0, 211)) {
    double w, dw, f, df;
    k_.eval(r, h, &w, &dw);
    EXPECT_EQ(w, k_.W(r, h));
    EXPECT_EQ(dw, k_.dWdr(r, h));
    k_.profile(r / h, &f, &df);
    EXPECT_NEAR(w, k_.sigma() / std::pow(h, dim_) * f, 1e-13 * k_.sigma() / std::pow(h, dim_));
  }
}

// W >= 0 and dW/dr <= 0 on a fine grid and on points accumulating at r = h.
TEST_P(KernelTest, NonNegativeAndNonIncreasing) {
  const double h = 0.7;
  const double wscale = k_.sigma() / std::pow(h, dim_);
  std::vector<double> r;
  for (int i = 0; i <= 100000; ++i) r.push_back(h * i / 100000.0);
  for (int k = 1; k <= 52; ++k) r.push_back(h * (1 - std::ldexp(1.0, -k)));
  r.push_back(std::nextafter(h, 0.0));
  for (double x : r) {
    double w, dw;
    k_.eval(x, h, &w, &dw);
    ASSERT_GE(w, 0.0) << name_ << " d=" << dim_ << " r/h=" << x / h;
    ASSERT_LE(dw, 1e-12 * wscale / h) << name_ << " d=" << dim_ << " r/h=" << x / h;
  }
}

// Compact support: W, dW/dr, dW/dh exactly 0 at r = h and beyond; W -> 0 as r -> h (but the
// top hat).
TEST_P(KernelTest, ZeroOutsideSupport) {
  const double h = 0.7;
  for (double r : {h, std::nextafter(h, 1.0), 1.0001 * h, 2 * h, 1e6 * h}) {
    double w = -1, dw = -1;
    k_.eval(r, h, &w, &dw);
    EXPECT_EQ(w, 0.0) << r;
    EXPECT_EQ(dw, 0.0) << r;
    EXPECT_EQ(k_.W(r, h), 0.0) << r;
    EXPECT_EQ(k_.dWdr(r, h), 0.0) << r;
    EXPECT_EQ(k_.dWdh(r, h), 0.0) << r;
  }
  double f = -1, df = -1;
  k_.profile(1.0, &f, &df);
  EXPECT_EQ(f, 0.0);
  EXPECT_EQ(df, 0.0);
  if (name_ != "tophat") {
    EXPECT_LT(k_.W(std::nextafter(h, 0.0), h), 1e-12 * k_.sigma() / std::pow(h, dim_));
  }
}

// The table reproduces the factored / bracket formulas (the quintic's bracket form among
// them), absolutely on [0, 1) and relatively on points accumulating at q = 1.
TEST_P(KernelTest, ProfileMatchesFormula) {
  const double f0 = ReferenceProfile(name_, dim_, 0.0);
  for (int i = 0; i < 10000; ++i) {
    const double q = i / 10000.0;
    double f, df;
    k_.profile(q, &f, &df);
    EXPECT_NEAR(f, ReferenceProfile(name_, dim_, q), 1e-13 * f0) << name_ << " q=" << q;
  }
  if (name_ == "gaussian" || name_ == "tophat") return;
  for (int k = 2; k <= 40; ++k) {
    const double q = 1 - std::ldexp(1.0, -k);
    double f, df;
    k_.profile(q, &f, &df);
    const double ref = ReferenceProfile(name_, dim_, q);
    EXPECT_NEAR(f, ref, 1e-12 * ref) << name_ << " q=1-2^-" << k;
  }
}

// f and f' are continuous across the branch points.
TEST_P(KernelTest, ContinuousAtBranchPoints) {
  for (double qb : BranchPoints(name_)) {
    double fl, dfl, fr, dfr;
    k_.profile(std::nextafter(qb, 0.0), &fl, &dfl);
    k_.profile(qb, &fr, &dfr);
    EXPECT_NEAR(fl, fr, 1e-12 * std::abs(fr)) << name_ << " q=" << qb;
    EXPECT_NEAR(dfl, dfr, 1e-12 * std::abs(dfr) + 1e-12) << name_ << " q=" << qb;
  }
}

INSTANTIATE_TEST_SUITE_P(AllKernels, KernelTest,
                         ::testing::Combine(::testing::ValuesIn(kAllKernels),
                                            ::testing::Values(1, 2, 3)),
                         [](const auto &info) {
                           return std::get<0>(info.param) + "_" +
                                  std::to_string(std::get<1>(info.param)) + "d";
                         });

// ProfileFor<I, D> (the evaluator the h solve and force pass use) gives exactly the bits of
// Kernel::profile, for every table entry and dimension, inside, at and beyond the support, at
// and next to the branch points.
template <std::size_t I, int D>
void ExpectFixedEqualsRuntime() {
  const KernelShape &shape = detail::KernelTable()[I];
  Kernel k;
  ASSERT_EQ(Kernel::Create(shape.name, D, &k), 0);
  const ProfileFor<I, D> fixed(k);
  std::vector<double> qs = {0.0, 1.0, std::nextafter(1.0, 0.0), std::nextafter(1.0, 2.0), 1.5};
  for (int i = 0; i <= 4000; ++i) qs.push_back(i / 4000.0 * 1.01);
  for (double qb : BranchPoints(shape.name))
    for (double q : {qb, std::nextafter(qb, 0.0), std::nextafter(qb, 2.0)}) qs.push_back(q);
  for (double q : qs) {
    double f0, df0, f1, df1;
    k.profile(q, &f0, &df0);
    fixed(q, &f1, &df1);
    EXPECT_EQ(std::bit_cast<std::uint64_t>(f0), std::bit_cast<std::uint64_t>(f1))
        << shape.name << " d=" << D << " q=" << q;
    EXPECT_EQ(std::bit_cast<std::uint64_t>(df0), std::bit_cast<std::uint64_t>(df1))
        << shape.name << " d=" << D << " q=" << q;
    // The branch-free form of the vectorised loops gives the same bits.
    double f2, df2;
    fixed.Blend(q, &f2, &df2);
    EXPECT_EQ(std::bit_cast<std::uint64_t>(f0), std::bit_cast<std::uint64_t>(f2))
        << shape.name << " d=" << D << " q=" << q << " (Blend)";
    EXPECT_EQ(std::bit_cast<std::uint64_t>(df0), std::bit_cast<std::uint64_t>(df2))
        << shape.name << " d=" << D << " q=" << q << " (Blend)";
  }
}

TEST(FixedProfile, EqualsKernelProfileBitForBit) {
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    (ExpectFixedEqualsRuntime<I, 1>(), ...);
    (ExpectFixedEqualsRuntime<I, 2>(), ...);
    (ExpectFixedEqualsRuntime<I, 3>(), ...);
  }
  (std::make_index_sequence<kKernelTableSize>());
}

// The top hat: W = 1 / (V_d h^d), dW/dr = 0 and dW/dh = -d W / h inside the support.
class TopHatTest : public ::testing::TestWithParam<int> {};

TEST_P(TopHatTest, ValueAndDerivatives) {
  const int dim = GetParam();
  Kernel k;
  ASSERT_EQ(Kernel::Create("tophat", dim, &k), 0);
  const double h = 0.7;
  for (int i = 0; i < 100; ++i) {
    const double r = (i + 0.5) / 100 * h;
    EXPECT_EQ(k.dWdr(r, h), 0.0);
    EXPECT_DOUBLE_EQ(k.dWdh(r, h), -dim * k.W(r, h) / h);
    EXPECT_DOUBLE_EQ(k.W(r, h), 1 / (UnitBallVolume(dim) * std::pow(h, dim)));
  }
}

INSTANTIATE_TEST_SUITE_P(Dims, TopHatTest, ::testing::Values(1, 2, 3));

TEST(KernelNames, ListsAllKernels) {
  EXPECT_EQ(Kernel::Names(), kAllKernels);
  EXPECT_EQ(Kernel::NamesJoined(),
            "cubic, quintic, wendland2, wendland4, wendland6, tophat, gaussian");
}

TEST(KernelCreate, UnknownNameIsAnError) {
  Kernel k;
  const PetscErrorCode ierr = Kernel::Create("sinc", 3, &k);
  EXPECT_EQ(ierr, PETSC_ERR_ARG_UNKNOWN_TYPE);
  const char *text = nullptr;
  char *specific = nullptr;
  PetscErrorMessage(ierr, &text, &specific);
  ASSERT_NE(specific, nullptr);
  EXPECT_NE(std::string(specific).find("known kernels: cubic, quintic"), std::string::npos)
      << specific;
  EXPECT_NE(Kernel::Create("", 3, &k), 0);
  EXPECT_NE(Kernel::Create("Cubic", 3, &k), 0);
  EXPECT_NE(Kernel::Create(nullptr, 3, &k), 0);
}

TEST(KernelCreate, BadDimensionIsAnError) {
  Kernel k;
  for (int dim : {0, 4, -1}) EXPECT_EQ(Kernel::Create("cubic", dim, &k), PETSC_ERR_ARG_OUTOFRANGE);
  EXPECT_NE(Kernel::Create("cubic", 1, nullptr), 0);
}

}  // namespace
}  // namespace sphark
