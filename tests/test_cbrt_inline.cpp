// CbrtInline (src/util/cbrt_inline.hpp) against the C library's cbrt: the same bits over the
// arguments of the h solve's Newton update (x_new / x near 1), over every binade of the normal
// numbers, and at the edges of the inline range; the arguments it hands back to std::cbrt
// (zero, negative, subnormal, inf, NaN) give what std::cbrt gives.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "util/cbrt_inline.hpp"

namespace {

std::uint64_t Bits(double x) { return std::bit_cast<std::uint64_t>(x); }

// The count of arguments whose CbrtInline and std::cbrt differ in any bit (the first few
// reported).
int Mismatches(const std::vector<double> &xs) {
  int bad = 0;
  for (double x : xs) {
    const double a = sphark::CbrtInline(x), b = std::cbrt(x);
    if (Bits(a) != Bits(b) && !(std::isnan(a) && std::isnan(b))) {
      if (++bad <= 5) ADD_FAILURE() << "cbrt(" << x << "): inline " << a << ", libm " << b;
    }
  }
  return bad;
}

#if defined(__GLIBC__)
TEST(CbrtInline, EqualsLibmNearOne) {
  // The Newton update's ratio x_new / x: within a few percent of 1 once it converges.
  std::mt19937_64 rng(20261222);
  std::uniform_real_distribution<double> near(0.9, 1.1), wide(1e-3, 8.0);
  std::vector<double> xs;
  for (int i = 0; i < 4000000; ++i) xs.push_back(near(rng));
  for (int i = 0; i < 2000000; ++i) xs.push_back(wide(rng));
  // Every double within 2^20 ulps of 1, on both sides (one binade boundary).
  for (std::int64_t k = -(1 << 20); k <= (1 << 20); ++k)
    xs.push_back(std::bit_cast<double>((std::uint64_t)((std::int64_t)Bits(1.0) + k)));
  EXPECT_EQ(Mismatches(xs), 0);
}

TEST(CbrtInline, EqualsLibmOverEveryBinade) {
  // 1000 random mantissas in every binade of the normal numbers (each residue of the exponent
  // mod 3, both signs of the exponent), including the ones left to std::cbrt.
  std::mt19937_64 rng(7);
  std::vector<double> xs;
  for (std::uint64_t e = 1; e <= 2046; ++e)
    for (int i = 0; i < 1000; ++i) xs.push_back(std::bit_cast<double>(e << 52 | (rng() >> 12)));
  EXPECT_EQ(Mismatches(xs), 0);
}
#endif

TEST(CbrtInline, SpecialArgumentsAsLibm) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  const std::vector<double> xs = {0.0,   -0.0, -1.0, -27.0, 4.9e-324, 2.2e-308, 1e-300, 1e300,
                                  1.7e308, inf, -inf, std::numeric_limits<double>::quiet_NaN(),
                                  1.0,   8.0,  27.0, 0.125, 0.5,      2.0,      3.0,    1e-5};
  EXPECT_EQ(Mismatches(xs), 0);
  // (glibc's cbrt is not correctly rounded: cbrt(27) is 3 - 1 ulp there, so the exact cubes are
  // compared with std::cbrt like the rest, not with their roots.)
}

}  // namespace
