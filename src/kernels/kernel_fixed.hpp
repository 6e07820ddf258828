// kernel_fixed.hpp — the profiles of the kernel table with their coefficients as compile-time
// constants, for the hot loops (Hydro's h solve and force pass).
//
// FixedProfile<I, D> evaluates entry I of detail::kKernelTable in dimension D with exactly the
// operations of Kernel::profile (branch search, then Horner in t = q - q0 for f and f'), so its
// results are bit-identical; but the number of branches, their ends and the Horner lengths are
// constants, so the branch search and the loops unroll and the coefficients become immediates.
// A traversal takes the profile as a template parameter and is dispatched once (at
// Hydro::Setup), not per call. RuntimeProfile wraps a Kernel for the entries that are not
// polynomial tables (the Gaussian). ProfileFor<I, D> picks one or the other; the table is still
// the only place a kernel is defined.
#pragma once

#include <cstddef>
#include <iterator>
#include <type_traits>

#include "kernels/kernel_table.hpp"
#include "sphark/kernel.hpp"

namespace sphark {

template <std::size_t I, int D>
class FixedProfile {
 public:
  explicit FixedProfile(const Kernel &) {}

  // f(q) and df/dq; both exactly 0 for q >= 1 (and NaN), as Kernel::profile.
  void operator()(double q, double *f, double *dfdq) const {
    if (!(q < 1.0)) {
      *f = 0.0;
      *dfdq = 0.0;
      return;
    }
    Branch<0>(q, f, dfdq);
  }

  // The same values without branches: every branch's polynomial is evaluated and the right one
  // selected, so a loop over many q vectorises (the polynomial of a branch outside its range is
  // finite and discarded). Bit-identical to operator().
  static void Blend(double q, double *f, double *dfdq) {
    double fv = 0.0, dv = 0.0;
    Select<kProfile.nbranch - 1>(q, &fv, &dv);
    *f = fv;
    *dfdq = dv;
  }

 private:
  static constexpr const KernelProfile &kProfile = detail::kKernelTable[I].profile[D - 1];
  static_assert(detail::kKernelTable[I].gaussian_width == 0, "not a polynomial table");
  static_assert(kProfile.nbranch >= 1 && kProfile.nbranch <= 3);

  // The first branch B' >= B with q < q_end (the last one ends at 1 > q).
  template <int B>
  static void Branch(double q, double *f, double *dfdq) {
    if constexpr (B + 1 < kProfile.nbranch) {
      if (!(q < kProfile.branch[B].q_end)) return Branch<B + 1>(q, f, dfdq);
    }
    Horner<B>(q, f, dfdq);
  }

  // Branches B, B-1, ..., 0 over the value for q >= their end (0 beyond the support).
  template <int B>
  static void Select(double q, double *f, double *dfdq) {
    double fb, db;
    Horner<B>(q, &fb, &db);
    const bool inside = q < kProfile.branch[B].q_end;
    *f = inside ? fb : *f;
    *dfdq = inside ? db : *dfdq;
    if constexpr (B > 0) Select<B - 1>(q, f, dfdq);
  }

  // Horner in t = q - q0 for the value and, alongside, its derivative (Kernel::Profile's loop).
  template <int B>
  static void Horner(double q, double *f, double *dfdq) {
    constexpr KernelBranch b = kProfile.branch[B];
    const double t = q - b.q0;
    double p = b.c[b.ncoef - 1];
    double dp = 0.0;
#pragma GCC unroll 12
    for (int j = b.ncoef - 2; j >= 0; --j) {
      dp = dp * t + p;
      p = p * t + b.c[j];
    }
    *f = p;
    *dfdq = dp;
  }
};

// Kernel::profile behind the same call (the kernels that are not polynomial tables).
class RuntimeProfile {
 public:
  explicit RuntimeProfile(const Kernel &kernel) : kernel_(kernel) {}
  void operator()(double q, double *f, double *dfdq) const { kernel_.profile(q, f, dfdq); }
  // Not vectorisable (exp): the same call.
  void Blend(double q, double *f, double *dfdq) const { kernel_.profile(q, f, dfdq); }

 private:
  Kernel kernel_;
};

// The evaluator of table entry I in dimension D.
template <std::size_t I, int D>
using ProfileFor = std::conditional_t<(detail::kKernelTable[I].gaussian_width > 0), RuntimeProfile,
                                      FixedProfile<I, D>>;

// Number of table entries.
inline constexpr std::size_t kKernelTableSize = std::size(detail::kKernelTable);

}  // namespace sphark
