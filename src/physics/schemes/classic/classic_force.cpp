// The classic scheme's force pass (-sph_scheme classic): per particle, its pairs
// (CanonicalPairs) and the pair terms of src/physics/schemes/classic/classic_iact.hpp summed
// in fixed lanes (ForEachPairLane, src/physics/force_traversal.hpp); then dY/dt of the particle.
#include <omp.h>

#include <algorithm>
#include <cmath>

#include "kernels/kernel_fixed.hpp"
#include "physics/force_traversal.hpp"
#include "physics/hydro_work.hpp"
#include "physics/schemes/classic/classic_iact.hpp"
#include "sphark/hydro.hpp"

namespace sphark {

template <int D, class Profile>
SPHARK_CLONES void Hydro::ClassicForcePassT(const double *y, double *f) {
  const int bs = layout_.bs, lv = layout_.v;
  const bool energy = layout_.HasEnergy(), continuity = layout_.HasDensity();
  const bool switched = !ac_coef_.empty();  // the conductivity switch: alpha_u per particle
  const bool conduction = energy && (opts_.ac_alpha > 0 || switched);
  // With the time-dependent switch the per-particle factors carry alpha (ParticleState).
  const double alpha = opts_.av_switch == ViscositySwitch::kCullenDehnen ? 1.0 : opts_.av_alpha;
  const classic::Fields fields{xw_.data(),      y,
                               aux_.rho.data(), aux_.sound_speed.data(),
                               inv_h_.data(),   dwscale_.data(),
                               pfac_.data(),    balsara_.data(),
                               mass_.data(),    aux_.pressure.data(),
                               energy_.data(),  bs,
                               lv,              alpha,
                               opts_.av_beta,   switched ? 1.0 : opts_.ac_alpha,
                               switched ? ac_coef_.data() : nullptr};
  const MinimumImage mi(box_);
  const Profile profile(kernel_);
  const double *xw = xw_.data();
  const PetscInt count = force_count();
#pragma omp parallel if (count >= kMinParallelForces)
  {
    const int thread = omp_get_thread_num();
    ThreadWork &w = work_[thread];
#pragma omp for schedule(dynamic, 64)
    for (PetscInt i = 0; i < count; ++i) {
      const PetscInt a = force_particle(i);
      const PetscInt *list = verlet_.begin(a);
      const size_t len = verlet_.end(a) - list;
      const double *r = ListR<D>(a, thread);
      PetscInt *pb = Room(w.pair_b, LanePadded(len));
      double *pr = Room(w.pair_r, LanePadded(len));
      const size_t m = CanonicalPairs(a, list, r, len, inv_h_.data(), pb, pr);
      const classic::Particle A = classic::Load<D>(fields, a);
      classic::Sums s;
      auto run = [&]<bool Conduction, bool Switched>() SPHARK_INLINE_LAMBDA {
        ForEachPairLane<D>(mi, xw, a, pb, pr, m, [&](int l, size_t b, double dx0, double dx1, double dx2, double rr) SPHARK_INLINE_LAMBDA {
          classic::Pair<D, Conduction, Profile, Switched>(fields, A, profile, b, dx0, dx1, dx2, rr, l, s);
        });
      };
      if (switched) run.template operator()<true, true>();
      else if (conduction) run.template operator()<true, false>();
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
      double v_sig = 2 * A.c;
      for (int l = 0; l < kLanes; ++l) v_sig = std::max(v_sig, s.vsig[l]);
      aux_.v_sig[a] = v_sig;
    }
  }
}

void Hydro::BindClassic() {
  DispatchKernel(kernel_, box_.dim, [&]<int D, class Profile>() {
    force_ = &Hydro::ClassicForcePassT<D, Profile>;
  });
}

}  // namespace sphark
