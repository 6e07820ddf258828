// The traversal of the SPH right-hand side (see include/sphark/hydro.hpp for the physics and
// src/physics/hydro_iact.hpp for the pair arithmetic):
//
//   1. wrap positions into the box (a copy; Y is never changed); keep the Verlet (1967) lists
//      of the last call if the skin criterion allows (include/sphark/verlet_list.hpp), else
//      rebuild them (k-d tree, radius (1 + skin) h);
//   2. density pass: per particle, h and rho by Newton-Raphson on
//        g(h) = sum_b m_b W(r_ab, h) - m_a (eta / h)^d = 0
//      (Price 2012, eqs. 10 and 26-29), with a bracketing fallback, over the particle's list;
//      the grad-h term Omega_a = 1 + h_a/(d rho_a) drho_a/dh_a;
//   3. from the lists, the "gather" (b with r_ab < h_a) and "scatter" (b with r_ab < h_b)
//      sets; pressures, sound speeds and the Balsara (1995) factors;
//   4. force pass: each particle's derivatives from both halves, one visit per pair in its list.
//
// Purity. The result must not depend on whether the lists were reused: every sum runs over a
// list sorted by particle index, and terms outside the kernel support are exact zeros, so any
// list that covers the support gives the same bits. The initial guesses for h depend on Y
// alone: particles are taken along a Morton curve of the current positions in chunks of 32;
// a chunk's first particle starts from the distance to its k-th nearest neighbour, the others
// from their predecessor's converged h. Every particle's result is accumulated by one thread in
// a fixed order: results do not depend on the number of threads either.
#include "sphark/hydro.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <type_traits>
#include <utility>

#include "kernels/kernel_fixed.hpp"
#include "physics/hydro_iact.hpp"

namespace sphark {

// Below this many particles the loops run on one thread: a parallel region costs more than it
// saves.
constexpr PetscInt kMinParallel = 4096;
// Particles per unit of work in the density pass (see DensityPass).
constexpr PetscInt kChunk = 32;
// List radius (1 + skin) h with skin at least this (also with -sph_neighbour_skin 0, which
// rebuilds at every call).
constexpr double kMinSkin = 0.15;
// The Newton iterations of the h solve sum over the candidates within this times the current
// iterate (widened when an iterate passes it): fewer kernel evaluations than the whole list.
constexpr double kWorkRadius = 1.06;

// PETSc log events (-log_view shows where F spends its time).
PetscLogEvent ev_tree, ev_verlet, ev_density, ev_lists, ev_force, ev_cfl;
PetscErrorCode RegisterLogEvents() {
  static bool done = false;
  PetscFunctionBeginUser;
  if (!done) {
    PetscClassId id;
    PetscCall(PetscClassIdRegister("SPH", &id));
    PetscCall(PetscLogEventRegister("SPHNeighbourTree", id, &ev_tree));
    PetscCall(PetscLogEventRegister("SPHVerletCheck", id, &ev_verlet));
    PetscCall(PetscLogEventRegister("SPHDensityHSolve", id, &ev_density));
    PetscCall(PetscLogEventRegister("SPHPairLists", id, &ev_lists));
    PetscCall(PetscLogEventRegister("SPHForces", id, &ev_force));
    PetscCall(PetscLogEventRegister("SPHCflLimit", id, &ev_cfl));
    done = true;
  }
  PetscFunctionReturn(0);
}

double DefaultEta(const Kernel &kernel) {
  // <q^2> of the normalised profile by Simpson's rule; sigma_kernel^2 = <r^2>/d for H = 1.
  const int d = kernel.dim(), m = 20000;
  auto moment = [&](int power) {
    double s = 0;
    for (int i = 0; i <= m; ++i) {
      const double q = (double)i / m;
      double f, df;
      kernel.profile(q, &f, &df);
      const double w = (i == 0 || i == m) ? 1 : (i % 2 ? 4 : 2);
      s += w * std::pow(q, d - 1 + power) * f;
    }
    return s;
  };
  const double q2 = moment(2) / moment(0);
  const double ratio = 1.0 / (2.0 * std::sqrt(q2 / d));  // H / h of Dehnen & Aly (2012)
  return 1.2348 * ratio;
}

PetscErrorCode Hydro::Setup(const HydroOptions &opts, const Box &box,
                            const std::vector<double> &mass, const StateLayout &layout) {
  PetscFunctionBeginUser;
  opts_ = opts;
  box_ = box;
  layout_ = layout;
  mass_ = mass;
  n_ = (PetscInt)mass.size();
  PetscCheck(n_ >= 2, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "SPH needs at least 2 particles; got %" PetscInt_FMT, n_);
  PetscCall(RegisterLogEvents());
  PetscCall(Kernel::Create(opts.kernel, box.dim, &kernel_));
  BindKernelPasses();
  eta_ = opts.eta > 0 ? opts.eta : DefaultEta(kernel_);
  eta_d_ = std::pow(eta_, box.dim);
  {
    double f, df;  // C^1 at the support edge? (see SolveSmoothingLengthT)
    kernel_.profile(1 - 1e-6, &f, &df);
    smooth_edge_ = std::fabs(f) < 1e-9 && std::fabs(df) < 1e-4;
  }
  const double expected = UnitBallVolume(box.dim) * std::pow(eta_, box.dim);
  guess_k_ = std::min<PetscInt>(n_, std::max<PetscInt>(2, (PetscInt)std::lround(expected)));
  xw_.assign(3 * (size_t)n_, 0.0);
  xraw_.assign(3 * (size_t)n_, 0.0);
  for (auto *v : {&aux_.h, &aux_.rho, &aux_.omega, &aux_.pressure, &aux_.sound_speed,
                  &aux_.v_sig, &pfac_, &energy_, &inv_h_, &dwscale_})
    v->assign(n_, 0.0);
  balsara_.assign(n_, 1.0);
  count_.assign(n_, 0);
  fill_.assign(n_, 0);
  order_.resize(n_);
  std::iota(order_.begin(), order_.end(), 0);
  keys_.assign(n_, 0);
  rhs_state_.assign((size_t)n_ * layout.bs, 0.0);
  rhs_state_valid_ = false;
  verlet_.Invalidate();
  h_valid_ = false;
  radius_.assign(n_, 0.0);
  gather_.offset.assign(n_ + 1, 0);
  scatter_.offset.assign(n_ + 1, 0);
  work_.resize(omp_get_max_threads());
  PetscFunctionReturn(0);
}

// Squared minimum-image distance of two wrapped positions: Box::distance2 for a compile-time
// dimension (the same operations in the same order).
template <int D>
inline double Distance2(const Box &box, const double *a, const double *b) {
  double s = 0;
  for (int k = 0; k < D; ++k) {
    const double d = box.delta(k, a[k], b[k]);
    s += d * d;
  }
  return s;
}

// The candidates of particle a with their current distances, sorted by index: its Verlet list,
// or (radius > 0, rare) every particle within `radius` found through the tree of the last build.
void Hydro::ListCandidates(PetscInt a, int thread, double radius, double d_max) {
  ThreadWork &w = work_[thread];
  const double *xa = &xw_[3 * (size_t)a];
  w.cand.clear();
  if (radius > 0) {
    verlet_.ForEachNear(a, radius, d_max, [&](PetscInt j) { w.cand.push_back(j); });
    std::sort(w.cand.begin(), w.cand.end());
  } else {
    w.cand.assign(verlet_.begin(a), verlet_.end(a));
  }
  w.cand_r.resize(w.cand.size());
  for (size_t c = 0; c < w.cand.size(); ++c)
    w.cand_r[c] = std::sqrt(box_.distance2(xa, &xw_[3 * (size_t)w.cand[c]]));
}

PetscErrorCode Hydro::SolveSmoothingLength(PetscInt a, int thread, double h_guess, double d_max) {
  return (this->*solve_)(a, thread, h_guess, d_max);
}

// solve_ and force_ for the dimension and the kernel's table entry: the profile with its
// coefficients as constants (FixedProfile), or Kernel::profile for the Gaussian.
void Hydro::BindKernelPasses() {
  const std::size_t index = &kernel_.shape() - detail::KernelTable().data();
  auto bind = [&]<int D, std::size_t... I>(std::integral_constant<int, D>,
                                           std::index_sequence<I...>) {
    (void)((index == I ? (solve_ = &Hydro::SolveSmoothingLengthT<D, ProfileFor<I, D>>,
                          force_ = &Hydro::ForcePassT<D, ProfileFor<I, D>>, true)
                       : false) ||
           ...);
  };
  constexpr auto entries = std::make_index_sequence<kKernelTableSize>();
  switch (box_.dim) {
    case 1: bind(std::integral_constant<int, 1>(), entries); break;
    case 2: bind(std::integral_constant<int, 2>(), entries); break;
    default: bind(std::integral_constant<int, 3>(), entries); break;
  }
}

// Newton-Raphson with bisection fallback for h_a from h_guess (<= 0: the distance to the
// guess_k_-th nearest particle). Every sum runs over the candidates in index order; those
// beyond the support add exact zeros, so the result does not depend on how far the candidates
// reach as long as they cover the support: the iterations widen them whenever needed.
//   Stopping: with g' Lipschitz, Newton's error after a step s is at most (L / 2 g') s^2, so
// once |s| <= sqrt(1e-2 h_tol) h the step just taken leaves an error far below h_tol h: this
// saves the one more sum that waiting for |s| <= h_tol h costs. g' is Lipschitz when the
// kernel is C^1 up to its support edge (f and f' -> 0 at q = 1: the splines, Wendland); other
// kernels (top-hat, truncated Gaussian) stop at |s| <= h_tol h. Also stops when the bracket is
// below the tolerance.
template <int D, class Profile>
PetscErrorCode Hydro::SolveSmoothingLengthT(PetscInt a, int thread, double h_guess, double d_max) {
  PetscFunctionBeginUser;
  ThreadWork &w = work_[thread];
  const Profile profile(kernel_);
  const double *xa = &xw_[3 * (size_t)a];
  const double sigma = kernel_.sigma(), m_a = mass_[a];
  const double step_tol = smooth_edge_ ? std::sqrt(1e-2 * opts_.h_tol) : opts_.h_tol;
  auto pow_d = [](double x) { return D == 1 ? x : D == 2 ? x * x : x * x * x; };
  const double list_cover = verlet_.Coverage(a, d_max);
  double cover = list_cover;  // every particle within this distance is a candidate
  bool widened = false;       // candidates from the tree (w.cand) instead of the list
  auto widen = [&](double radius) {
    ListCandidates(a, thread, radius, d_max);
    cover = radius;
    widened = true;
  };
  double h = h_guess;
  if (!(h > 0)) {
    // The guess_k_-th smallest distance (the particle itself counts, at 0), exact once it lies
    // within the covered radius.
    ListCandidates(a, thread, 0, d_max);
    for (int pass = 0;; ++pass) {
      const size_t k = (size_t)guess_k_;
      if (w.cand.size() >= k) {
        w.scratch.assign(w.cand_r.begin(), w.cand_r.end());
        std::nth_element(w.scratch.begin(), w.scratch.begin() + (k - 1), w.scratch.end());
        h = w.scratch[k - 1];
        if (h < cover || (PetscInt)w.cand.size() == n_) break;
      }
      PetscCheck(pass < 60, PETSC_COMM_SELF, PETSC_ERR_PLIB, "No k-NN guess for particle %" PetscInt_FMT, a);
      widen(2 * std::max(cover, 1e-6 * box_.len[0]));
    }
    if (!(h > 0)) h = 1e-6 * box_.len[0];
  }
  // The distances to the particles of the list, once: the working sets and the gather flags
  // come from them.
  const PetscInt *list = verlet_.begin(a);
  const size_t len = verlet_.end(a) - list;
  w.list_r.resize(len);
  double *list_r = w.list_r.data();
  for (size_t i = 0; i < len; ++i)
    list_r[i] = std::sqrt(Distance2<D>(box_, xa, &xw_[3 * (size_t)list[i]]));
  // The working set: candidates within work_radius (<= cover), in index order, with their
  // distances and masses side by side.
  double work_radius = 0;
  size_t work_n = 0;  // its size (w.work_r, w.work_m may be longer)
  auto select = [&](double radius) {
    work_radius = radius;
    const std::vector<double> &from_r = widened ? w.cand_r : w.list_r;
    const PetscInt *from = widened ? w.cand.data() : list;
    if (w.work_r.size() < from_r.size()) {  // grown, never shrunk: no clearing per call
      w.work_r.resize(from_r.size());
      w.work_m.resize(from_r.size());
    }
    work_n = 0;
    for (size_t c = 0; c < from_r.size(); ++c)
      if (from_r[c] < radius) {
        w.work_r[work_n] = from_r[c];
        w.work_m[work_n++] = mass_[from[c]];
      }
  };
  // Makes the working set cover the support of h (q = r (1/h) < 1 implies r < h (1 + 1e-12)).
  auto cover_support = [&]() {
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
    double sum_f = 0, sum_dh = 0;
    const double inv_h = 1.0 / h;
    const size_t nw = work_n;
    const double *wr = w.work_r.data(), *wm = w.work_m.data();
    for (size_t c = 0; c < nw; ++c) iact::DensityTermsFast<D>(profile, wr[c], inv_h, wm[c], &sum_f, &sum_dh);
    const double ihd = pow_d(inv_h);
    const double rho = sigma * ihd * sum_f, drho = -sigma * ihd * inv_h * sum_dh;
    const double target = m_a * eta_d_ * ihd;  // m_a (eta/h)^d
    const double g = rho - target;
    // Newton on G(x) = x g(h) = rho(h) h^d - m_a eta^d in x = h^d, dG/dx = rho + h/d drho/dh
    // (= rho Omega): G is linear in x where rho does not vary with h, so this converges in
    // fewer steps than Newton on g(h), whose m_a eta^d / h^d term is strongly curved.
    const double dgdx = rho + h / D * drho;
    const double ratio = 1 - g / dgdx;  // x_new / x
    double hn = D == 1 ? h * ratio : D == 2 ? h * std::sqrt(ratio) : h * std::cbrt(ratio);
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
      if (step < 1e-2 && radius < work_radius * (1 - 1e-2)) select(radius);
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
  double sum_f = 0, sum_dh = 0;
  for (size_t c = 0; c < work_n; ++c)
    iact::DensityTerms<D>(profile, w.work_r[c], h, w.work_m[c], &sum_f, &sum_dh);
  const double ihd = pow_d(1.0 / h);
  const double rho = sigma * ihd * sum_f, drho = -sigma * ihd / h * sum_dh;
  aux_.h[a] = h;
  aux_.rho[a] = rho;
  aux_.omega[a] = 1 + h / (D * rho) * drho;
  if (!(h < list_cover)) w.uncovered = true;  // the lists miss pairs of this h: rebuild them
  // Gather flags of the list entries (r_ab < h_a), the distances of AssembleNeighbourLists.
  std::uint8_t *gather = &gather_flag_[verlet_.offset(a)];
  for (size_t i = 0; i < len; ++i) gather[i] = list_r[i] < h;
  PetscFunctionReturn(0);
}

// Particles sorted along a Morton (Z-order) curve of their wrapped positions, ties by index:
// a strict total order, so the sorted order does not depend on where the sort starts. It starts
// from the last call's order (particles move little between calls): insertion sort, O(N) for a
// nearly sorted sequence, falling back to std::sort if that takes too many moves.
void Hydro::SpaceFillingOrder() {
  const int d = box_.dim;
  const bool par = n_ >= kMinParallel;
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
  const std::int64_t budget = 8 * (std::int64_t)n_ + 1024;
  std::int64_t moves = 0;
  for (PetscInt i = 1; i < n_ && moves <= budget; ++i) {
    const PetscInt v = order_[i];
    PetscInt j = i;
    for (; j > 0 && before(v, order_[j - 1]); --j) order_[j] = order_[j - 1];
    order_[j] = v;
    moves += i - j;
  }
  if (moves > budget) std::sort(order_.begin(), order_.end(), before);
}

// New Verlet lists at the current (wrapped) positions, radius (1 + skin) h with h from the last
// call (have_h) or, lacking it, the distance to the guess_k_-th nearest neighbour. The radii
// only set the cost: any lists give the same F.
PetscErrorCode Hydro::RebuildNeighbours(bool have_h) {
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(ev_tree, 0, 0, 0, 0));
  const double factor = 1 + std::max(opts_.neighbour_skin, kMinSkin);
  PetscCall(verlet_.BuildTree(xw_.data(), xraw_.data(), n_, box_));
  if (have_h) {
#pragma omp parallel for schedule(static) if (n_ >= kMinParallel)
    for (PetscInt a = 0; a < n_; ++a) radius_[a] = factor * aux_.h[a];
  } else {
    int failed = 0;
#pragma omp parallel if (n_ >= kMinParallel) reduction(max : failed)
    {
      ThreadWork &w = work_[omp_get_thread_num()];
      w.knn_index.resize(guess_k_);
      w.knn_r2.resize(guess_k_);
#pragma omp for schedule(dynamic, 64)
      for (PetscInt a = 0; a < n_; ++a) {
        if (verlet_.tree().KNearest(&xw_[3 * (size_t)a], guess_k_, w.knn_index.data(), w.knn_r2.data(), w.scratch)) failed = 1;
        const double r = std::sqrt(w.knn_r2[guess_k_ - 1]);
        radius_[a] = factor * (r > 0 ? r : 1e-6 * box_.len[0]);
      }
    }
    PetscCheck(!failed, PETSC_COMM_SELF, PETSC_ERR_LIB, "The k-nearest-neighbour search failed");
  }
  PetscCall(verlet_.BuildLists(radius_.data()));
  PetscCall(PetscLogEventEnd(ev_tree, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

PetscErrorCode Hydro::DensityPass(const double *y) {
  PetscFunctionBeginUser;
  rhs_state_valid_ = false;  // the work arrays are about to describe another state
  ++geometry_count_;
  const int d = box_.dim, bs = layout_.bs;
  const bool par = n_ >= kMinParallel;
  // Wrapped copies of the positions; Y itself is never changed.
  int bad = 0;
#pragma omp parallel for schedule(static) if (par) reduction(max : bad)
  for (PetscInt a = 0; a < n_; ++a)
    for (int k = 0; k < d; ++k) {
      const double x = y[(size_t)a * bs + layout_.r + k];
      if (!std::isfinite(x)) bad = 1;
      xraw_[3 * (size_t)a + k] = x;
      xw_[3 * (size_t)a + k] = box_.wrap(k, x);
    }
  if (bad)
    for (PetscInt a = 0; a < n_; ++a)
      for (int k = 0; k < d; ++k)
        PetscCheck(std::isfinite(y[(size_t)a * bs + layout_.r + k]), PETSC_COMM_SELF, PETSC_ERR_FP,
                   "Particle %" PetscInt_FMT " has a non-finite position: the integration has "
                   "gone unstable (lower -sph_cfl or -ts_rtol)",
                   a);
  const int nthreads = omp_get_max_threads();
  if ((int)work_.size() < nthreads) work_.resize(nthreads);
  // Skin criterion: keep the lists while every h of the last call is still covered after the
  // largest displacement since the build (a guess about this call's h: if one outgrows its list,
  // the solve below widens its candidates and the lists are rebuilt after it).
  PetscCall(PetscLogEventBegin(ev_verlet, 0, 0, 0, 0));
  double d_max = 0;
  bool rebuild = !verlet_.built() || !h_valid_ || !(opts_.neighbour_skin > 0);
  if (!rebuild) {
    d_max = verlet_.MaxDisplacement(xraw_.data());
    int outgrown = 0;
#pragma omp parallel for schedule(static) if (par) reduction(max : outgrown)
    for (PetscInt a = 0; a < n_; ++a)
      if (!(aux_.h[a] < verlet_.Coverage(a, d_max))) outgrown = 1;
    rebuild = outgrown;
  }
  PetscCall(PetscLogEventEnd(ev_verlet, 0, 0, 0, 0));
  if (rebuild) {
    PetscCall(RebuildNeighbours(h_valid_));
    d_max = 0;
  }
  h_valid_ = false;
  PetscCall(PetscLogEventBegin(ev_tree, 0, 0, 0, 0));
  SpaceFillingOrder();
  PetscCall(PetscLogEventEnd(ev_tree, 0, 0, 0, 0));
  PetscCall(PetscLogEventBegin(ev_density, 0, 0, 0, 0));
  for (ThreadWork &w : work_) {
    w.failed = 0;
    w.uncovered = false;
  }
  const bool summation = opts_.density == DensityMethod::kSummation;
  if (summation) gather_flag_.resize(verlet_.entries());
#pragma omp parallel if (par)
  {
    const int t = omp_get_thread_num();
    ThreadWork &w = work_[t];
    // Chunks of consecutive particles along the space-filling curve: the first particle of a
    // chunk starts its h from the k-NN guess, the others from their predecessor's converged h.
    // Chunks, not threads, define the guesses, so results do not depend on the thread count.
    const PetscInt nchunks = (n_ + kChunk - 1) / kChunk;
#pragma omp for schedule(dynamic, 1)
    for (PetscInt chunk = 0; chunk < nchunks; ++chunk) {
      double h_prev = 0;
      for (PetscInt i = chunk * kChunk; i < std::min(n_, (chunk + 1) * kChunk); ++i) {
        const PetscInt a = order_[i];
        if (summation) {
          if (SolveSmoothingLength(a, t, h_prev, d_max)) w.failed = 2;
          h_prev = w.failed ? 0 : aux_.h[a];
        } else {
          // Continuity: rho from Y, h = eta (m/rho)^(1/d), no grad-h term.
          const double rho = y[(size_t)a * layout_.bs + layout_.rho];
          const double h = eta_ * std::pow(mass_[a] / rho, 1.0 / d);
          aux_.rho[a] = rho;
          aux_.h[a] = h;
          aux_.omega[a] = 1;
          if (!(rho > 0) || !std::isfinite(h)) {
            w.failed = 3;
            w.failed_particle = a;
          } else if (!(h < verlet_.Coverage(a, d_max))) {
            w.uncovered = true;
          }
        }
      }
    }
  }
  bool uncovered = false;
  for (const ThreadWork &w : work_) {
    PetscCheck(w.failed != 1, PETSC_COMM_SELF, PETSC_ERR_NOT_CONVERGED,
               "No smoothing length for %s", DiagnoseSmoothingLength(w.failed_particle).c_str());
    PetscCheck(w.failed != 2, PETSC_COMM_SELF, PETSC_ERR_LIB, "The neighbour search failed");
    PetscCheck(w.failed != 3, PETSC_COMM_SELF, PETSC_ERR_FP,
               "Particle %" PetscInt_FMT " has density %g: the integration has gone unstable",
               w.failed_particle, aux_.rho[w.failed_particle]);
    uncovered = uncovered || w.uncovered;
  }
  h_valid_ = true;
  PetscCall(PetscLogEventEnd(ev_density, 0, 0, 0, 0));
  // Some h outgrew its list: the gather and scatter sets need lists built for the new h.
  if (uncovered) {
    PetscCall(RebuildNeighbours(true));
    d_max = 0;
  }
  PetscCall(PetscLogEventBegin(ev_lists, 0, 0, 0, 0));
  AssembleNeighbourLists(summation && !uncovered);
  PetscCall(PetscLogEventEnd(ev_lists, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

// Gather and scatter lists from the Verlet lists: flag each entry (1: r_ab < h_a, 2: r_ab < h_b),
// count, then fill both CSR structures. The Verlet lists are sorted by index, so are these.
// With gather_flags_set (the h solve of this call flagged r_ab < h_a on the current lists), the
// scatter flag of an entry is the gather flag of its partner (r_ab < h_b, the same distance
// bit for bit: Box::distance2 is symmetric); otherwise the distances are computed here.
void Hydro::AssembleNeighbourLists(bool gather_flags_set) {
  const bool par = n_ >= kMinParallel;
  flags_.resize(verlet_.entries());
  if (gather_flags_set) {
    const std::uint8_t *gather = gather_flag_.data();
#pragma omp parallel for schedule(dynamic, 256) if (par)
    for (PetscInt a = 0; a < n_; ++a) {
      const PetscInt begin = verlet_.offset(a), end = verlet_.offset(a + 1);
      PetscInt ng = 0, ns = 0;
      for (PetscInt e = begin; e < end; ++e) {
        const int g = gather[e], s = gather[verlet_.partner(e)];
        flags_[e] = (std::uint8_t)(g | s << 1);
        ng += g;
        ns += s;
      }
      count_[a] = ng;
      fill_[a] = ns;
    }
  } else {
#pragma omp parallel for schedule(dynamic, 256) if (par)
    for (PetscInt a = 0; a < n_; ++a) {
      const double *xa = &xw_[3 * (size_t)a];
      const double h_a = aux_.h[a];
      const PetscInt *list = verlet_.begin(a), len = verlet_.end(a) - list;
      std::uint8_t *flag = &flags_[verlet_.offset(a)];
      PetscInt ng = 0, ns = 0;
      for (PetscInt i = 0; i < len; ++i) {
        const PetscInt b = list[i];
        const double r = std::sqrt(box_.distance2(xa, &xw_[3 * (size_t)b]));
        const int g = r < h_a, s = r < aux_.h[b];
        flag[i] = (std::uint8_t)(g | s << 1);
        ng += g;
        ns += s;
      }
      count_[a] = ng;
      fill_[a] = ns;
    }
  }
  std::vector<PetscInt> &off = gather_.offset, &soff = scatter_.offset;
  off[0] = soff[0] = 0;
  for (PetscInt a = 0; a < n_; ++a) {
    off[a + 1] = off[a] + count_[a];
    soff[a + 1] = soff[a] + fill_[a];
  }
  gather_.index.resize(off[n_]);
  scatter_.index.resize(soff[n_]);
#pragma omp parallel for schedule(dynamic, 256) if (par)
  for (PetscInt a = 0; a < n_; ++a) {
    const PetscInt *list = verlet_.begin(a), len = verlet_.end(a) - list;
    const std::uint8_t *flag = &flags_[verlet_.offset(a)];
    PetscInt *g = &gather_.index[off[a]], *s = &scatter_.index[soff[a]];
    for (PetscInt i = 0; i < len; ++i) {
      if (flag[i] & 1) *g++ = list[i];
      if (flag[i] & 2) *s++ = list[i];
    }
  }
}
// Equation of state, pressure factors and the Balsara switch.
void Hydro::ParticleState(const double *y) {
  const int d = box_.dim, bs = layout_.bs;
  const bool ideal = opts_.eos == EquationOfState::kIdealGas;
  const bool balsara = opts_.av_switch == ViscositySwitch::kBalsara;
#pragma omp parallel for schedule(static) if (n_ >= kMinParallel)
  for (PetscInt a = 0; a < n_; ++a) {
    const double rho = aux_.rho[a];
    double p, c;
    if (ideal) {
      const double e = y[(size_t)a * bs + layout_.e];
      energy_[a] = e;
      p = (opts_.gamma - 1) * rho * e;
      c = std::sqrt(opts_.gamma * p / rho);
    } else {
      energy_[a] = 0;
      p = opts_.cs * opts_.cs * rho;
      c = opts_.cs;
    }
    aux_.pressure[a] = p;
    aux_.sound_speed[a] = c;
    const double ih = 1.0 / aux_.h[a];
    inv_h_[a] = ih;
    dwscale_[a] = kernel_.sigma() * std::pow(ih, d + 1);
    pfac_[a] = p / (aux_.omega[a] * rho * rho);
    if (!balsara) continue;
    // Balsara (1995) factor |div v| / (|div v| + |curl v| + 1e-4 c/h) from the gather list.
    const double *xa = &xw_[3 * (size_t)a];
    const double *va = &y[(size_t)a * bs + layout_.v];
    double div = 0, curl[3] = {0, 0, 0};
    for (PetscInt i = gather_.offset[a]; i < gather_.offset[a + 1]; ++i) {
      const PetscInt b = gather_.index[i];
      if (b == a) continue;
      double dx[3] = {0, 0, 0}, dv[3] = {0, 0, 0}, r2 = 0;
      for (int k = 0; k < d; ++k) {
        dx[k] = box_.delta(k, xa[k], xw_[3 * (size_t)b + k]);
        dv[k] = va[k] - y[(size_t)b * bs + layout_.v + k];
        r2 += dx[k] * dx[k];
      }
      const double r = std::sqrt(r2);
      if (!(r > 0)) continue;
      const double f = mass_[b] * kernel_.dWdr(r, aux_.h[a]) / r;  // grad W = dx f / m_b
      div -= f * (dv[0] * dx[0] + dv[1] * dx[1] + dv[2] * dx[2]);
      curl[0] -= f * (dv[1] * dx[2] - dv[2] * dx[1]);
      curl[1] -= f * (dv[2] * dx[0] - dv[0] * dx[2]);
      curl[2] -= f * (dv[0] * dx[1] - dv[1] * dx[0]);
    }
    const double adiv = std::fabs(div) / rho;
    const double acurl = std::sqrt(curl[0] * curl[0] + curl[1] * curl[1] + curl[2] * curl[2]) / rho;
    balsara_[a] = adiv / (adiv + acurl + 1e-4 * c / aux_.h[a]);
  }
}

// Both halves of every pair in one visit of the Verlet list of a: the gather half (kernel at h_a,
// pressure of a) where r_ab < h_a, the scatter half (kernel at h_b, pressure of b) where
// r_ab < h_b; dW/dr is exactly 0 outside each support, so one expression serves all pairs.
// dW/dr(r, h) = dwscale_ f'(r / h) with dwscale_ = sigma / h^(d+1) and 1/h kept per particle.
template <int D, class Profile>
void Hydro::ForcePassT(const double *y, double *f) {
  const int bs = layout_.bs;
  const bool energy = layout_.HasEnergy(), continuity = layout_.HasDensity();
  const bool conduction = energy && opts_.ac_alpha > 0;
  const double alpha = opts_.av_alpha, beta = opts_.av_beta, alpha_u = opts_.ac_alpha;
  const double *xw = xw_.data(), *rho = aux_.rho.data(), *cs = aux_.sound_speed.data();
  const double *inv_h = inv_h_.data(), *dwscale = dwscale_.data(), *pfac = pfac_.data();
  const double *bal = balsara_.data(), *mass = mass_.data(), *p = aux_.pressure.data();
  const double *e = energy_.data();
  const Box box = box_;
  const Profile profile(kernel_);
#pragma omp parallel for schedule(dynamic, 64) if (n_ >= kMinParallel)
  for (PetscInt a = 0; a < n_; ++a) {
    const double *xa = &xw[3 * (size_t)a];
    const double *va = &y[(size_t)a * bs + layout_.v];
    const double rho_a = rho[a], c_a = cs[a], ih_a = inv_h[a], ks_a = dwscale[a];
    const double pfac_a = pfac[a], bal_a = bal[a], p_a = p[a], e_a = e[a];
    double acc[3] = {0, 0, 0}, dedt = 0, drhodt = 0, v_sig = 2 * c_a;
    const PetscInt *list = verlet_.begin(a), len = verlet_.end(a) - list;
    const std::uint8_t *flag = &flags_[verlet_.offset(a)];
    for (PetscInt i = 0; i < len; ++i) {
      const PetscInt b = list[i];
      if (!flag[i] || b == a) continue;
      const double *vb = &y[(size_t)b * bs + layout_.v];
      double dx[3], r2 = 0, vr = 0;
      for (int k = 0; k < D; ++k) {
        dx[k] = box.delta(k, xa[k], xw[3 * (size_t)b + k]);
        r2 += dx[k] * dx[k];
        vr += (va[k] - vb[k]) * dx[k];
      }
      if (!(r2 > 0)) continue;
      const double r = std::sqrt(r2), inv_r = 1.0 / r;
      double w, df_a, df_b;
      profile(r * ih_a, &w, &df_a);
      profile(r * inv_h[b], &w, &df_b);
      const double dw_a = ks_a * df_a, dw_b = dwscale[b] * df_b;
      const double g_a = dw_a * inv_r, g_b = dw_b * inv_r;  // grad_a W = dx * g
      const double m_b = mass[b], w_ab = vr * inv_r;
      const double inv_rho_ab = 2.0 / (rho_a + rho[b]);
      // Viscosity (Monaghan 1997) with the averaged kernel gradient (g_a + g_b) / 2.
      const double v_sig_ab = iact::SignalVelocity(beta, c_a, cs[b], w_ab);
      const double pi =
          iact::ViscosityPi(alpha * 0.5 * (bal_a + bal[b]), v_sig_ab, w_ab, inv_rho_ab);
      // Pressure (Price 2012, eq. 35) and viscosity.
      const double coef = -m_b * (pfac_a * g_a + pfac[b] * g_b) - 0.5 * m_b * pi * (g_a + g_b);
      for (int k = 0; k < D; ++k) acc[k] += coef * dx[k];
      // Work of the pressure on a (eq. 38, gather half only) and of the viscosity.
      const double vgrad_a = vr * g_a;
      dedt += pfac_a * m_b * vgrad_a + 0.25 * m_b * pi * vr * (g_a + g_b);
      drhodt += m_b * vgrad_a;
      // Conductivity (Price 2008) with the averaged kernel gradient.
      if (conduction)
        dedt += 0.5 * m_b * (dw_a + dw_b) *
                iact::ConductivityFlux(alpha_u, p_a, p[b], e_a, e[b], inv_rho_ab);
      v_sig = std::max(v_sig, v_sig_ab);
    }
    double *fa = &f[(size_t)a * bs];
    for (int k = 0; k < D; ++k) {
      fa[layout_.r + k] = va[k];
      fa[layout_.v + k] = acc[k];
    }
    if (continuity) fa[layout_.rho] = drhodt;
    if (energy) fa[layout_.e] = dedt;
    aux_.v_sig[a] = v_sig;
  }
}

void Hydro::ForcePass(const double *y, double *f) {
  (this->*force_)(y, f);
}

PetscErrorCode Hydro::Auxiliaries(const double *y, HydroAuxiliaries *aux) {
  PetscFunctionBeginUser;
  PetscCall(DensityPass(y));
  ParticleState(y);
  if (aux) *aux = aux_;
  PetscFunctionReturn(0);
}

PetscErrorCode Hydro::Rhs(const double *y, double *f) {
  PetscFunctionBeginUser;
  ++rhs_calls_;
  PetscCall(DensityPass(y));
  ParticleState(y);
  for (PetscInt a = 0; a < n_; ++a)
    PetscCheck(aux_.pressure[a] >= 0 && std::isfinite(aux_.pressure[a]), PETSC_COMM_SELF,
               PETSC_ERR_FP,
               "Particle %" PetscInt_FMT " has pressure %g (internal energy %g): the integration "
               "has gone unstable or the input is bad",
               a, aux_.pressure[a], energy_[a]);
  PetscCall(PetscLogEventBegin(ev_force, 0, 0, 0, 0));
  if (opts_.static_medium) {  // no hydrodynamic forces: every derivative is zero
    std::fill(f, f + (size_t)n_ * layout_.bs, 0.0);
    for (PetscInt a = 0; a < n_; ++a) aux_.v_sig[a] = 2 * aux_.sound_speed[a];
  } else {
    ForcePass(y, f);
  }
  PetscCall(PetscLogEventEnd(ev_force, 0, 0, 0, 0));
  // Remember the state: a CFL query at the same Y reuses h and v_sig (bit-identical inputs give
  // bit-identical results, so this changes nothing but the cost).
  std::copy(y, y + (size_t)n_ * layout_.bs, rhs_state_.begin());
  rhs_state_valid_ = true;
  PetscFunctionReturn(0);
}

PetscErrorCode Hydro::CflTimeStep(const double *y, double *dt) {
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(ev_cfl, 0, 0, 0, 0));
  const int d = box_.dim, bs = layout_.bs;
  double dt_min = INFINITY;
  if (rhs_state_valid_ && std::equal(y, y + (size_t)n_ * bs, rhs_state_.begin())) {
    // F was just evaluated at this Y: its force pass has every v_sig already.
    for (PetscInt a = 0; a < n_; ++a) dt_min = std::min(dt_min, opts_.cfl * aux_.h[a] / aux_.v_sig[a]);
    *dt = dt_min;
    PetscCall(PetscLogEventEnd(ev_cfl, 0, 0, 0, 0));
    PetscFunctionReturn(0);
  }
  PetscCall(DensityPass(y));
  ParticleState(y);
#pragma omp parallel for schedule(static) reduction(min : dt_min) if (n_ >= kMinParallel)
  for (PetscInt a = 0; a < n_; ++a) {
    const double c_a = aux_.sound_speed[a];
    double v_sig = 2 * c_a;
    auto pair = [&](PetscInt b) {
      double r2 = 0, vr = 0;
      for (int k = 0; k < d; ++k) {
        const double dx = box_.delta(k, xw_[3 * (size_t)a + k], xw_[3 * (size_t)b + k]);
        r2 += dx * dx;
        vr += (y[(size_t)a * bs + layout_.v + k] - y[(size_t)b * bs + layout_.v + k]) * dx;
      }
      if (r2 > 0)
        v_sig = std::max(v_sig, iact::SignalVelocity(opts_.av_beta, c_a, aux_.sound_speed[b],
                                                     vr / std::sqrt(r2)));
    };
    for (PetscInt i = gather_.offset[a]; i < gather_.offset[a + 1]; ++i) pair(gather_.index[i]);
    for (PetscInt i = scatter_.offset[a]; i < scatter_.offset[a + 1]; ++i) pair(scatter_.index[i]);
    aux_.v_sig[a] = v_sig;
    dt_min = std::min(dt_min, opts_.cfl * aux_.h[a] / v_sig);
  }
  *dt = dt_min;
  PetscCall(PetscLogEventEnd(ev_cfl, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

}  // namespace sphark
