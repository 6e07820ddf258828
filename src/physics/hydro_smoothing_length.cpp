// The smoothing-length solve of the SPH right-hand side (include/sphark/hydro.hpp): per particle,
// h and rho by Newton-Raphson on
//   G(x) = rho(h) h^d - m_a eta^d = 0,  x = h^d,  rho(h) = sum_b m_b W(r_ab, h)
// (Price 2012, J. Comput. Phys. 231, 759, eqs. 10 and 26-29; in x = h^d, G is linear where rho
// does not vary with h), with a bracketing fallback, and the grad-h term
// Omega_a = 1 + h_a/(d rho_a) drho_a/dh_a (eq. 27). The starting guesses: particles are taken
// along a Morton curve in chunks, each chunk's first particle starting from the distance to its
// k-th nearest neighbour and the others from their predecessor's converged h, unless the count
// of neighbours within half of it says the gas is much denser there (then from that count).
//
// The sums run over the particle's Verlet list, sorted by index (distances computed once per
// call and kept for the passes after it, then the working set within about 1.06 h kept side by
// side, narrowed in place as the iterates settle), the terms vectorised (AVX2 where the CPU has
// it: SPHARK_CLONES) and
// added in index order; terms beyond the support are exact zeros, so the sums do not depend on
// which list covers the support. Where h outgrows the list, the candidates come from the kept tree, sorted.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <type_traits>
#include <utility>
#include <vector>

#include "kernels/kernel_fixed.hpp"
#include "physics/hydro_geometry.hpp"
#include "physics/hydro_work.hpp"
#include "physics/lane_sums.hpp"
#include "sphark/hydro.hpp"
#include "util/cbrt_inline.hpp"
#include "util/kth_smallest.hpp"

namespace sphark {

namespace {
// The Newton iterations sum over the candidates within this times the current iterate (widened
// when an iterate passes it): fewer kernel evaluations than the whole list.
constexpr double kWorkRadius = 1.06;

// The density sums sum_b m_b f(q) and sum_b m_b (d f + q f') at q = r inv_h (the iterations)
// or q = r / h (Exact: the converged h), over n terms; in units of sigma/h^d and
// -sigma/h^(d+1). The terms are computed by a vectorised loop into tf, td (room for n rounded up
// to whole lane blocks), then added in index order: terms beyond the support are exact zeros
// wherever they stand, so the sums do not depend on which candidates beyond it were included.
// With every mass equal (mu > 0), m is not read: the terms are mu f, the same bits as m_b f.
template <int D, class Profile, bool Exact>
SPHARK_INLINE void DensitySums(const Profile &profile, const double *r, const double *m, double mu,
                               size_t n, double h, double *tf, double *td, double *sum_f,
                               double *sum_dh) {
  const double inv_h = 1.0 / h;
  auto terms = [&](auto mass) SPHARK_INLINE_LAMBDA {
    for (size_t c = 0; c < n; c += kLanes) {
#pragma omp simd
      for (int l = 0; l < kLanes; ++l) {
        const double q = Exact ? r[c + l] / h : r[c + l] * inv_h;
        double f, df;
        profile.Blend(q, &f, &df);
        const double mb = mass(c + l);
        tf[c + l] = mb * f;
        td[c + l] = mb * (D * f + q * df);
      }
    }
  };
  if (mu > 0) terms([mu](size_t) SPHARK_INLINE_LAMBDA { return mu; });
  else terms([m](size_t c) SPHARK_INLINE_LAMBDA { return m[c]; });
  double sf = 0, sd = 0;
  for (size_t c = 0; c < n; ++c) {
    sf += tf[c];
    sd += td[c];
  }
  *sum_f = sf;
  *sum_dh = sd;
}
}  // namespace

// The candidates of particle a within `radius` from the tree of the last build, sorted by index,
// with their current distances (for an h that outgrew its list).
void Hydro::ListCandidates(PetscInt a, int thread, double radius) {
  ThreadWork &w = work_[thread];
  w.cand.clear();
  verlet_.ForEachNear(a, radius, d_max_, [&](PetscInt j) { w.cand.push_back(j); });
  std::sort(w.cand.begin(), w.cand.end());
  w.cand_r.resize(w.cand.size());
  ListDistances(box_, &xw_[3 * (size_t)a], xw_.data(), w.cand.data(), w.cand.size(), w.cand_r.data());
}

// Newton-Raphson with bisection fallback for h_a from h_guess (<= 0: the distance to the
// guess_k_-th nearest particle). Those beyond the support add exact zeros, so the result does
// not depend on how far the candidates reach as long as they cover the support: the iterations
// widen them whenever needed.
//   Stopping: with g' Lipschitz, Newton's error after a step s is at most (L / 2 g') s^2, so
// once |s| <= sqrt(1e-2 h_tol) h the step just taken leaves an error far below h_tol h: this
// saves the one more sum that waiting for |s| <= h_tol h costs. g' is Lipschitz when the
// kernel is C^1 up to its support edge (f and f' -> 0 at q = 1: the splines, Wendland); other
// kernels (top-hat, truncated Gaussian) stop at |s| <= h_tol h. Also stops when the bracket is
// below the tolerance.
template <int D, class Profile>
SPHARK_CLONES PetscErrorCode Hydro::SolveSmoothingLengthT(PetscInt a, int thread, double h_guess) {
  PetscFunctionBeginUser;
  ThreadWork &w = work_[thread];
  const Profile profile(kernel_);
  const double sigma = kernel_.sigma(), m_a = mass_[a];
  const double step_tol = smooth_edge_ ? std::sqrt(1e-2 * opts_.h_tol) : opts_.h_tol;
  auto pow_d = [](double x) { return D == 1 ? x : D == 2 ? x * x : x * x * x; };
  const double list_cover = verlet_.Coverage(a, disp_[a], d_max_);
  double cover = list_cover;  // every particle within this distance is a candidate
  bool widened = false;       // candidates from the tree (w.cand) instead of the list
  // The distances to the particles of the list, once.
  // (Into list_r_ for the passes after this one, in a full density pass.)
  const PetscInt *list = verlet_.begin(a);
  const size_t len = verlet_.end(a) - list;
  if (w.list_r.size() < len) w.list_r.resize(len);
  double *const list_r = store_list_r_ ? &list_r_[verlet_.offset(a)] : w.list_r.data();
  ListDistancesT<D>(box_, &xw_[3 * (size_t)a], xw_.data(), list, len, list_r);
  auto widen = [&](double radius) {
    ListCandidates(a, thread, radius);
    cover = radius;
    widened = true;
  };
  double h = h_guess;
  if (!(h > 0)) {
    // The guess_k_-th smallest distance (the particle itself counts, at 0), exact once it lies
    // within the covered radius.
    for (int pass = 0;; ++pass) {
      const size_t k = (size_t)guess_k_;
      const size_t nc = widened ? w.cand.size() : len;
      if (nc >= k) {
        const double *from = widened ? w.cand_r.data() : list_r;
        h = KthSmallest(from, nc, k, w.scratch);
        if (h < cover || (PetscInt)nc == n_) break;
      }
      PetscCheck(pass < 60, PETSC_COMM_SELF, PETSC_ERR_PLIB, "No k-NN guess for particle %" PetscInt_FMT, a);
      widen(2 * std::max(cover, 1e-6 * box_.len[0]));
    }
    if (!(h > 0)) h = 1e-6 * box_.len[0];
  } else {
    // The predecessor's h is a good guess where the density varies smoothly along the curve,
    // but where the curve crosses a jump into denser gas (a contact) it is far too large: its
    // support reaches beyond the list, and the iterations start far from the root. The count
    // within half of it (expected: the neighbour number over 2^d) tells; if it is over twice
    // that, h starts from the density that count implies (a few more Newton sums, but no
    // candidates from the tree). The count is of every particle
    // within the probe radius (the list covers it, or the tree supplies the candidates), so
    // the guess depends on Y alone.
    const double probe = 0.5 * h;
    if (!(probe * (1 + 1e-12) < cover)) widen(1.25 * probe);
    const double *from = widened ? w.cand_r.data() : list_r;
    const size_t nfrom = widened ? w.cand.size() : len;
    size_t inside = 0;
    for (size_t c = 0; c < nfrom; ++c) inside += from[c] < probe;
    const double expected = UnitBallVolume(D) * eta_d_ / (1 << D);
    if ((double)inside > 2 * expected) {
      const double ratio = (1 << D) * expected / (double)inside;  // (h / probe)^d
      h = probe * (D == 1 ? ratio : D == 2 ? std::sqrt(ratio) : CbrtInline(ratio));
    }
  }
  // The working set: candidates within work_radius (<= cover), with their distances and
  // masses side by side.
  double work_radius = 0;
  size_t work_n = 0;  // its size (w.work_r, w.work_m may be longer)
  const double mu = uniform_mass_;
  const bool uniform = mu > 0;  // every mass is mu: w.work_m is not filled
  auto select = [&](double radius) SPHARK_INLINE_LAMBDA {
    work_radius = radius;
    const double *from_r = widened ? w.cand_r.data() : list_r;
    const PetscInt *from = widened ? w.cand.data() : list;
    const size_t nfrom = widened ? w.cand.size() : len;
    if (w.work_r.size() < LanePadded(nfrom)) {  // grown, never shrunk: no clearing per call
      for (auto *v : {&w.work_r, &w.work_m, &w.term_f, &w.term_d}) v->resize(LanePadded(nfrom));
    }
    double *wr = w.work_r.data(), *wm = w.work_m.data();
    size_t m = 0;
    if (uniform) {  // the masses are not needed
      for (size_t c = 0; c < nfrom; ++c) {  // branch-free compaction
        wr[m] = from_r[c];
        m += from_r[c] < radius;
      }
    } else {
      for (size_t c = 0; c < nfrom; ++c) {
        wr[m] = from_r[c];
        wm[m] = mass_[from[c]];
        m += from_r[c] < radius;
      }
    }
    work_n = m;
    // The vectorised loop runs over whole lane blocks: far away and massless, exact zero terms.
    for (size_t c = m; c < LanePadded(m); ++c) {
      wr[c] = 1e300;
      wm[c] = 0.0;
    }
  };
  // The working set within a smaller radius: a subset of itself, in the same order (the same
  // set as select(radius) makes from the whole list).
  auto narrow = [&](double radius) SPHARK_INLINE_LAMBDA {
    work_radius = radius;
    double *wr = w.work_r.data(), *wm = w.work_m.data();
    size_t m = 0;
    if (uniform) {
      for (size_t c = 0; c < work_n; ++c) {
        const double r = wr[c];
        wr[m] = r;
        m += r < radius;
      }
    } else {
      for (size_t c = 0; c < work_n; ++c) {
        const double r = wr[c], mb = wm[c];
        wr[m] = r;
        wm[m] = mb;
        m += r < radius;
      }
    }
    work_n = m;
    for (size_t c = m; c < LanePadded(m); ++c) {
      wr[c] = 1e300;
      wm[c] = 0.0;
    }
  };
  // Makes the working set cover the support of h (q = r (1/h) < 1 implies r < h (1 + 1e-12)).
  auto cover_support = [&]() SPHARK_INLINE_LAMBDA {
    if (h * (1 + 1e-12) < work_radius) return;
    if (!(h * (1 + 1e-12) < cover)) widen(1.25 * h);
    select(std::min(cover, kWorkRadius * h));
  };
  select(std::min(cover, kWorkRadius * h));
  double lo = 0, hi = INFINITY;
  bool converged = false;
  int newton_steps = 0;   // consecutive Newton steps taken (no bisection in between)
  double last_step = 0;   // the last one's |h_new - h| / h
  for (PetscInt it = 0; it < opts_.h_max_iter && !converged; ++it) {
    cover_support();
    double sum_f, sum_dh;
    DensitySums<D, Profile, false>(profile, w.work_r.data(), w.work_m.data(), mu, work_n, h,
                                   w.term_f.data(), w.term_d.data(), &sum_f, &sum_dh);
    const double inv_h = 1.0 / h;
    const double ihd = pow_d(inv_h);
    const double rho = sigma * ihd * sum_f, drho = -sigma * ihd * inv_h * sum_dh;
    const double target = m_a * eta_d_ * ihd;  // m_a (eta/h)^d
    const double g = rho - target;
    // Newton on G(x) = x g(h) = rho(h) h^d - m_a eta^d in x = h^d, dG/dx = rho + h/d drho/dh
    // (= rho Omega): G is linear in x where rho does not vary with h, so this converges in
    // fewer steps than Newton on g(h), whose m_a eta^d / h^d term is strongly curved.
    const double dgdx = rho + h / D * drho;
    const double ratio = 1 - g / dgdx;  // x_new / x
    double hn = D == 1 ? h * ratio : D == 2 ? h * std::sqrt(ratio) : h * CbrtInline(ratio);
    const bool newton = dgdx > 0 && ratio > 0;
    // A Newton step small enough: converged (tested before the bracket: a step that rounds to
    // nothing would otherwise fail the "inside the bracket" test and become a bisection).
    const double step = std::fabs(hn - h) / h;
    // The contraction seen so far: |s_k| ~ K s_(k-1)^2 once Newton converges quadratically, so
    // the error left after this step is about K s_k^2 = s_k^3 / s_(k-1)^2.
    const bool contracting =
        smooth_edge_ && newton_steps > 0 && step < 1e-3 && step < 1e-2 * last_step;
    const bool small =
        step <= step_tol ||
        (contracting && step * step * step <= 1e-2 * opts_.h_tol * last_step * last_step);
    if (newton && small) {
      h = hn;
      converged = true;
      break;
    }
    if (g < 0) lo = std::max(lo, h);
    else hi = std::min(hi, h);
    if (!newton || !(hn > lo && hn < hi)) {
      if (std::isfinite(hi) && lo > 0) hn = 0.5 * (lo + hi);
      else if (std::isfinite(hi)) hn = 0.5 * hi;
      else hn = 2 * h;
      newton_steps = 0;
    } else {
      ++newton_steps;
      last_step = step;
      // Close to the root: the next iterates stay within a few steps of hn, so a working set
      // of radius (1 + 4 step) hn covers them (cover_support widens it if not) with fewer
      // terms beyond the support.
      const double radius = std::min(cover, (1 + 4 * step + 1e-9) * hn);
      if (step < 1e-2 && radius < work_radius * (1 - 1e-2)) narrow(radius);
    }
    converged = std::fabs(hn - h) <= opts_.h_tol * h || (hi - lo) <= opts_.h_tol * h;
    h = hn;
  }
  if (!converged) {
    w.failed = 1;
    w.failed_particle = a;
    PetscFunctionReturn(0);
  }
  // rho and Omega at the converged h (exact q = r / h).
  cover_support();
  double sum_f, sum_dh;
  DensitySums<D, Profile, true>(profile, w.work_r.data(), w.work_m.data(), mu, work_n, h,
                                w.term_f.data(), w.term_d.data(), &sum_f, &sum_dh);
  const double ihd = pow_d(1.0 / h);
  const double rho = sigma * ihd * sum_f, drho = -sigma * ihd / h * sum_dh;
  aux_.h[a] = h;
  aux_.rho[a] = rho;
  aux_.omega[a] = 1 + h / (D * rho) * drho;
  if (!(h < list_cover)) w.uncovered = true;  // the lists miss pairs of this h: rebuild them
  PetscFunctionReturn(0);
}

// (After the definition above: the clones of SPHARK_CLONES are made only for a definition seen
// before its address is taken.)
void Hydro::BindSmoothingLength() {
  const std::size_t index = &kernel_.shape() - detail::KernelTable().data();
  auto bind = [&]<int D, std::size_t... I>(std::integral_constant<int, D>, std::index_sequence<I...>) {
    (void)((index == I ? (solve_ = &Hydro::SolveSmoothingLengthT<D, ProfileFor<I, D>>, true) : false) || ...);
  };
  constexpr auto entries = std::make_index_sequence<kKernelTableSize>();
  switch (box_.dim) {
    case 1: bind(std::integral_constant<int, 1>(), entries); break;
    case 2: bind(std::integral_constant<int, 2>(), entries); break;
    default: bind(std::integral_constant<int, 3>(), entries); break;
  }
}

// Particles sorted along a Morton (Z-order) curve of their wrapped positions, ties by index:
// a strict total order, so the sorted order does not depend on where the sort starts. It starts
// from the last order (particles move little between calls): a sorted run kept in place, the
// few elements out of order sorted and merged in; one block per thread, the sorted blocks
// merged.
void Hydro::SpaceFillingOrder() {
  const int d = box_.dim;
  const bool par = n_ >= 4096;
  double lo[3] = {0, 0, 0}, scale[3] = {0, 0, 0};
  for (int k = 0; k < d; ++k) {
    double mn = INFINITY, mx = -INFINITY;
#pragma omp parallel for schedule(static) reduction(min : mn) reduction(max : mx) if (par)
    for (PetscInt a = 0; a < n_; ++a) {
      mn = std::min(mn, xw_[3 * (size_t)a + k]);
      mx = std::max(mx, xw_[3 * (size_t)a + k]);
    }
    lo[k] = mn;
    scale[k] = mx > mn ? 2097151.0 / (mx - mn) : 0.0;  // 21 bits per axis
  }
  auto spread = [](std::uint64_t v) {  // insert two zero bits between the bits of v
    v &= 0x1fffff;
    v = (v | v << 32) & 0x1f00000000ffffULL;
    v = (v | v << 16) & 0x1f0000ff0000ffULL;
    v = (v | v << 8) & 0x100f00f00f00f00fULL;
    v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
    v = (v | v << 2) & 0x1249249249249249ULL;
    return v;
  };
#pragma omp parallel for schedule(static) if (par)
  for (PetscInt a = 0; a < n_; ++a) {
    std::uint64_t key = 0;
    for (int k = 0; k < d; ++k)
      key |= spread((std::uint64_t)((xw_[3 * (size_t)a + k] - lo[k]) * scale[k])) << k;
    keys_[a] = key;
  }
  auto before = [&](PetscInt i, PetscInt j) {
    return keys_[i] != keys_[j] ? keys_[i] < keys_[j] : i < j;
  };
  // Each thread sorts one block of the last order, then the sorted blocks are merged: the order
  // being total, the result is the one sorted sequence whatever the blocks (and the thread
  // count), and the serial part is the O(N) merges only.
  const int nblocks = par ? std::max(1, omp_get_max_threads()) : 1;
  const PetscInt block = (n_ + nblocks - 1) / nblocks;
  // A block of the last order is nearly sorted, but a particle that crosses a coarse cell of the
  // curve jumps far along it. One pass keeps a sorted run in place: an element stays if it
  // follows the run's last and precedes its successor in the last order (so an element that
  // jumped ahead is set aside as well as one that jumped back); the others are set aside,
  // sorted, and merged into the run from the back. O(n) plus the sort of the few set aside.
  // (An insertion sort gave up on most calls for the moves the jumps cost, then sorted it all.)
  auto sort_block = [&](PetscInt begin, PetscInt end) {
    std::vector<PetscInt> aside;
    PetscInt kept = begin;  // the run is order_[begin, kept)
    for (PetscInt i = begin; i < end; ++i) {
      const PetscInt v = order_[i];
      if ((kept == begin || before(order_[kept - 1], v)) && (i + 1 == end || before(v, order_[i + 1])))
        order_[kept++] = v;
      else
        aside.push_back(v);
    }
    std::sort(aside.begin(), aside.end(), before);
    PetscInt i = kept - 1, out = end - 1;  // merge from the back: out >= i always
    for (PetscInt j = (PetscInt)aside.size() - 1; j >= 0; --out) {
      if (i >= begin && before(aside[j], order_[i])) order_[out] = order_[i--];
      else order_[out] = aside[j--];
    }
  };
#pragma omp parallel for schedule(static, 1) num_threads(nblocks) if (nblocks > 1)
  for (int b = 0; b < nblocks; ++b) sort_block(std::min(n_, b * block), std::min(n_, (b + 1) * block));
  for (int b = 1; b < nblocks; ++b)
    std::inplace_merge(order_.begin(), order_.begin() + std::min(n_, b * block),
                       order_.begin() + std::min(n_, (b + 1) * block), before);
}

}  // namespace sphark
