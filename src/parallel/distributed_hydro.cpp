// The distributed SPH right-hand side (include/sphark/distributed_hydro.hpp): the ghost pattern
// (a PetscSF from the owned particles to the local set), its validity test, the exchanges
// between the phases of Hydro's ghosted evaluation (src/physics/hydro_ghosts.cpp), and the
// global reductions of the CFL limit.
#include "sphark/distributed_hydro.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

namespace sphark {

namespace {

PetscLogEvent ev_exchange = 0, ev_pattern = 0;

PetscErrorCode RegisterEvents() {
  static bool done = false;
  PetscFunctionBeginUser;
  if (!done) {
    PetscClassId id;
    PetscCall(PetscClassIdRegister("SPHParallel", &id));
    PetscCall(PetscLogEventRegister("SPHGhostExchange", id, &ev_exchange));
    PetscCall(PetscLogEventRegister("SPHGhostPattern", id, &ev_pattern));
    done = true;
  }
  PetscFunctionReturn(0);
}

// Rounding margins of the validity test (relative, and absolute in units of the box).
constexpr double kRel = kGhostMargin;
// At most this many pattern builds within one evaluation (each widens the layer to the h just
// found; the first evaluation may need two or three).
constexpr int kMaxAttempts = 8;
// A new layer is made thick enough for this many calls at the recent pace of the particles.
constexpr double kLayerCalls = 16;

}  // namespace

DistributedHydro::~DistributedHydro() {
  PetscBool finalised = PETSC_FALSE;
  (void)PetscFinalized(&finalised);
  if (finalised) return;
  (void)PetscSFDestroy(&sf_);
  if (unit_state_ != MPI_DATATYPE_NULL) MPI_Type_free(&unit_state_);
  if (unit3_ != MPI_DATATYPE_NULL) MPI_Type_free(&unit3_);
  if (unit_iad_ != MPI_DATATYPE_NULL) MPI_Type_free(&unit_iad_);
}

PetscErrorCode DistributedHydro::Setup(MPI_Comm comm, Hydro *local, const HydroOptions &opts,
                                       const Box &box, const StateLayout &layout,
                                       const std::vector<double> &mass,
                                       const std::vector<std::int64_t> &gid) {
  PetscFunctionBeginUser;
  PetscCall(RegisterEvents());
  comm_ = comm;
  PetscCallMPI(MPI_Comm_rank(comm, &rank_));
  PetscCallMPI(MPI_Comm_size(comm, &size_));
  local_ = local;
  opts_ = opts;
  box_ = box;
  layout_ = layout;
  factor_ = 1 + std::max(opts.neighbour_skin, 0.15);
  {
    Kernel kernel;
    PetscCall(Kernel::Create(opts.kernel, box.dim, &kernel));
    eta_ = EtaFor(opts, kernel);
  }
  mass_own_ = mass;
  gid_own_ = gid;
  n_own_ = (PetscInt)mass.size();
  h_own_.assign(n_own_, 0.0);
  v_sig_own_.assign(n_own_, 0.0);
  have_h_ = false;
  built_ = false;
  last_valid_ = false;
  if (unit_state_ == MPI_DATATYPE_NULL) {
    PetscCallMPI(MPI_Type_contiguous(layout.bs, MPI_DOUBLE, &unit_state_));
    PetscCallMPI(MPI_Type_commit(&unit_state_));
    PetscCallMPI(MPI_Type_contiguous(3, MPI_DOUBLE, &unit3_));
    PetscCallMPI(MPI_Type_commit(&unit3_));
  }
  if (unit_iad_ != MPI_DATATYPE_NULL) PetscCallMPI(MPI_Type_free(&unit_iad_));
  if (opts.scheme == Scheme::kIad) {
    PetscCallMPI(MPI_Type_contiguous(IadValues(), MPI_DOUBLE, &unit_iad_));
    PetscCallMPI(MPI_Type_commit(&unit_iad_));
  }
  PetscFunctionReturn(0);
}

double DistributedHydro::ghost_bytes_per_rhs() const {
  // The state row, h rho Omega, the switch factor (Balsara's, or alpha times it), with the
  // time-dependent switch the acceleration (3 values), with IAD the matrix (and gradient).
  const double per = 8.0 * (layout_.bs + 3 + (opts_.av_switch != ViscositySwitch::kNone ? 1 : 0) +
                            (layout_.HasAlpha() ? 3 : 0) + IadValues());
  return per * (double)ghosts();
}

std::vector<double> DistributedHydro::Costs() const {
  std::vector<double> cost(n_own_, 1.0);
  if (!have_h_ || n_loc_ == 0 || local_->size() != n_loc_) return cost;
  for (PetscInt i = 0; i < n_own_; ++i)
    cost[i] = std::max<double>(1, local_->list_end(owned_local_[i]) - local_->list_begin(owned_local_[i]));
  return cost;
}

PetscErrorCode DistributedHydro::View(bool per_rank) const {
  PetscFunctionBeginUser;
  double in[4] = {(double)n_own_, (double)ghosts(), -(double)n_own_, -(double)ghosts()}, mx[4], sum[2];
  PetscCallMPI(MPI_Allreduce(in, mx, 4, MPI_DOUBLE, MPI_MAX, comm_));
  PetscCallMPI(MPI_Allreduce(in, sum, 2, MPI_DOUBLE, MPI_SUM, comm_));
  double bytes = ghost_bytes_per_rhs();
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &bytes, 1, MPI_DOUBLE, MPI_SUM, comm_));
  PetscCall(PetscPrintf(comm_,
                        "parallel: %d ranks, owned %.0f..%.0f, ghosts %.0f..%.0f (%.0f in all, %.1f%% of "
                        "the particles), %" PetscInt_FMT " ghost pattern builds, %.4g bytes exchanged per F\n",
                        size_, -mx[2], mx[0], -mx[3], mx[1], sum[1], 100 * sum[1] / std::max(sum[0], 1.0),
                        builds_, bytes));
  if (per_rank) {
    char lo[96] = "", hi[96] = "";
    for (int k = 0, m = 0, p = 0; k < box_.dim; ++k) {
      m += snprintf(lo + m, sizeof(lo) - m, "%s%.6g", k ? " " : "", bounds_[k]);
      p += snprintf(hi + p, sizeof(hi) - p, "%s%.6g", k ? " " : "", bounds_[3 + k]);
    }
    PetscCall(PetscSynchronizedPrintf(comm_,
                                      "  rank %d: owned %" PetscInt_FMT " ghosts %" PetscInt_FMT
                                      " box [%s] - [%s] layer %.6g (smallest %.6g)\n",
                                      rank_, n_own_, ghosts(), lo, hi, bounds_[6], layer_min_));
    PetscCall(PetscSynchronizedFlush(comm_, PETSC_STDOUT));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode DistributedHydro::Broadcast(MPI_Datatype unit, const void *root, void *leaf) {
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(ev_exchange, 0, 0, 0, 0));
  PetscCall(PetscSFBcastBegin(sf_, unit, root, leaf, MPI_REPLACE));
  PetscCall(PetscSFBcastEnd(sf_, unit, root, leaf, MPI_REPLACE));
  PetscCall(PetscLogEventEnd(ev_exchange, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

PetscErrorCode DistributedHydro::BroadcastDensities() {
  PetscFunctionBeginUser;
  HydroAuxiliaries &aux = local_->ghosted_aux();
  send3_.resize(3 * (size_t)n_own_);
  for (PetscInt i = 0; i < n_own_; ++i) {
    const PetscInt l = owned_local_[i];
    send3_[3 * (size_t)i] = aux.h[l];
    send3_[3 * (size_t)i + 1] = aux.rho[l];
    send3_[3 * (size_t)i + 2] = aux.omega[l];
  }
  PetscCall(Broadcast(unit3_, send3_.data(), recv3_.data()));
  for (PetscInt l = 0; l < n_loc_; ++l) {
    aux.h[l] = recv3_[3 * (size_t)l];
    aux.rho[l] = recv3_[3 * (size_t)l + 1];
    aux.omega[l] = recv3_[3 * (size_t)l + 2];
  }
  PetscFunctionReturn(0);
}

PetscErrorCode DistributedHydro::SwitchRates(const PetscInt *set, PetscInt k) {
  PetscFunctionBeginUser;
  if (!(layout_.HasAlpha() || layout_.HasAlphaU()) || opts_.static_medium) PetscFunctionReturn(0);
  const int d = box_.dim, bs = layout_.bs;
  if (layout_.HasAlpha()) {  // the ghosts' accelerations from their owners (the switch's div a)
    send3_.assign(3 * (size_t)n_own_, 0.0);
    for (PetscInt i = 0; i < n_own_; ++i)
      for (int j = 0; j < d; ++j) send3_[3 * (size_t)i + j] = f_loc_[(size_t)owned_local_[i] * bs + layout_.v + j];
    PetscCall(Broadcast(unit3_, send3_.data(), recv3_.data()));
    for (PetscInt l = 0; l < n_loc_; ++l)
      for (int j = 0; j < d; ++j) f_loc_[(size_t)l * bs + layout_.v + j] = recv3_[3 * (size_t)l + j];
  }
  const PetscErrorCode ierr = n_loc_ > 0 ? local_->GhostedSwitches(y_loc_.data(), set, k, f_loc_.data()) : 0;
  PetscCall(Agree(ierr, "The switches' rates"));
  PetscFunctionReturn(0);
}

PetscErrorCode DistributedHydro::Agree(PetscErrorCode ierr, const char *what) {
  PetscFunctionBeginUser;
  int mine = ierr ? 1 : 0, any = 0;
  PetscCallMPI(MPI_Allreduce(&mine, &any, 1, MPI_INT, MPI_MAX, comm_));
  if (ierr) PetscCall(ierr);
  PetscCheck(!any, PETSC_COMM_SELF, PETSC_ERR_LIB, "%s failed on another MPI rank (its message says why)", what);
  PetscFunctionReturn(0);
}

// The pattern for the owned particles' positions in y and ghost-layer radii radius (one per
// owned particle): every rank's bounding box and largest radius to all, each owned particle
// exported to every rank whose box lies within max(R_rank, R_b) of it, the receivers' leaves
// sorted by global index together with their owned particles.
PetscErrorCode DistributedHydro::BuildPattern(const double *y, const std::vector<double> &radius) {
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(ev_pattern, 0, 0, 0, 0));
  const int d = box_.dim, bs = layout_.bs;
  std::vector<double> xw(3 * (size_t)n_own_, 0.0);
  for (PetscInt i = 0; i < n_own_; ++i)
    for (int k = 0; k < d; ++k) xw[3 * (size_t)i + k] = box_.wrap(k, y[(size_t)i * bs + layout_.r + k]);
  GhostPattern p;
  PetscCall(BuildGhostPattern(comm_, box_, xw.data(), radius, gid_own_, &p));
  PetscCall(PetscSFDestroy(&sf_));
  sf_ = p.sf;
  p.sf = nullptr;
  owned_local_ = std::move(p.owned_local);
  std::copy(p.bounds, p.bounds + 8, bounds_);
  layer_min_ = p.layer_min;
  n_loc_ = (PetscInt)p.gid.size();
  // The local set's masses and, when known, smoothing lengths (the next lists' radii).
  std::vector<double> mass_loc(n_loc_), h_loc(n_loc_);
  PetscCall(PetscSFBcastBegin(sf_, MPI_DOUBLE, mass_own_.data(), mass_loc.data(), MPI_REPLACE));
  PetscCall(PetscSFBcastEnd(sf_, MPI_DOUBLE, mass_own_.data(), mass_loc.data(), MPI_REPLACE));
  if (have_h_) {
    PetscCall(PetscSFBcastBegin(sf_, MPI_DOUBLE, h_own_.data(), h_loc.data(), MPI_REPLACE));
    PetscCall(PetscSFBcastEnd(sf_, MPI_DOUBLE, h_own_.data(), h_loc.data(), MPI_REPLACE));
  }
  PetscErrorCode ierr = 0;
  if (n_loc_ > 0) {
    ierr = local_->Setup(opts_, box_, mass_loc, layout_, true);
    if (!ierr && have_h_) local_->SetSmoothingLengthGuess(h_loc);
  }
  PetscCall(Agree(ierr, "The set-up of the local particles"));
  y_loc_.assign((size_t)n_loc_ * bs, 0.0);
  f_loc_.assign((size_t)n_loc_ * bs, 0.0);
  recv3_.assign(3 * (size_t)n_loc_, 0.0);
  recv1_.assign(n_loc_, 0.0);
  radius0_ = radius;
  x0_.assign((size_t)n_own_ * d, 0.0);
  for (PetscInt i = 0; i < n_own_; ++i)
    for (int k = 0; k < d; ++k) x0_[(size_t)i * d + k] = y[(size_t)i * bs + layout_.r + k];
  built_ = true;
  estimated_ = !have_h_;
  ++builds_;
  calls_ = 0;
  PetscCall(PetscLogEventEnd(ev_pattern, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

// The pattern valid at y: rebuilt when the layer may no longer hold every pair (below); *D the
// largest displacement of any particle since the build (0 after a new build). Collective.
PetscErrorCode DistributedHydro::EnsurePattern(const double *y, double *D_out) {
  PetscFunctionBeginUser;
  const int d = box_.dim, bs = layout_.bs;
  // The largest displacement since the build (unwrapped positions: an upper bound of the move
  // on the torus) and the smallest slack R_i - h_i of the last h, over all ranks.
  auto displacement = [&]() {
    double dmax = 0;
    for (PetscInt i = 0; i < n_own_; ++i) {
      double s = 0;
      for (int k = 0; k < d; ++k) {
        const double u = y[(size_t)i * bs + layout_.r + k] - x0_[(size_t)i * d + k];
        s += u * u;
      }
      dmax = std::max(dmax, std::sqrt(s));
    }
    return dmax;
  };
  double in[3] = {0, -INFINITY, built_ ? 0.0 : 1.0}, red[3];
  if (built_) {
    in[0] = displacement();
    for (PetscInt i = 0; i < n_own_; ++i) in[1] = std::max(in[1], -(radius0_[i] - reach_ * h_own_[i]));
  }
  PetscCallMPI(MPI_Allreduce(in, red, 3, MPI_DOUBLE, MPI_MAX, comm_));
  double D = red[0];
  // Rebuild before the layer is used up (the margin lets this call's h grow a little).
  const double slack = -red[1];
  // A layer from the first estimate of h (no h known at its build) is rebuilt around the
  // solved h at the next call: the estimate errs on the thick side.
  if (red[2] > 0 || estimated_ || !(2 * D * (1 + kRel) < 0.8 * slack)) {
    std::vector<double> radius(n_own_);
    if (have_h_) {
      // The layer holds the pairs for the next kLayerCalls calls at the pace of the last
      // pattern's calls (at most h more than the Verlet radius): fewer builds, more ghosts.
      if (built_ && calls_ > 0) move_per_call_ = D / calls_;
      for (PetscInt i = 0; i < n_own_; ++i)
        radius[i] = factor_ * reach_ * h_own_[i] + std::min(h_own_[i], 2 * kLayerCalls * move_per_call_);
    } else {
      // No h yet: twice eta (m / <rho>)^(1/d) with the mean density of the box; an evaluation
      // that finds a larger h widens the layer and starts again (below).
      double vol = 1, mass = 0;
      for (int k = 0; k < d; ++k) vol *= box_.len[k];
      for (double m : mass_own_) mass += m;
      PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &mass, 1, MPI_DOUBLE, MPI_SUM, comm_));
      const double eta = eta_;
      for (PetscInt i = 0; i < n_own_; ++i)
        radius[i] = 2 * factor_ * eta * std::pow(mass_own_[i] / (mass / vol), 1.0 / d);
    }
    PetscCall(BuildPattern(y, radius));
    D = 0;
  }
  *D_out = D;
  PetscFunctionReturn(0);
}

PetscErrorCode DistributedHydro::Evaluate(const double *y, double *f, bool forces) {
  PetscFunctionBeginUser;
  const int bs = layout_.bs;
  last_valid_ = false;
  double D = 0;
  PetscCall(EnsurePattern(y, &D));
  ++calls_;
  for (int attempt = 0;; ++attempt) {
    PetscCall(Broadcast(unit_state_, y, y_loc_.data()));
    PetscErrorCode ierr = 0;
    if (n_loc_ > 0) ierr = local_->GhostedDensity(y_loc_.data(), owned_local_.data(), n_own_);
    // The layer must hold every pair at the h just solved: h_i + 2 D < R_i on every rank. A
    // failed h solve on an early attempt may be a layer too thin: it widens the layer too.
    int bad = 0;
    if (!ierr)
      for (PetscInt i = 0; i < n_own_; ++i) {
        const double h = local_->ghosted_aux().h[owned_local_[i]];
        if (!(reach_ * h + 2 * D * (1 + kRel) < radius0_[i] * (1 - kRel))) bad = 1;
      }
    int flags[2] = {ierr ? 1 : 0, bad}, any[2];
    PetscCallMPI(MPI_Allreduce(flags, any, 2, MPI_INT, MPI_MAX, comm_));
    if (!any[0] && !any[1]) break;
    if (attempt + 1 >= kMaxAttempts || (any[0] && attempt >= 2)) {
      if (ierr) PetscCall(ierr);
      PetscCheck(!any[0], PETSC_COMM_SELF, PETSC_ERR_LIB,
                 "The density pass failed on another MPI rank (its message says why)");
      SETERRQ(PETSC_COMM_SELF, PETSC_ERR_PLIB,
              "The ghost layer did not cover the smoothing lengths after %d rebuilds", attempt + 1);
    }
    // A new layer: R = factor h at the h just found (twice the old radius where it failed).
    std::vector<double> radius(n_own_);
    for (PetscInt i = 0; i < n_own_; ++i) {
      const double h = ierr ? 0 : local_->ghosted_aux().h[owned_local_[i]];
      radius[i] = std::max(any[0] ? 2 * radius0_[i] : 0.0, std::isfinite(h) ? factor_ * (reach_ * h + 2 * D) : 2 * radius0_[i]);
    }
    PetscCall(BuildPattern(y, radius));
    D = 0;
  }
  // The ghosts' h, rho, Omega from their owners.
  HydroAuxiliaries &aux = local_->ghosted_aux();
  PetscCall(BroadcastDensities());
  PetscErrorCode ierr = n_loc_ > 0 ? local_->GhostedState(y_loc_.data(), owned_local_.data(), n_own_) : 0;
  PetscCall(Agree(ierr, "The equation of state"));
  if (opts_.av_switch != ViscositySwitch::kNone) {  // the ghosts' switch factors (x alpha)
    std::vector<double> &sw = local_->ghosted_switch();
    send1_.resize(n_own_);
    for (PetscInt i = 0; i < n_own_; ++i) send1_[i] = sw[owned_local_[i]];
    PetscCall(Broadcast(MPI_DOUBLE, send1_.data(), recv1_.data()));
    for (PetscInt l = 0; l < n_loc_; ++l) sw[l] = recv1_[l];
  }
  for (PetscInt i = 0; i < n_own_; ++i) h_own_[i] = aux.h[owned_local_[i]];
  have_h_ = true;
  ++evaluations_;
  if (!forces) PetscFunctionReturn(0);
  if (unit_iad_ != MPI_DATATYPE_NULL && !opts_.static_medium) {
    // -sph_scheme iad: the owned particles' matrices C_a (sums over their gather sets, which a
    // ghost's copy holds only in part) and reconstructed gradients, then the ghosts' from
    // their owners.
    ierr = n_loc_ > 0 ? local_->GhostedMatrices(y_loc_.data(), owned_local_.data(), n_own_) : 0;
    PetscCall(Agree(ierr, "The IAD matrix pass"));
    constexpr int kMat = 9;
    const int nv = IadValues();
    const bool grad = nv > kMat;
    std::vector<double> &C = local_->ghosted_iad_matrices(), &G = local_->ghosted_iad_gradients();
    send_iad_.resize((size_t)nv * n_own_);
    recv_iad_.resize((size_t)nv * n_loc_);
    for (PetscInt i = 0; i < n_own_; ++i) {
      const size_t l = (size_t)owned_local_[i];
      std::copy(&C[kMat * l], &C[kMat * (l + 1)], &send_iad_[(size_t)nv * i]);
      if (grad) std::copy(&G[kMat * l], &G[kMat * (l + 1)], &send_iad_[(size_t)nv * i + kMat]);
    }
    PetscCall(Broadcast(unit_iad_, send_iad_.data(), recv_iad_.data()));
    for (size_t l = 0; l < (size_t)n_loc_; ++l) {
      std::copy(&recv_iad_[nv * l], &recv_iad_[nv * l + kMat], &C[kMat * l]);
      if (grad) std::copy(&recv_iad_[nv * l + kMat], &recv_iad_[nv * (l + 1)], &G[kMat * l]);
    }
  }
  ierr = n_loc_ > 0 ? local_->GhostedForces(y_loc_.data(), owned_local_.data(), n_own_, f_loc_.data()) : 0;
  PetscCall(Agree(ierr, "The force pass"));
  PetscCall(SwitchRates(owned_local_.data(), n_own_));
  for (PetscInt i = 0; i < n_own_; ++i) {
    const PetscInt l = owned_local_[i];
    std::copy(&f_loc_[(size_t)l * bs], &f_loc_[(size_t)(l + 1) * bs], &f[(size_t)i * bs]);
    v_sig_own_[i] = local_->ghosted_aux().v_sig[l];
  }
  last_y_.assign(y, y + (size_t)n_own_ * bs);
  last_valid_ = true;
  PetscFunctionReturn(0);
}

PetscErrorCode DistributedHydro::Rhs(const double *y, double *f) {
  PetscFunctionBeginUser;
  PetscCall(Evaluate(y, f, true));
  PetscFunctionReturn(0);
}

PetscErrorCode DistributedHydro::Auxiliaries(const double *y, HydroAuxiliaries *out) {
  PetscFunctionBeginUser;
  PetscCall(Evaluate(y, nullptr, false));
  if (out) LastAuxiliaries(out);
  PetscFunctionReturn(0);
}

void DistributedHydro::LastAuxiliaries(HydroAuxiliaries *out) const {
  const HydroAuxiliaries &aux = local_->ghosted_aux();
  auto pick = [&](const std::vector<double> &from, std::vector<double> *to) {
    to->resize(n_own_);
    for (PetscInt i = 0; i < n_own_; ++i) (*to)[i] = from[owned_local_[i]];
  };
  pick(aux.h, &out->h);
  pick(aux.rho, &out->rho);
  pick(aux.omega, &out->omega);
  pick(aux.pressure, &out->pressure);
  pick(aux.sound_speed, &out->sound_speed);
  out->v_sig = v_sig_own_;
}

PetscErrorCode DistributedHydro::CflTimeStep(const double *y, double *dt) {
  PetscFunctionBeginUser;
  const size_t len = (size_t)n_own_ * layout_.bs;
  // F was just evaluated at this Y on every rank: its v_sig serve (a collective decision).
  int same = last_valid_ && last_y_.size() == len && std::equal(y, y + len, last_y_.begin()), all = 0;
  PetscCallMPI(MPI_Allreduce(&same, &all, 1, MPI_INT, MPI_MIN, comm_));
  if (!all) {  // the density pass and the signal velocities, no forces
    PetscCall(Evaluate(y, nullptr, false));
    PetscErrorCode ierr = n_loc_ > 0 ? local_->GhostedSignalVelocities(y_loc_.data(), owned_local_.data(), n_own_) : 0;
    PetscCall(Agree(ierr, "The signal velocities"));
    for (PetscInt i = 0; i < n_own_; ++i) v_sig_own_[i] = local_->ghosted_aux().v_sig[owned_local_[i]];
  }
  double dt_min = INFINITY;
  for (PetscInt i = 0; i < n_own_; ++i) dt_min = std::min(dt_min, opts_.cfl * h_own_[i] / v_sig_own_[i]);
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &dt_min, 1, MPI_DOUBLE, MPI_MIN, comm_));
  *dt = dt_min;
  PetscFunctionReturn(0);
}

}  // namespace sphark
