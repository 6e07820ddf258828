// F on an active subset over MPI ranks, and the neighbour reductions of individual time steps
// (include/sphark/distributed_hydro.hpp, DistributedHydro::RhsActive; include/sphark/
// active_physics.hpp): what -ts_type kdkbins needs on several ranks.
//
// One evaluation (the exchanges through the ghost pattern's PetscSF; roots the owned
// particles, leaves the local set):
//   1. the pattern is checked (rebuilt) as for the full F, and the state rows broadcast;
//   2. each rank marks its active particles and the members of their lists (ghosts included),
//      and the marks are reduced onto the owners (MPI_MAX): the set whose h is solved is the
//      one-rank set (active particles and their list members), each member solved by its
//      owner over its own, complete list, from its own last h (Hydro::RhsActive's guess);
//   3. the owned particles' h, rho, Omega are broadcast (the ghosts' become their owners'), the
//      equation of state of the marked local set and the switch factors of the solved ones run
//      (factors broadcast); if some marked h outgrew its list, new lists and the marks again;
//   4. the force pass of the active ones; with the time-dependent viscosity switch, each
//      owned row's acceleration (new for the active, the last update's for the others) is
//      broadcast before the switch's rates.
// Every pair sum runs over the same terms in the same (global index) order as on one rank.
#include <algorithm>
#include <climits>
#include <cmath>

#include "sphark/distributed_hydro.hpp"

namespace sphark {

namespace {
constexpr double kRel = kGhostMargin;
constexpr int kMaxAttempts = 8;
}  // namespace

PetscErrorCode DistributedHydro::RhsActive(const double *y, const PetscInt *active, PetscInt k, double *f,
                                           Hydro::ActiveCost *cost) {
  PetscFunctionBeginUser;
  const int bs = layout_.bs;
  for (PetscInt i = 0; i < k; ++i)
    PetscCheck(active[i] >= 0 && active[i] < n_own_ && (i == 0 || active[i] > active[i - 1]), PETSC_COMM_SELF,
               PETSC_ERR_ARG_OUTOFRANGE, "Active particle %" PetscInt_FMT " is not in 0..%" PetscInt_FMT " or not ascending",
               active[i], n_own_ - 1);
  Hydro::ActiveCost c;
  if (!have_h_) {
    // No h yet (the lists' radii are unknown): a full evaluation, its active rows kept.
    f_scratch_.resize((size_t)n_own_ * bs);
    PetscCall(Evaluate(y, f_scratch_.data(), true));
    for (PetscInt i = 0; i < k; ++i)
      std::copy(&f_scratch_[(size_t)active[i] * bs], &f_scratch_[(size_t)(active[i] + 1) * bs], &f[(size_t)active[i] * bs]);
    c.solved = n_own_;
    if (cost) *cost = c;
    PetscFunctionReturn(0);
  }
  last_valid_ = false;
  double D = 0;
  PetscCall(EnsurePattern(y, &D));
  ++calls_;
  HydroAuxiliaries &aux = local_->ghosted_aux();
  for (int attempt = 0;; ++attempt) {
    PetscCall(Broadcast(unit_state_, y, y_loc_.data()));
    active_loc_.resize(k);
    for (PetscInt i = 0; i < k; ++i) active_loc_[i] = owned_local_[active[i]];
    // The set: marked on every rank, collected on the owners.
    mark_loc_.assign(n_loc_, 0);
    mark_own_.assign(n_own_, 0);
    PetscErrorCode ierr = n_loc_ > 0 ? local_->GhostedActiveMarks(y_loc_.data(), active_loc_.data(), k, mark_loc_.data()) : 0;
    PetscCall(Agree(ierr, "The neighbour lists of the active set"));
    PetscCall(PetscSFReduceBegin(sf_, MPI_INT, mark_loc_.data(), mark_own_.data(), MPI_MAX));
    PetscCall(PetscSFReduceEnd(sf_, MPI_INT, mark_loc_.data(), mark_own_.data(), MPI_MAX));
    solve_loc_.clear();
    for (PetscInt i = 0; i < n_own_; ++i)
      if (mark_own_[i]) solve_loc_.push_back(owned_local_[i]);
    const PetscInt ns = (PetscInt)solve_loc_.size();
    ierr = ns > 0 ? local_->GhostedActiveDensity(y_loc_.data(), solve_loc_.data(), ns) : 0;
    // The layer must hold every pair at the h just solved (as the full F checks).
    int bad = 0;
    if (!ierr)
      for (PetscInt i = 0; i < n_own_; ++i)
        if (mark_own_[i]) {
          const double h = aux.h[owned_local_[i]];
          if (!(reach_ * h + 2 * D * (1 + kRel) < radius0_[i] * (1 - kRel))) bad = 1;
        }
    int flags[2] = {ierr ? 1 : 0, bad}, any[2];
    PetscCallMPI(MPI_Allreduce(flags, any, 2, MPI_INT, MPI_MAX, comm_));
    if (any[0] || any[1]) {
      if (attempt + 1 >= kMaxAttempts || (any[0] && attempt >= 2)) {
        if (ierr) PetscCall(ierr);
        PetscCheck(!any[0], PETSC_COMM_SELF, PETSC_ERR_LIB,
                   "The density pass failed on another MPI rank (its message says why)");
        SETERRQ(PETSC_COMM_SELF, PETSC_ERR_PLIB,
                "The ghost layer did not cover the smoothing lengths after %d rebuilds", attempt + 1);
      }
      // A new layer around the h just found (the others' last h; twice the old radius where
      // a solve failed), and the set again (as the full F does).
      std::vector<double> radius(n_own_);
      for (PetscInt i = 0; i < n_own_; ++i) {
        const double h = ierr ? 0 : (mark_own_[i] ? aux.h[owned_local_[i]] : h_own_[i]);
        radius[i] = std::max({any[0] ? 2 * radius0_[i] : 0.0, radius0_[i],
                              std::isfinite(h) ? factor_ * (reach_ * h + 2 * D) : 2 * radius0_[i]});
      }
      PetscCall(BuildPattern(y, radius));
      D = 0;
      continue;
    }
    for (PetscInt i = 0; i < n_own_; ++i)
      if (mark_own_[i]) h_own_[i] = aux.h[owned_local_[i]];
    // The ghosts' h, rho, Omega from their owners (the marked ones were just solved).
    PetscCall(BroadcastDensities());
    // The marked local set (this rank's pairs) and the owned ones solved here (their switch
    // factors are read by the other ranks' pairs).
    for (PetscInt i = 0; i < n_own_; ++i)
      if (mark_own_[i]) mark_loc_[owned_local_[i]] = 1;
    set_loc_.clear();
    for (PetscInt l = 0; l < n_loc_; ++l)
      if (mark_loc_[l]) set_loc_.push_back(l);
    bool rebuilt = false;
    ierr = n_loc_ > 0 ? local_->GhostedActiveState(y_loc_.data(), set_loc_.data(), (PetscInt)set_loc_.size(),
                                                   solve_loc_.data(), ns, &rebuilt)
                      : 0;
    int flag[2] = {ierr ? 1 : 0, rebuilt ? 1 : 0}, all[2];
    PetscCallMPI(MPI_Allreduce(flag, all, 2, MPI_INT, MPI_MAX, comm_));
    if (all[0]) {
      if (ierr) PetscCall(ierr);
      SETERRQ(PETSC_COMM_SELF, PETSC_ERR_LIB, "The equation of state failed on another MPI rank (its message says why)");
    }
    if (all[1]) {
      PetscCheck(attempt + 1 < kMaxAttempts, comm_, PETSC_ERR_PLIB,
                 "The neighbour lists of the active set do not cover its smoothing lengths");
      continue;  // new lists on some rank: the set again
    }
    c.solved = ns;
    for (PetscInt l : solve_loc_) c.density_pairs += local_->list_end(l) - local_->list_begin(l);
    break;
  }
  if (opts_.av_switch != ViscositySwitch::kNone) {  // the ghosts' switch factors (x alpha)
    std::vector<double> &sw = local_->ghosted_switch();
    send1_.resize(n_own_);
    for (PetscInt i = 0; i < n_own_; ++i) send1_[i] = sw[owned_local_[i]];
    PetscCall(Broadcast(MPI_DOUBLE, send1_.data(), recv1_.data()));
    for (PetscInt l = 0; l < n_loc_; ++l) sw[l] = recv1_[l];
  }
  ++evaluations_;
  // The owned rows of f as the caller has them (the switch reads the others' accelerations).
  if (layout_.HasAlpha())
    for (PetscInt i = 0; i < n_own_; ++i)
      std::copy(&f[(size_t)i * bs], &f[(size_t)(i + 1) * bs], &f_loc_[(size_t)owned_local_[i] * bs]);
  PetscErrorCode ierr = n_loc_ > 0 ? local_->GhostedForces(y_loc_.data(), active_loc_.data(), k, f_loc_.data()) : 0;
  PetscCall(Agree(ierr, "The force pass"));
  for (PetscInt l : active_loc_) c.force_pairs += local_->list_end(l) - local_->list_begin(l);
  PetscCall(SwitchRates(active_loc_.data(), k));
  for (PetscInt i = 0; i < k; ++i) {
    const PetscInt l = active_loc_[i];
    std::copy(&f_loc_[(size_t)l * bs], &f_loc_[(size_t)(l + 1) * bs], &f[(size_t)active[i] * bs]);
    v_sig_own_[active[i]] = aux.v_sig[l];
  }
  if (cost) *cost = c;
  PetscFunctionReturn(0);
}

PetscErrorCode DistributedHydro::PartnerMax(const int *value, const PetscInt *targets, PetscInt k, int *out) {
  PetscFunctionBeginUser;
  int_loc_.assign(n_loc_, INT_MIN);
  PetscCall(PetscSFBcastBegin(sf_, MPI_INT, value, int_loc_.data(), MPI_REPLACE));
  PetscCall(PetscSFBcastEnd(sf_, MPI_INT, value, int_loc_.data(), MPI_REPLACE));
#pragma omp parallel for schedule(dynamic, 64) if (k >= 128)
  for (PetscInt i = 0; i < k; ++i) out[i] = PartnerMaxOf(*local_, owned_local_[targets[i]], int_loc_.data());
  PetscFunctionReturn(0);
}

PetscErrorCode DistributedHydro::PartnerMark(const PetscInt *sources, PetscInt k, char *mark) {
  PetscFunctionBeginUser;
  int_loc_.assign(n_loc_, 0);
  int_own_.assign(n_own_, 0);
  for (PetscInt i = 0; i < k; ++i) ForEachPartner(*local_, owned_local_[sources[i]], [&](PetscInt b) { int_loc_[b] = 1; });
  PetscCall(PetscSFReduceBegin(sf_, MPI_INT, int_loc_.data(), int_own_.data(), MPI_MAX));
  PetscCall(PetscSFReduceEnd(sf_, MPI_INT, int_loc_.data(), int_own_.data(), MPI_MAX));
  for (PetscInt i = 0; i < n_own_; ++i)
    if (int_own_[i]) mark[i] = 1;
  PetscFunctionReturn(0);
}

PetscErrorCode DistributedHydro::SpreadMax(const int *value, const int *floor, const PetscInt *sources, PetscInt k,
                                           int *out, std::vector<PetscInt> *touched) {
  PetscFunctionBeginUser;
  floor_loc_.assign(n_loc_, INT_MAX);  // the ghosts' floors from their owners
  PetscCall(PetscSFBcastBegin(sf_, MPI_INT, floor, floor_loc_.data(), MPI_REPLACE));
  PetscCall(PetscSFBcastEnd(sf_, MPI_INT, floor, floor_loc_.data(), MPI_REPLACE));
  int_loc_.assign(n_loc_, INT_MIN);
  int_own_.assign(n_own_, INT_MIN);
  source_loc_.resize(k);
  source_value_.resize(k);
  for (PetscInt i = 0; i < k; ++i) {
    source_loc_[i] = owned_local_[sources[i]];
    source_value_[i] = value[sources[i]];
  }
  if (n_loc_ > 0) SpreadMaxOver(*local_, source_loc_.data(), source_value_.data(), k, floor_loc_.data(), int_loc_.data(), nullptr);
  PetscCall(PetscSFReduceBegin(sf_, MPI_INT, int_loc_.data(), int_own_.data(), MPI_MAX));
  PetscCall(PetscSFReduceEnd(sf_, MPI_INT, int_loc_.data(), int_own_.data(), MPI_MAX));
  for (PetscInt i = 0; i < n_own_; ++i)
    if (int_own_[i] != INT_MIN) {
      if (out[i] == INT_MIN) touched->push_back(i);
      out[i] = std::max(out[i], int_own_[i]);
    }
  PetscFunctionReturn(0);
}

}  // namespace sphark
