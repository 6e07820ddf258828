// CbrtInline: the cube root of the GNU C library's libm (glibc 2.36,
// sysdeps/ieee754/dbl-64/s_cbrt.c: a degree-6 polynomial guess on the mantissa in [0.5, 1),
// one Halley step u (u^3 + 2 m) / (2 u^3 + m), the factor 2^((e mod 3)/3), then 2^(e/3)),
// written inline so that the h solve's Newton update pays neither the call nor the
// out-of-line frexp and ldexp that cbrt makes. The same operations in the same order, with
// frexp and ldexp by bit operations, which are exact for normal numbers: the same bits as
// std::cbrt for every positive normal x whose root is normal (tests/test_cbrt_inline.cpp checks
// this against std::cbrt over ~10^7 arguments). Other arguments (zero, negative, subnormal,
// inf, NaN) go to std::cbrt.
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>

#include "util/target_clones.hpp"

namespace sphark {

SPHARK_INLINE double CbrtInline(double x) {
  const std::uint64_t bits = std::bit_cast<std::uint64_t>(x);
  const int biased = (int)(bits >> 52);  // sign bit included: negative x is >= 2048
  // Positive normal numbers (biased exponent 1 ... 2046); far from the ends, so the result's
  // power of two is a normal number too.
  if (biased < 16 || biased > 2030) return std::cbrt(x);
  // frexp: x = xm 2^xe with xm in [0.5, 1).
  const int xe = biased - 1022;
  const double xm = std::bit_cast<double>((bits & 0x000fffffffffffffULL) | 0x3fe0000000000000ULL);
  constexpr double kCbrt2 = 1.2599210498948731648;     // 2^(1/3)
  constexpr double kSqrCbrt2 = 1.5874010519681994748;  // 2^(2/3)
  constexpr double kFactor[5] = {1.0 / kSqrCbrt2, 1.0 / kCbrt2, 1.0, kCbrt2, kSqrCbrt2};
  const double u =
      (0.354895765043919860 +
       ((1.50819193781584896 +
         ((-2.11499494167371287 +
           ((2.44693122563534430 +
             ((-1.83469277483613086 + (0.784932344976639262 - 0.145263899385486377 * xm) * xm) *
              xm)) *
            xm)) *
          xm)) *
        xm));
  const double t2 = u * u * u;
  const double ym = u * (t2 + 2.0 * xm) / (2.0 * t2 + xm) * kFactor[2 + xe % 3];
  // ldexp(ym, xe / 3): a product by a power of two, exact while the result is normal.
  const double scale = std::bit_cast<double>((std::uint64_t)(1023 + xe / 3) << 52);
  return ym * scale;
}

}  // namespace sphark
