// The SPH right-hand side on an active subset (include/sphark/hydro.hpp, Hydro::RhsActive): the
// derivatives of k active particles for individual time steps (include/sphark/rate_classes.hpp),
// at a cost proportional to k and their neighbours, not to N.
//
// What an active particle's derivative needs (Price 2012, J. Comput. Phys. 231, 759, eqs. 35
// and 38): h, rho, Omega, P and c of itself and of every b it pairs with (r_ab < h_a or
// r_ab < h_b), which are all in its Verlet list (the lists are symmetric: list(a) holds every b
// with r_ab < max(R_a, R_b) at the build). So the set solved is the active particles and the
// members of their lists; each member's h is solved from y over its own list, exactly as the
// full pass does (the Newton iterations start from the last h, so the two agree to the h
// tolerance, not bit for bit). Nothing is taken from an earlier call but that starting guess:
// the result is a function of y. Neighbours' densities are neither frozen nor drifted: they are
// recomputed at the positions y gives them (in a multirate step, the slow particles' positions
// at that stage).
//
// Switches: SPHENIX's conductivity switch (-sph_ac_switch sphenix) needs rho and u of the set
// only, so its rate is a function of y as the rest. The Cullen & Dehnen (2010) viscosity switch
// needs div a over each active particle's gather set, so the accelerations of its neighbours:
// those the caller leaves in the other rows of f (others_in_f; kdkbins: each particle's last
// kick, as SWIFT's time bins use), so that term is a function of y and of those rows.
//
// Lists: the skin test and a rebuild work on the whole particle set (a rebuild is O(N log N),
// amortised over the calls the skin allows); the lists stay valid across classes because one
// set of lists serves every particle.
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cmath>

#include "sphark/hydro.hpp"

namespace sphark {

extern PetscLogEvent ev_density, ev_force;  // src/physics/hydro.cpp

namespace {
// Below this many particles in the set its h solves run on one thread (each costs microseconds:
// as kMinParallelForces, src/physics/hydro_work.hpp).
constexpr PetscInt kMinParallelActive = 512;
}  // namespace

PetscErrorCode Hydro::RhsActive(const double *y, const PetscInt *active, PetscInt k, double *f,
                                ActiveCost *cost, bool others_in_f) {
  PetscFunctionBeginUser;
  // The switch's d alpha/dt needs the accelerations of every gather neighbour, which an active
  // subset does not compute: the caller's f holds them (their last update), or it is refused.
  PetscCheck(!layout_.HasAlpha() || others_in_f, PETSC_COMM_SELF, PETSC_ERR_SUP,
             "-sph_av_switch cullen-dehnen works with individual time steps only in -ts_type "
             "kdkbins (the neighbours' accelerations from their last kick): use kdkbins, a "
             "single-rate integrator, or -sph_av_switch balsara");
  // The IAD matrices of a pair's both particles need the densities of all their neighbours.
  PetscCheck(opts_.scheme == Scheme::kClassic, PETSC_COMM_SELF, PETSC_ERR_SUP,
             "-sph_scheme iad does not work with individual time steps (F on an active subset) "
             "yet: use a single-rate integrator, or -sph_scheme classic");
  for (PetscInt i = 0; i < k; ++i)
    PetscCheck(active[i] >= 0 && active[i] < n_, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
               "Active particle %" PetscInt_FMT " is not in 0..%" PetscInt_FMT, active[i], n_ - 1);
  ++rhs_calls_;
  // Without an h for every particle (the first call), the list radii would be unknown: one full
  // density pass sets them.
  if (!h_valid_) PetscCall(DensityPass(y));
  PetscCall(PrepareNeighbours(y));
  if ((PetscInt)active_stamp_.size() != n_) active_stamp_.assign(n_, -1);
  const bool summation = opts_.density == DensityMethod::kSummation;
  ActiveCost c;
  for (int attempt = 0;; ++attempt) {
    // The set: the members of the active particles' lists (each list holds its particle), in
    // index order. Marked by threads (every store to a particle's stamp writes the same
    // generation), then gathered in one stream over the stamps; each particle's results do not
    // depend on the order of the set.
    const PetscInt gen = ++active_generation_;
    PetscInt *const stamp = active_stamp_.data();
    c = ActiveCost();
    PetscInt force_pairs = 0;
#pragma omp parallel for schedule(static) if (k >= kMinParallelActive) reduction(+ : force_pairs)
    for (PetscInt i = 0; i < k; ++i) {
      const PetscInt a = active[i];
      std::atomic_ref<PetscInt>(stamp[a]).store(gen, std::memory_order_relaxed);
      force_pairs += verlet_.end(a) - verlet_.begin(a);
      for (const PetscInt *b = verlet_.begin(a); b != verlet_.end(a); ++b)
        std::atomic_ref<PetscInt>(stamp[*b]).store(gen, std::memory_order_relaxed);
    }
    c.force_pairs = force_pairs;
    active_set_.clear();
    for (PetscInt b = 0; b < n_; ++b)
      if (stamp[b] == gen) {
        active_set_.push_back(b);
        c.density_pairs += verlet_.end(b) - verlet_.begin(b);
      }
    c.solved = (PetscInt)active_set_.size();
    // h and rho of the set.
    PetscCall(PetscLogEventBegin(ev_density, 0, 0, 0, 0));
    for (ThreadWork &w : work_) {
      w.failed = 0;
      w.uncovered = false;
    }
    const PetscInt ns = c.solved;
    // The set's list distances, written by its h solves for the passes over the set below.
    if (summation && list_r_.size() < (size_t)verlet_.entries()) list_r_.resize(verlet_.entries());
    store_list_r_ = summation;
#pragma omp parallel if (ns >= kMinParallelActive)
    {
      const int t = omp_get_thread_num();
      ThreadWork &w = work_[t];
#pragma omp for schedule(dynamic, 32)
      for (PetscInt i = 0; i < ns; ++i) {
        const PetscInt a = active_set_[i];
        if (summation) {
          if (!w.failed && (this->*solve_)(a, t, aux_.h[a])) w.failed = 2;
        } else {
          ContinuityDensity(y, a, t);
        }
      }
    }
    store_list_r_ = false;
    PetscCall(PetscLogEventEnd(ev_density, 0, 0, 0, 0));
    bool uncovered = false;
    PetscCall(DensityPassResult(&uncovered));
    if (!uncovered) break;
    // Some h outgrew its list: new lists, and the set again from them (its pairs may differ).
    PetscCheck(attempt < 2, PETSC_COMM_SELF, PETSC_ERR_PLIB,
               "The neighbour lists of the active set do not cover its smoothing lengths");
    PetscCall(RebuildNeighbours(true));
  }
  // Equation of state and switches on the set, forces on the active particles.
  // The passes below run over the set only, whose list distances are those just stored (the
  // other particles' entries are an older state's: invalid again on return).
  struct Restore {
    const PetscInt **pass, **force;
    bool *list_r_valid;
    ~Restore() {
      *pass = *force = nullptr;
      *list_r_valid = false;
    }
  } restore{&pass_set_, &force_set_, &list_r_valid_};
  list_r_valid_ = summation;
  pass_set_ = active_set_.data();
  pass_n_ = c.solved;
  ParticleState(y);
  for (PetscInt a : active_set_)
    PetscCheck(aux_.pressure[a] >= 0 && std::isfinite(aux_.pressure[a]), PETSC_COMM_SELF,
               PETSC_ERR_FP,
               "Particle %" PetscInt_FMT " has pressure %g (internal energy %g): the integration "
               "has gone unstable or the input is bad",
               a, aux_.pressure[a], energy_[a]);
  PetscCall(PetscLogEventBegin(ev_force, 0, 0, 0, 0));
  if (opts_.static_medium) {
    for (PetscInt i = 0; i < k; ++i) {
      std::fill(f + (size_t)active[i] * layout_.bs, f + (size_t)(active[i] + 1) * layout_.bs, 0.0);
      aux_.v_sig[active[i]] = 2 * aux_.sound_speed[active[i]];
    }
  } else {
    force_set_ = active;
    force_n_ = k;
    (this->*force_)(y, f);
    // The viscosity switch's rate of the active ones: their velocity gradients from y, the
    // divergence of the acceleration from f (new rows for them, the caller's for the others).
    if (layout_.HasAlpha()) (this->*switch_pass_)(y, f);
    // The conductivity switch's rate of the active ones: the Laplacian of u over their gather
    // sets (rho and u of the set), their v_sig from the force pass just done.
    if (layout_.HasAlphaU()) (this->*conduction_switch_pass_)(y, f);
  }
  PetscCall(PetscLogEventEnd(ev_force, 0, 0, 0, 0));
  if (cost) *cost = c;
  PetscFunctionReturn(0);
}

}  // namespace sphark
