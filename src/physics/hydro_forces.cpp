// The force pass of the SPH right-hand side (include/sphark/hydro.hpp; the pair arithmetic is
// src/physics/hydro_iact.hpp): per particle, the equation of state and the switches, then the
// derivatives from both halves of every pair in one visit of its Verlet list:
//   the gather half (kernel at h_a, pressure of a) where r_ab < h_a and the scatter half
//   (kernel at h_b, pressure of b) where r_ab < h_b; dW/dr is exactly 0 outside each support, so
//   one expression serves all pairs. dW/dr(r, h) = dwscale f'(r / h), dwscale = sigma / h^(d+1).
// Each particle's list is first reduced to its pairs (distances vectorised, then compacted);
// the pair terms are then a vectorised loop with the sums as reductions. Also here: the signal
// velocities for the CFL limit between right-hand sides, and the gather/scatter lists that other
// modules ask for.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <type_traits>
#include <utility>

#include "kernels/kernel_fixed.hpp"
#include "physics/hydro_geometry.hpp"
#include "physics/hydro_iact.hpp"
#include "physics/lane_sums.hpp"
#include "sphark/hydro.hpp"

namespace sphark {

namespace {
constexpr PetscInt kMinParallel = 4096;

// Grows v to at least n elements (never shrinks: no clearing per call).
template <class T>
inline T *Room(std::vector<T> &v, size_t n) {
  if (v.size() < n) v.resize(n);
  return v.data();
}
}  // namespace

void Hydro::BindForcePass() {
  const std::size_t index = &kernel_.shape() - detail::KernelTable().data();
  auto bind = [&]<int D, std::size_t... I>(std::integral_constant<int, D>, std::index_sequence<I...>) {
    (void)((index == I ? (force_ = &Hydro::ForcePassT<D, ProfileFor<I, D>>,
                          balsara_pass_ = &Hydro::BalsaraT<D, ProfileFor<I, D>>, true)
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

// Equation of state, pressure factors and the Balsara switch.
void Hydro::ParticleState(const double *y) {
  const int d = box_.dim, bs = layout_.bs;
  const bool ideal = opts_.eos == EquationOfState::kIdealGas;
  const PetscInt count = pass_count();
#pragma omp parallel for schedule(static) if (count >= kMinParallel)
  for (PetscInt i = 0; i < count; ++i) {
    const PetscInt a = pass_particle(i);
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
  }
  if (opts_.av_switch == ViscositySwitch::kBalsara) (this->*balsara_pass_)(y);
}

// Balsara (1995) factor |div v| / (|div v| + |curl v| + 1e-4 c/h) over the gather set of each
// particle (r_ab < h_a), with grad W(h_a).
template <int D, class Profile>
void Hydro::BalsaraT(const double *y) {
  const int bs = layout_.bs;
  const Profile profile(kernel_);
  const MinimumImage mi(box_);
  const double *xw = xw_.data();
  const PetscInt count = pass_count();
#pragma omp parallel if (count >= kMinParallel)
  {
    ThreadWork &w = work_[omp_get_thread_num()];
#pragma omp for schedule(dynamic, 64)
    for (PetscInt i = 0; i < count; ++i) {
      const PetscInt a = pass_particle(i);
      const double *xa = &xw[3 * (size_t)a];
      const double *va = &y[(size_t)a * bs + layout_.v];
      const PetscInt *list = verlet_.begin(a);
      const size_t len = verlet_.end(a) - list;
      const double ih = inv_h_[a], ks = dwscale_[a];
      double *r = Room(w.list_r, len);
      ListDistancesT<D>(box_, xa, xw, list, len, r);
      // Over the gather set (0 < r_ab, q < 1), in index order.
      double div = 0, curl[3] = {0, 0, 0};
      for (size_t c = 0; c < len; ++c) {
        const double q = r[c] * ih;
        if (!(r[c] > 0 && q < 1.0)) continue;
        const PetscInt b = list[c];
        double dx[3] = {0, 0, 0}, dv[3] = {0, 0, 0};
        for (int k = 0; k < D; ++k) {
          dx[k] = mi.Delta(k, xa[k], xw[3 * (size_t)b + k]);
          dv[k] = va[k] - y[(size_t)b * bs + layout_.v + k];
        }
        double wk, df;
        profile(q, &wk, &df);
        const double g = mass_[b] * ks * df / r[c];  // grad W = dx g / m_b
        div -= g * (dv[0] * dx[0] + dv[1] * dx[1] + dv[2] * dx[2]);
        curl[0] -= g * (dv[1] * dx[2] - dv[2] * dx[1]);
        curl[1] -= g * (dv[2] * dx[0] - dv[0] * dx[2]);
        curl[2] -= g * (dv[0] * dx[1] - dv[1] * dx[0]);
      }
      const double rho = aux_.rho[a];
      const double adiv = std::fabs(div) / rho;
      const double acurl = std::sqrt(curl[0] * curl[0] + curl[1] * curl[1] + curl[2] * curl[2]) / rho;
      balsara_[a] = adiv / (adiv + acurl + 1e-4 * aux_.sound_speed[a] * ih);
    }
  }
}

namespace {

// The per-particle arrays the pair terms read (all by particle index; y is the state).
struct ForceFields {
  const double *xw, *y, *rho, *cs, *inv_h, *dwscale, *pfac, *bal, *mass, *p, *e;
  int bs, lv;
  double alpha, beta, alpha_u;
};

// The sums of particle a over its pairs pb[0..m) at distances pr, m a whole number of lane blocks
// (padded with pairs that add exact zeros): acceleration, de/dt, drho/dt, and the largest signal
// velocity (at least 2 c_a). With or without the conductivity, a compile-time choice (no dead
// arithmetic in the loop). Vectorised, in fixed lanes (src/physics/lane_sums.hpp): the pairs
// are the same sequence whatever list they came from, and so are the sums.
template <int D, class Profile, bool Conduction>
void PairSums(const ForceFields &F, const MinimumImage &mi, const Profile &profile, PetscInt a,
              const PetscInt *__restrict pb, const double *__restrict pr, size_t m, double *acc,
              double *dedt_out, double *drho_out, double *vsig_out) {
  const double *__restrict xw = F.xw;
  const double *__restrict y = F.y;
  const double *__restrict rho = F.rho;
  const double *__restrict cs = F.cs;
  const double *__restrict inv_h = F.inv_h;
  const double *__restrict dwscale = F.dwscale;
  const double *__restrict pfac = F.pfac;
  const double *__restrict bal = F.bal;
  const double *__restrict mass = F.mass;
  const double *__restrict p = F.p;
  const double *__restrict e = F.e;
  const int bs = F.bs, lv = F.lv;
  const double alpha = F.alpha, beta = F.beta, alpha_u = F.alpha_u;
  const double rho_a = rho[a], c_a = cs[a], ih_a = inv_h[a], ks_a = dwscale[a];
  const double pfac_a = pfac[a], bal_a = bal[a], p_a = p[a], e_a = e[a];
  const double xa0 = xw[3 * (size_t)a], xa1 = xw[3 * (size_t)a + 1], xa2 = xw[3 * (size_t)a + 2];
  const double *va = &y[(size_t)a * bs + lv];
  const double va0 = va[0], va1 = D > 1 ? va[1] : 0, va2 = D > 2 ? va[2] : 0;
  const double len0 = mi.len[0], len1 = mi.len[1], len2 = mi.len[2];
  const double half0 = mi.half[0], half1 = mi.half[1], half2 = mi.half[2];
  double pax[kLanes] = {}, pay[kLanes] = {}, paz[kLanes] = {}, pde[kLanes] = {}, pdr[kLanes] = {};
  double v_sig = 2 * c_a;
  for (size_t blk = 0; blk < m; blk += kLanes) {
#pragma omp simd reduction(max : v_sig)
  for (int l = 0; l < kLanes; ++l) {
    const size_t c = blk + l;
    const size_t b = (size_t)pb[c];
    // Minimum-image separation (MinimumImage::Delta) and the velocity difference along it.
    double dx0 = xa0 - xw[3 * b], dx1 = 0, dx2 = 0;
    if (std::fabs(dx0) > half0) dx0 -= std::copysign(len0, dx0);
    double vr = (va0 - y[b * bs + lv]) * dx0;
    if constexpr (D > 1) {
      dx1 = xa1 - xw[3 * b + 1];
      if (std::fabs(dx1) > half1) dx1 -= std::copysign(len1, dx1);
      vr += (va1 - y[b * bs + lv + 1]) * dx1;
    }
    if constexpr (D > 2) {
      dx2 = xa2 - xw[3 * b + 2];
      if (std::fabs(dx2) > half2) dx2 -= std::copysign(len2, dx2);
      vr += (va2 - y[b * bs + lv + 2]) * dx2;
    }
    const double r = pr[c], inv_r = 1.0 / r;
    double w, df_a, df_b;
    profile.Blend(r * ih_a, &w, &df_a);
    profile.Blend(r * inv_h[b], &w, &df_b);
    const double dw_a = ks_a * df_a, dw_b = dwscale[b] * df_b;
    const double g_a = dw_a * inv_r, g_b = dw_b * inv_r;  // grad_a W = dx * g
    const double m_b = mass[b], w_ab = vr * inv_r;
    const double inv_rho_ab = 2.0 / (rho_a + rho[b]);
    // Viscosity (Monaghan 1997) with the averaged kernel gradient (g_a + g_b) / 2.
    const double v_sig_ab = iact::SignalVelocity(beta, c_a, cs[b], w_ab);
    const double pi = iact::ViscosityPi(alpha * 0.5 * (bal_a + bal[b]), v_sig_ab, w_ab, inv_rho_ab);
    // Pressure (Price 2012, eq. 35) and viscosity.
    const double coef = -m_b * (pfac_a * g_a + pfac[b] * g_b) - 0.5 * m_b * pi * (g_a + g_b);
    pax[l] += coef * dx0;
    pay[l] += coef * dx1;
    paz[l] += coef * dx2;
    // Work of the pressure on a (eq. 38, gather half only) and of the viscosity.
    const double vgrad_a = vr * g_a;
    double de = pfac_a * m_b * vgrad_a + 0.25 * m_b * pi * vr * (g_a + g_b);
    // Conductivity (Price 2008) with the averaged kernel gradient.
    if constexpr (Conduction)
      de += 0.5 * m_b * (dw_a + dw_b) * iact::ConductivityFlux(alpha_u, p_a, p[b], e_a, e[b], inv_rho_ab);
    pde[l] += de;
    pdr[l] += m_b * vgrad_a;
    v_sig = std::max(v_sig, v_sig_ab);
  }
  }
  acc[0] = LaneTotal(pax);
  acc[1] = LaneTotal(pay);
  acc[2] = LaneTotal(paz);
  *dedt_out = LaneTotal(pde);
  *drho_out = LaneTotal(pdr);
  *vsig_out = v_sig;
}

}  // namespace

// Both halves of every pair in one visit of a's list.
template <int D, class Profile>
void Hydro::ForcePassT(const double *y, double *f) {
  const int bs = layout_.bs, lv = layout_.v;
  const bool energy = layout_.HasEnergy(), continuity = layout_.HasDensity();
  const bool conduction = energy && opts_.ac_alpha > 0;
  const ForceFields fields{xw_.data(),      y,
                           aux_.rho.data(), aux_.sound_speed.data(),
                           inv_h_.data(),   dwscale_.data(),
                           pfac_.data(),    balsara_.data(),
                           mass_.data(),    aux_.pressure.data(),
                           energy_.data(),  bs,
                           lv,              opts_.av_alpha,
                           opts_.av_beta,   opts_.ac_alpha};
  const MinimumImage mi(box_);
  const Profile profile(kernel_);
  const double *xw = xw_.data(), *inv_h = inv_h_.data();
  const PetscInt count = force_count();
#pragma omp parallel if (count >= kMinParallel)
  {
    ThreadWork &w = work_[omp_get_thread_num()];
#pragma omp for schedule(dynamic, 64)
    for (PetscInt i = 0; i < count; ++i) {
      const PetscInt a = force_particle(i);
      const PetscInt *list = verlet_.begin(a);
      const size_t len = verlet_.end(a) - list;
      double *r = Room(w.list_r, len);
      PetscInt *pb = Room(w.pair_b, LanePadded(len));
      double *pr = Room(w.pair_r, LanePadded(len));
      ListDistancesT<D>(box_, &xw[3 * (size_t)a], xw, list, len, r);
      // The pairs, in the order of the list (by index): inside either support (q < 1, the
      // kernel's own test), not a itself. The same sequence from any list that covers them.
      const double ih_a = inv_h[a];
      size_t m = 0;
      for (size_t c = 0; c < len; ++c) {
        const PetscInt b = list[c];
        pb[m] = b;
        pr[m] = r[c];
        m += (r[c] > 0) & ((r[c] * ih_a < 1.0) | (r[c] * inv_h[b] < 1.0));
      }
      // Padding to whole lane blocks: a with itself at a distance beyond the support, whose
      // terms are all exact zeros.
      for (const size_t pairs = m; m < LanePadded(pairs); ++m) {
        pb[m] = a;
        pr[m] = 1e300;
      }
      double acc[3], dedt, drhodt, v_sig;
      if (conduction)
        PairSums<D, Profile, true>(fields, mi, profile, a, pb, pr, m, acc, &dedt, &drhodt, &v_sig);
      else
        PairSums<D, Profile, false>(fields, mi, profile, a, pb, pr, m, acc, &dedt, &drhodt, &v_sig);
      double *fa = &f[(size_t)a * bs];
      const double *va = &y[(size_t)a * bs + lv];
      for (int k = 0; k < D; ++k) {
        fa[layout_.r + k] = va[k];
        fa[lv + k] = acc[k];
      }
      if (continuity) fa[layout_.rho] = drhodt;
      if (energy) fa[layout_.e] = dedt;
      aux_.v_sig[a] = v_sig;
    }
  }
}

// v_sig of every particle, max over its pairs of c_a + c_b - beta min(w_ab, 0) (at least 2 c_a),
// without the force pass (the CFL limit at a state F was not evaluated at).
PetscErrorCode Hydro::SignalVelocities(const double *y) {
  PetscFunctionBeginUser;
  const int d = box_.dim, bs = layout_.bs;
  const MinimumImage mi(box_);
#pragma omp parallel if (n_ >= kMinParallel)
  {
    ThreadWork &w = work_[omp_get_thread_num()];
#pragma omp for schedule(dynamic, 64)
    for (PetscInt a = 0; a < n_; ++a) {
      const PetscInt *list = verlet_.begin(a);
      const size_t len = verlet_.end(a) - list;
      double *r = Room(w.list_r, len);
      ListDistances(box_, &xw_[3 * (size_t)a], xw_.data(), list, len, r);
      const double c_a = aux_.sound_speed[a], ih_a = inv_h_[a];
      double v_sig = 2 * c_a;
      for (size_t c = 0; c < len; ++c) {
        const PetscInt b = list[c];
        if (!(r[c] > 0) || !(r[c] * ih_a < 1.0 || r[c] * inv_h_[b] < 1.0)) continue;
        double vr = 0;
        for (int k = 0; k < d; ++k)
          vr += (y[(size_t)a * bs + layout_.v + k] - y[(size_t)b * bs + layout_.v + k]) *
                mi.Delta(k, xw_[3 * (size_t)a + k], xw_[3 * (size_t)b + k]);
        v_sig = std::max(v_sig, iact::SignalVelocity(opts_.av_beta, c_a, aux_.sound_speed[b], vr / r[c]));
      }
      aux_.v_sig[a] = v_sig;
    }
  }
  PetscFunctionReturn(0);
}

// gather(a) = {b : r_ab < h_a} and scatter(a) = {b : r_ab < h_b}, a included, in list order.
void Hydro::BuildPairLists() const {
  if (pair_lists_valid_) return;
  const bool par = n_ >= kMinParallel;
  std::vector<PetscInt> &off = gather_.offset, &soff = scatter_.offset;
  off.assign(n_ + 1, 0);
  soff.assign(n_ + 1, 0);
  std::vector<double> r;
  // Count, then fill (the distances twice: cheaper than storing them for every entry).
  for (int pass = 0; pass < 2; ++pass) {
    if (pass == 1) {
      for (PetscInt a = 0; a < n_; ++a) {
        off[a + 1] += off[a];
        soff[a + 1] += soff[a];
      }
      gather_.index.resize(off[n_]);
      scatter_.index.resize(soff[n_]);
    }
#pragma omp parallel for schedule(dynamic, 256) if (par) firstprivate(r)
    for (PetscInt a = 0; a < n_; ++a) {
      const PetscInt *list = verlet_.begin(a);
      const size_t len = verlet_.end(a) - list;
      r.resize(len);
      ListDistances(box_, &xw_[3 * (size_t)a], xw_.data(), list, len, r.data());
      const double h_a = aux_.h[a];
      if (pass == 0) {
        PetscInt ng = 0, ns = 0;
        for (size_t c = 0; c < len; ++c) {
          ng += r[c] < h_a;
          ns += r[c] < aux_.h[list[c]];
        }
        off[a + 1] = ng;
        soff[a + 1] = ns;
      } else {
        PetscInt *g = &gather_.index[off[a]], *s = &scatter_.index[soff[a]];
        for (size_t c = 0; c < len; ++c) {
          if (r[c] < h_a) *g++ = list[c];
          if (r[c] < aux_.h[list[c]]) *s++ = list[c];
        }
      }
    }
  }
  pair_lists_valid_ = true;
}

const NeighbourList &Hydro::gather() const {
  BuildPairLists();
  return gather_;
}

const NeighbourList &Hydro::scatter() const {
  BuildPairLists();
  return scatter_;
}

}  // namespace sphark
