// The SPH right-hand side in phases over owned particles and ghosts (include/sphark/hydro.hpp,
// "Distributed evaluation"; the driver that exchanges the ghosts' data between the phases is
// src/parallel/distributed_hydro.cpp).
//
// The physics is that of Hydro::Rhs (Price 2012, J. Comput. Phys. 231, 759, eqs. 35 and 38):
// an owned particle's derivative needs h, rho, Omega, P, c and the switch factor of itself and
// of every b it pairs with (r_ab < max(h_a, h_b)). The owned particles' h and rho are solved
// here over the local set (owned + ghosts), whose ghost layer the driver keeps deep enough
// that every partner within the support is present; the ghosts' h, rho and Omega are their
// owners' values, copied in by the driver. The equation of state is local arithmetic (a
// ghost's P and c come out bit for bit as on its owner); the switch of a ghost is again its
// owner's. The lists and the traversal are Hydro's own, so each sum runs over the same terms
// in the same (global index) order as on one rank.
//
// The IAD scheme (-sph_scheme iad, src/physics/schemes/iad/; Garcia-Senz et al. 2012, A&A 538,
// A9; Rosswog 2015, MNRAS 448, 3628) replaces grad W by C_a x_ab W, with C_a the inverse of a
// sum over a's gather set, and with -sph_av_reconstruct reads (grad v)_b, another such sum:
// GhostedMatrices computes both for the owned particles only (a ghost's gather set is cut at
// the layer's edge), and the driver copies each ghost's from its owner before the force pass.
//
// The switches' rates (src/physics/hydro_switch.cpp, hydro_conduction_switch.cpp) run after the
// force pass over the owned particles' gather sets. The viscosity switch's D_a = d(div v)_a/dt
// (Cullen & Dehnen 2010, MNRAS 408, 669, section 3; src/physics/schemes/viscosity_switch.hpp)
// reads the neighbours' accelerations, so the driver copies each ghost's acceleration from its
// owner into its row of f before GhostedSwitches; the conductivity switch's Laplacian of u
// (Price 2008, eq. 26, in SPHENIX's form, Borrow et al. 2022, MNRAS 511, 2367, section 2.5;
// src/physics/schemes/conduction_switch.hpp) reads rho_b (a ghost's is its owner's), u_b and
// alpha_b (state rows) and the owned particle's own v_sig (from its force pass).
#include <omp.h>

#include <algorithm>
#include <cmath>

#include "sphark/hydro.hpp"

namespace sphark {

extern PetscLogEvent ev_tree, ev_density, ev_force;  // src/physics/hydro.cpp

namespace {
constexpr PetscInt kMinParallelGhosted = 4096;
constexpr PetscInt kGhostedChunk = 32;  // as DensityPass: particles per chain of h guesses
}  // namespace

void Hydro::SetSmoothingLengthGuess(const std::vector<double> &h) {
  if ((PetscInt)h.size() != n_) return;
  std::copy(h.begin(), h.end(), aux_.h.begin());
  h_valid_ = n_ > 0;
  aux_state_valid_ = false;
}

PetscErrorCode Hydro::GhostedDensity(const double *y, const PetscInt *owned, PetscInt k) {
  PetscFunctionBeginUser;
  PetscCall(PrepareNeighbours(y));
  const bool par = k >= kMinParallelGhosted;
  PetscCall(PetscLogEventBegin(ev_density, 0, 0, 0, 0));
  for (ThreadWork &w : work_) {
    w.failed = 0;
    w.uncovered = false;
  }
  if (opts_.density == DensityMethod::kSummation) {
    // The owned particles along the space-filling curve of the local set, in chains of
    // kGhostedChunk whose first h starts from the k-NN guess (as DensityPass).
    PetscCall(PetscLogEventBegin(ev_tree, 0, 0, 0, 0));
    SpaceFillingOrder();
    PetscCall(PetscLogEventEnd(ev_tree, 0, 0, 0, 0));
    std::vector<char> is_owned(n_, 0);
    for (PetscInt i = 0; i < k; ++i) is_owned[owned[i]] = 1;
    ghosted_order_.clear();
    for (PetscInt i = 0; i < n_; ++i)
      if (is_owned[order_[i]]) ghosted_order_.push_back(order_[i]);
    const PetscInt nchunks = (k + kGhostedChunk - 1) / kGhostedChunk;
    // The owned particles' list distances, kept for the passes over them (Hydro::ListR).
    if (list_r_.size() < (size_t)verlet_.entries()) list_r_.resize(verlet_.entries());
    store_list_r_ = true;
#pragma omp parallel if (par)
    {
      const int t = omp_get_thread_num();
      ThreadWork &w = work_[t];
#pragma omp for schedule(dynamic, 1)
      for (PetscInt chunk = 0; chunk < nchunks; ++chunk) {
        double h_prev = 0;
        for (PetscInt i = chunk * kGhostedChunk; i < std::min(k, (chunk + 1) * kGhostedChunk); ++i) {
          const PetscInt a = ghosted_order_[i];
          if ((this->*solve_)(a, t, h_prev)) w.failed = 2;
          h_prev = w.failed ? 0 : aux_.h[a];
        }
      }
    }
    store_list_r_ = false;
  } else {
#pragma omp parallel for schedule(static) if (n_ >= kMinParallelGhosted)
    for (PetscInt a = 0; a < n_; ++a) ContinuityDensity(y, a, omp_get_thread_num());
  }
  PetscCall(DensityPassResult(&ghosted_uncovered_));
  ghosted_list_r_ = opts_.density == DensityMethod::kSummation && !ghosted_uncovered_;
  h_valid_ = true;
  PetscCall(PetscLogEventEnd(ev_density, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

PetscErrorCode Hydro::GhostedState(const double *y, const PetscInt *owned, PetscInt k) {
  PetscFunctionBeginUser;
  // The ghosts' h are their owners' now: lists that no longer cover some h are rebuilt (as
  // DensityPass does when an owned h outgrew its list).
  bool rebuild = ghosted_uncovered_;
  for (PetscInt a = 0; a < n_ && !rebuild; ++a)
    if (!(aux_.h[a] < verlet_.Coverage(a, disp_[a], d_max_))) rebuild = true;
  if (rebuild) {
    PetscCall(RebuildNeighbours(true));
    ghosted_list_r_ = false;
  }
  ghosted_uncovered_ = false;
  // The equation of state of every local particle (a ghost's P and c enter its pairs); the
  // switch factors of the owned ones only (a ghost's come from its owner).
  EquationOfState(y);
  OwnedPasses passes(this, owned, k);
  SwitchFactors(y);
  PetscFunctionReturn(0);
}

PetscErrorCode Hydro::GhostedSignalVelocities(const double *y, const PetscInt *owned, PetscInt k) {
  PetscFunctionBeginUser;
  OwnedPasses passes(this, owned, k);
  PetscCall(SignalVelocities(y));
  PetscFunctionReturn(0);
}

PetscErrorCode Hydro::GhostedMatrices(const double *y, const PetscInt *owned, PetscInt k) {
  PetscFunctionBeginUser;
  if (opts_.static_medium || !prepare_) PetscFunctionReturn(0);
  PetscCall(PetscLogEventBegin(ev_force, 0, 0, 0, 0));
  OwnedPasses passes(this, owned, k);
  PetscCall((this->*prepare_)(y));
  PetscCall(PetscLogEventEnd(ev_force, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

PetscErrorCode Hydro::GhostedForces(const double *y, const PetscInt *owned, PetscInt k, double *f) {
  PetscFunctionBeginUser;
  ++rhs_calls_;
  for (PetscInt i = 0; i < k; ++i) {
    const PetscInt a = owned[i];
    PetscCheck(aux_.pressure[a] >= 0 && std::isfinite(aux_.pressure[a]), PETSC_COMM_SELF,
               PETSC_ERR_FP,
               "Particle %" PetscInt_FMT " (local) has pressure %g (internal energy %g): the "
               "integration has gone unstable or the input is bad",
               a, aux_.pressure[a], energy_[a]);
  }
  PetscCall(PetscLogEventBegin(ev_force, 0, 0, 0, 0));
  if (opts_.static_medium) {
    for (PetscInt i = 0; i < k; ++i) {
      std::fill(f + (size_t)owned[i] * layout_.bs, f + (size_t)(owned[i] + 1) * layout_.bs, 0.0);
      aux_.v_sig[owned[i]] = 2 * aux_.sound_speed[owned[i]];
    }
  } else {
    OwnedPasses passes(this, owned, k);
    (this->*force_)(y, f);
  }
  PetscCall(PetscLogEventEnd(ev_force, 0, 0, 0, 0));
  rhs_state_valid_ = false;
  PetscFunctionReturn(0);
}

PetscErrorCode Hydro::GhostedSwitches(const double *y, const PetscInt *owned, PetscInt k, double *f) {
  PetscFunctionBeginUser;
  if (opts_.static_medium || !(layout_.HasAlpha() || layout_.HasAlphaU())) PetscFunctionReturn(0);
  PetscCall(PetscLogEventBegin(ev_force, 0, 0, 0, 0));
  OwnedPasses passes(this, owned, k);
  if (layout_.HasAlpha()) (this->*switch_pass_)(y, f);
  if (layout_.HasAlphaU()) (this->*conduction_switch_pass_)(y, f);
  PetscCall(PetscLogEventEnd(ev_force, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

}  // namespace sphark
