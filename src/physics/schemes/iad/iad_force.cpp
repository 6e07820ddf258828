// The IAD scheme's force pass (-sph_scheme iad): per particle, its pairs (CanonicalPairs) and the
// pair terms of src/physics/schemes/iad/iad_iact.hpp summed in fixed lanes (ForEachPairLane,
// src/physics/force_traversal.hpp); then dY/dt of the particle. The matrices C_a come from the
// pass before it (iad_matrix.cpp).
#include <omp.h>

#include <algorithm>
#include <cmath>

#include "kernels/kernel_fixed.hpp"
#include "physics/force_traversal.hpp"
#include "physics/hydro_work.hpp"
#include "physics/schemes/iad/iad_iact.hpp"
#include "sphark/hydro.hpp"

namespace sphark {

template <int D, class Profile>
void Hydro::IadForcePassT(const double *y, double *f) {
  const int bs = layout_.bs, lv = layout_.v;
  const bool energy = layout_.HasEnergy(), continuity = layout_.HasDensity();
  const bool switched = !ac_coef_.empty();  // the conductivity switch: alpha_u per particle
  const bool conduction = energy && (opts_.ac_alpha > 0 || switched);
  const bool reconstruct = opts_.av_reconstruct;
  const double alpha = opts_.av_switch == ViscositySwitch::kCullenDehnen ? 1.0 : opts_.av_alpha;
  const iad::Fields fields{{xw_.data(), y, aux_.rho.data(), aux_.sound_speed.data(), inv_h_.data(),
                            dwscale_.data(), iad_pfac_.data(), balsara_.data(), mass_.data(),
                            aux_.pressure.data(), energy_.data(), bs, lv, alpha, opts_.av_beta,
                            switched ? 1.0 : opts_.ac_alpha, switched ? ac_coef_.data() : nullptr},
                           iad_wscale_.data(), iad_c_.data(),
                           reconstruct ? iad_grad_v_.data() : nullptr};
  const MinimumImage mi(box_);
  const Profile profile(kernel_);
  const double *xw = xw_.data();
  const PetscInt count = force_count();  // every particle, or a rank's owned ones
#pragma omp parallel if (count >= kMinParallelForces)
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
      const size_t m = CanonicalPairs(a, list, r, len, inv_h_.data(), pb, pr);
      const iad::Particle A = iad::Load<D>(fields, a);
      classic::Sums s;
      auto run = [&]<bool Conduction, bool Reconstruct, bool Switched = false>() SPHARK_INLINE_LAMBDA {
        ForEachPairLane<D>(mi, xw, a, pb, pr, m, [&](int l, size_t b, double dx0, double dx1, double dx2, double rr) SPHARK_INLINE_LAMBDA {
          iad::Pair<D, Conduction, Reconstruct, Profile, Switched>(fields, A, profile, b, dx0, dx1, dx2, rr, l, s);
        });
      };
      if (switched && reconstruct) run.template operator()<true, true, true>();
      else if (switched) run.template operator()<true, false, true>();
      else if (conduction && reconstruct) run.template operator()<true, true>();
      else if (conduction) run.template operator()<true, false>();
      else if (reconstruct) run.template operator()<false, true>();
      else run.template operator()<false, false>();
      double *fa = &f[(size_t)a * bs];
      const double *va = &y[(size_t)a * bs + lv];
      const double acc[3] = {LaneTotal(s.ax), LaneTotal(s.ay), LaneTotal(s.az)};
      for (int k = 0; k < D; ++k) {
        fa[layout_.r + k] = va[k];
        fa[lv + k] = acc[k];
      }
      if (continuity) fa[layout_.rho] = LaneTotal(s.dr);
      if (energy) fa[layout_.e] = LaneTotal(s.de);
      double v_sig = 2 * A.base.c;
      for (int l = 0; l < kLanes; ++l) v_sig = std::max(v_sig, s.vsig[l]);
      aux_.v_sig[a] = v_sig;
    }
  }
}

void Hydro::BindIad() {
  DispatchKernel(kernel_, box_.dim, [&]<int D, class Profile>() {
    force_ = &Hydro::IadForcePassT<D, Profile>;
  });
  BindIadMatrix();
}

}  // namespace sphark
