// The IAD scheme's per-particle pass (-sph_scheme iad; the formulas are in
// src/physics/schemes/iad/iad_iact.hpp): after the density pass and the equation of state, over
// the gather set of each particle (0 < r_ab < h_a, in index order), the matrix
// tau_a = sum_b V_b x_ab (x) x_ab W_ab(h_a) and its inverse C_a (Eigen), the pressure factor
// P_a / rho_a^2 and, with -sph_av_reconstruct, the linearly exact velocity gradient
// (grad v)_a = [sum_b V_b (v_a - v_b) (x) x_ab W_ab(h_a)] C_a. Where tau_a is singular (fewer
// gather neighbours than dimensions, or all on a line: a particle alone at an open edge), C_a is
// the isotropic d / tr(tau_a) I instead: conservation is kept, linear exactness is lost at that
// particle only. The matrices are computed for the particles of the force set (all, or a
// rank's owned ones in a distributed evaluation, whose ghosts' matrices come from their owners:
// src/parallel/distributed_hydro.cpp); the pressure and kernel factors, local arithmetic, for
// every particle. A run of another scheme never calls it and allocates none of its arrays.
#include <omp.h>

#include <cmath>

#include "kernels/kernel_fixed.hpp"
#include "physics/force_traversal.hpp"
#include "physics/hydro_geometry.hpp"
#include "physics/hydro_work.hpp"
#include "physics/schemes/iad/iad_iact.hpp"
#include "sphark/hydro.hpp"

namespace sphark {

template <int D, class Profile>
PetscErrorCode Hydro::IadMatrixPassT(const double *y) {
  PetscFunctionBeginUser;
  const int bs = layout_.bs, lv = layout_.v;
  const bool reconstruct = opts_.av_reconstruct;
  const Profile profile(kernel_);
  const MinimumImage mi(box_);
  const double *xw = xw_.data();
  const double sigma = kernel_.sigma();
  const PetscInt count = force_count();
#pragma omp parallel if (count >= kMinParallelForces)
  {
    ThreadWork &w = work_[omp_get_thread_num()];
#pragma omp for schedule(dynamic, 64)
    for (PetscInt i = 0; i < count; ++i) {
      const PetscInt a = force_particle(i);
      const double *va = &y[(size_t)a * bs + lv];
      const PetscInt *list = verlet_.begin(a);
      const size_t len = verlet_.end(a) - list;
      const double ih = inv_h_[a];
      const double ws = sigma * std::pow(ih, D);  // W(r, h_a) = ws f(q)
      double *r = Room(w.list_r, len);
      ListDistancesT<D>(box_, &xw[3 * (size_t)a], xw, list, len, r);
      double tau[iad::kMat] = {}, B[iad::kMat] = {};
      ForEachGather<D>(mi, xw, a, ih, list, r, len, [&](PetscInt b, double q, double, const double *dx) {
        double f, df;
        profile(q, &f, &df);
        const double v_w = mass_[b] / aux_.rho[b] * ws * f;  // V_b W_ab(h_a)
        iad::AddMatrixTerm<D>(v_w, dx, tau);
        if (reconstruct) {
          const double *vb = &y[(size_t)b * bs + lv];
          double dv[3] = {0, 0, 0};
          for (int k = 0; k < D; ++k) dv[k] = va[k] - vb[k];
          iad::AddGradientTerm<D>(v_w, dv, dx, B);
        }
      });
      double *C = &iad_c_[(size_t)a * iad::kMat];
      if (!iad::InvertMatrix<D>(tau, C)) iad::IsotropicInverse<D>(tau, C);
      if (reconstruct) iad::IadGradient<D>(B, C, &iad_grad_v_[(size_t)a * iad::kMat]);
    }
#pragma omp for schedule(static)
    for (PetscInt a = 0; a < n_; ++a) {
      const double rho = aux_.rho[a];
      iad_pfac_[a] = aux_.pressure[a] / (rho * rho);
      iad_wscale_[a] = sigma * std::pow(inv_h_[a], D);  // as ws above
    }
  }
  PetscFunctionReturn(0);
}

void Hydro::BindIadMatrix() {
  DispatchKernel(kernel_, box_.dim, [&]<int D, class Profile>() {
    prepare_ = &Hydro::IadMatrixPassT<D, Profile>;
  });
}

}  // namespace sphark
