// The shared per-particle and pair passes of the SPH right-hand side (include/sphark/hydro.hpp):
// the equation of state and the Balsara switch before the force pass; the binding of the
// scheme's force pass (src/physics/schemes/<scheme>/, each running its pair function through the
// one traversal of src/physics/force_traversal.hpp); the signal velocities for the CFL limit
// between right-hand sides; and the gather/scatter lists that other modules ask for.
#include <omp.h>

#include <algorithm>
#include <cmath>

#include "kernels/kernel_fixed.hpp"
#include "physics/force_traversal.hpp"
#include "physics/hydro_geometry.hpp"
#include "physics/hydro_work.hpp"
#include "physics/schemes/dissipation_iact.hpp"
#include "physics/schemes/conduction_switch.hpp"
#include "sphark/hydro.hpp"

namespace sphark {

namespace {
constexpr PetscInt kMinParallel = kMinParallelForces;
}  // namespace

void Hydro::BindForcePass() {
  DispatchKernel(kernel_, box_.dim, [&]<int D, class Profile>() {
    balsara_pass_ = &Hydro::BalsaraT<D, Profile>;
  });
  prepare_ = nullptr;
  if (opts_.scheme == Scheme::kIad) BindIad();
  else BindClassic();
  if (opts_.av_switch == ViscositySwitch::kCullenDehnen) BindViscositySwitch();
  if (opts_.ac_switch == ConductionSwitch::kSphenix) BindConductionSwitch();
}

// Equation of state, pressure factors and the Balsara switch.
void Hydro::ParticleState(const double *y) {
  EquationOfState(y);
  SwitchFactors(y);
}

void Hydro::EquationOfState(const double *y) {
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
    // The conductivity switch: alpha_ab = (P_a alpha_u,a + P_b alpha_u,b) / (P_a + P_b)
    // (SPHENIX; iact::ConductionPairCoefficient in the pair function), alpha_u from Y
    // within its bounds whatever an integrator stage holds.
    if (!ac_coef_.empty())
      ac_coef_[a] = iact::ConductionCoefficient(y[(size_t)a * bs + layout_.alpha_u], opts_.ac_alpha_min,
                                                opts_.ac_alpha_max);
  }
}

void Hydro::SwitchFactors(const double *y) {
  const PetscInt count = pass_count();
  if (opts_.av_switch == ViscositySwitch::kNone) return;
  (this->*balsara_pass_)(y);
  // The time-dependent switch: alpha_ab = (alpha_a f_a + alpha_b f_b) / 2 (SPHENIX), alpha_a from
  // Y (never below 0, whatever an integrator stage holds).
  if (opts_.av_switch == ViscositySwitch::kCullenDehnen)
    for (PetscInt i = 0; i < count; ++i) {
      const PetscInt a = pass_particle(i);
      balsara_[a] *= std::max(y[(size_t)a * layout_.bs + layout_.alpha], 0.0);
    }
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
    const int thread = omp_get_thread_num();
#pragma omp for schedule(dynamic, 64)
    for (PetscInt i = 0; i < count; ++i) {
      const PetscInt a = pass_particle(i);
      const double *va = &y[(size_t)a * bs + layout_.v];
      const PetscInt *list = verlet_.begin(a);
      const size_t len = verlet_.end(a) - list;
      const double ih = inv_h_[a], ks = dwscale_[a];
      const double *r = ListR<D>(a, thread);
      // Over the gather set (0 < r_ab, q < 1), in index order.
      double div = 0, curl[3] = {0, 0, 0};
      ForEachGather<D>(mi, xw, a, ih, list, r, len, [&](PetscInt b, double q, double rb, const double *dx) {
        double dv[3] = {0, 0, 0};
        for (int k = 0; k < D; ++k) dv[k] = va[k] - y[(size_t)b * bs + layout_.v + k];
        double wk, df;
        profile(q, &wk, &df);
        const double g = mass_[b] * ks * df / rb;  // grad W = dx g / m_b
        div -= g * (dv[0] * dx[0] + dv[1] * dx[1] + dv[2] * dx[2]);
        curl[0] -= g * (dv[1] * dx[2] - dv[2] * dx[1]);
        curl[1] -= g * (dv[2] * dx[0] - dv[0] * dx[2]);
        curl[2] -= g * (dv[0] * dx[1] - dv[1] * dx[0]);
      });
      const double rho = aux_.rho[a];
      const double adiv = std::fabs(div) / rho;
      const double acurl = std::sqrt(curl[0] * curl[0] + curl[1] * curl[1] + curl[2] * curl[2]) / rho;
      balsara_[a] = iact::BalsaraFactor(adiv, acurl, aux_.sound_speed[a], ih);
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
    for (PetscInt i = 0; i < pass_count(); ++i) {
      const PetscInt a = pass_particle(i);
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
