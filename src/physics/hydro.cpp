// The orchestration of the SPH right-hand side (include/sphark/hydro.hpp for the physics, the
// schemes' pair functions in src/physics/schemes/<scheme>/):
//
//   1. wrap positions into the box (a copy; Y is never changed); keep the Verlet (1967) lists
//      of the last call if the skin criterion allows (include/sphark/verlet_list.hpp), else
//      rebuild them (k-d tree, radius (1 + skin) h);
//   2. density pass: per particle, h and rho by Newton-Raphson
//      (src/physics/hydro_smoothing_length.cpp);
//   3. pressures, sound speeds and the switches; 4. the force pass, one visit per pair in its
//      list (src/physics/hydro_forces.cpp).
//
// Purity. The result must not depend on whether the lists were reused: every sum runs over a
// list sorted by particle index, and terms outside the kernel support are exact zeros, so any
// list that covers the support gives the same bits; the sums are taken in fixed lanes
// (src/physics/lane_sums.hpp), so the vector width does not matter either. The initial guesses
// for h depend on Y alone: particles are taken along a Morton curve of the current positions in
// chunks of 32; a chunk's first particle starts from the distance to its k-th nearest neighbour,
// the others from their predecessor's converged h. Every particle's result is computed by one
// thread: results do not depend on the number of threads either.
#include "sphark/hydro.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <numeric>
#include <type_traits>
#include <utility>

#include "kernels/kernel_fixed.hpp"

namespace sphark {

// Below this many particles the loops run on one thread: a parallel region costs more than it
// saves.
constexpr PetscInt kMinParallel = 4096;
// Particles per unit of work in the density pass (see DensityPass).
constexpr PetscInt kChunk = 32;
// Chunks a thread takes at a time in the density pass (see DensityPass).
constexpr PetscInt kChunksPerGrab = 8;
// List radius (1 + skin) h with skin at least this (also with -sph_neighbour_skin 0, which
// rebuilds at every call).
constexpr double kMinSkin = 0.15;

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

double EtaFor(const HydroOptions &opts, const Kernel &kernel) {
  if (opts.eta > 0) return opts.eta;
  if (opts.neighbours > 0) return std::pow(opts.neighbours / UnitBallVolume(kernel.dim()), 1.0 / kernel.dim());
  return DefaultEta(kernel);
}

PetscErrorCode Hydro::Setup(const HydroOptions &opts, const Box &box,
                            const std::vector<double> &mass, const StateLayout &layout,
                            bool allow_few) {
  PetscFunctionBeginUser;
  opts_ = opts;
  box_ = box;
  layout_ = layout;
  mass_ = mass;
  n_ = (PetscInt)mass.size();
  uniform_mass_ = n_ > 0 && mass[0] > 0 ? mass[0] : 0.0;
  for (double m : mass)
    if (m != uniform_mass_) uniform_mass_ = 0.0;
  PetscCheck(n_ >= 2 || allow_few, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "SPH needs at least 2 particles; got %" PetscInt_FMT, n_);
  PetscCheck(layout.HasAlpha() == (opts.av_switch == ViscositySwitch::kCullenDehnen), PETSC_COMM_SELF,
             PETSC_ERR_ARG_INCOMP,
             "The state layout %s a viscosity alpha but the switch is %s: make the layout with "
             "has_alpha exactly for -sph_av_switch cullen-dehnen",
             layout.HasAlpha() ? "has" : "has no",
             opts.av_switch == ViscositySwitch::kCullenDehnen ? "cullen-dehnen" : "not cullen-dehnen");
  PetscCheck(layout.HasAlphaU() == (opts.ac_switch == ConductionSwitch::kSphenix), PETSC_COMM_SELF,
             PETSC_ERR_ARG_INCOMP,
             "The state layout %s a conductivity alpha_u but the conduction switch is %s: make the "
             "layout with has_alpha_u exactly for -sph_ac_switch sphenix",
             layout.HasAlphaU() ? "has" : "has no",
             opts.ac_switch == ConductionSwitch::kSphenix ? "sphenix" : "off");
  PetscCheck(!layout.HasAlphaU() || layout.HasEnergy(), PETSC_COMM_SELF, PETSC_ERR_ARG_INCOMP,
             "-sph_ac_switch sphenix needs the internal energy in the state (-sph_eos ideal)");
  PetscCall(RegisterLogEvents());
  PetscCall(Kernel::Create(opts.kernel, box.dim, &kernel_));
  BindSmoothingLength();
  BindForcePass();
  eta_ = EtaFor(opts, kernel_);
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
  disp_.assign(n_, 0.0);
  for (auto *v : {&aux_.h, &aux_.rho, &aux_.omega, &aux_.pressure, &aux_.sound_speed,
                  &aux_.v_sig, &pfac_, &energy_, &inv_h_, &dwscale_})
    v->assign(n_, 0.0);
  balsara_.assign(n_, 1.0);
  if (layout.HasAlphaU()) ac_coef_.assign(n_, 0.0);
  else ac_coef_.clear();
  PetscCheck(!opts.av_reconstruct || opts.scheme == Scheme::kIad, PETSC_COMM_SELF, PETSC_ERR_ARG_INCOMP,
             "-sph_av_reconstruct needs the linearly exact gradients of -sph_scheme iad");
  if (opts.scheme == Scheme::kIad) {
    iad_c_.assign(9 * (size_t)n_, 0.0);
    iad_pfac_.assign(n_, 0.0);
    iad_wscale_.assign(n_, 0.0);
    if (opts.av_reconstruct) iad_grad_v_.assign(9 * (size_t)n_, 0.0);
  }
  order_.resize(n_);
  std::iota(order_.begin(), order_.end(), 0);
  keys_.assign(n_, 0);
  rhs_state_.assign((size_t)n_ * layout.bs, 0.0);
  rhs_state_valid_ = false;
  radius_.assign(n_, 0.0);
  ResetHistory();
  work_.resize(omp_get_max_threads());
  PetscFunctionReturn(0);
}

void Hydro::ResetHistory() {
  verlet_.Invalidate();
  h_valid_ = false;
  rhs_state_valid_ = aux_state_valid_ = false;
  pair_lists_valid_ = false;
  list_r_valid_ = false;
  step_move_ = 0;
  calls_since_build_ = 0;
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
    // The k nearest of every particle in one tree-order sweep (KdTree::KNearestAll: each search
    // bounded by the previous one's k-th distance): the same k-th distances, bit for bit, as one
    // unbounded query per particle, in 27% fewer instructions on Sedov 3-D 32^3 (0.86 -> 0.63 G;
    // docs/multirate.md, "The shipped options: wall time and set-up"). Not value-initialised:
    // the search writes every entry.
    const size_t k = (size_t)guess_k_;
    std::unique_ptr<PetscInt[]> index(new PetscInt[(size_t)n_ * k]);
    std::unique_ptr<double[]> r2(new double[(size_t)n_ * k]);
    PetscCall(verlet_.tree().KNearestAll(guess_k_, index.get(), r2.get()));
#pragma omp parallel for schedule(static) if (n_ >= kMinParallel)
    for (PetscInt a = 0; a < n_; ++a) {
      const double r = std::sqrt(r2[(size_t)a * k + k - 1]);
      radius_[a] = factor * (r > 0 ? r : 1e-6 * box_.len[0]);
    }
  }
  PetscCall(verlet_.BuildLists(radius_.data()));
  // Nothing has moved since this build.
  std::fill(disp_.begin(), disp_.end(), 0.0);
  d_max_ = 0;
  list_r_valid_ = ghosted_list_r_ = false;
  PetscCall(PetscLogEventEnd(ev_tree, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

// Wrapped positions, displacements and the skin test; rebuilds the lists where they no longer
// cover the last h (the first half of every density pass, also of the active-subset one).
PetscErrorCode Hydro::PrepareNeighbours(const double *y) {
  PetscFunctionBeginUser;
  rhs_state_valid_ = aux_state_valid_ = false;  // the work arrays are about to describe another state
  pair_lists_valid_ = false;
  list_r_valid_ = false;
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
  // displacements since the build (a guess about this call's h: if one outgrows its list, the
  // solve below widens its candidates and the lists are rebuilt after it).
  PetscCall(PetscLogEventBegin(ev_verlet, 0, 0, 0, 0));
  d_max_ = 0;
  bool rebuild = !verlet_.built() || !h_valid_ || !(opts_.neighbour_skin > 0);
  if (!rebuild) {
    d_max_ = verlet_.Displacements(xraw_.data(), disp_.data());
    int outgrown = 0;
#pragma omp parallel for schedule(static) if (par) reduction(max : outgrown)
    for (PetscInt a = 0; a < n_; ++a)
      if (!(aux_.h[a] < verlet_.Coverage(a, disp_[a], d_max_))) outgrown = 1;
    rebuild = outgrown;
  }
  PetscCall(PetscLogEventEnd(ev_verlet, 0, 0, 0, 0));
  if (rebuild) PetscCall(RebuildNeighbours(h_valid_));
  PetscFunctionReturn(0);
}

void Hydro::ContinuityDensity(const double *y, PetscInt a, int thread) {
  ThreadWork &w = work_[thread];
  const double rho = y[(size_t)a * layout_.bs + layout_.rho];
  const double h = eta_ * std::pow(mass_[a] / rho, 1.0 / box_.dim);
  aux_.rho[a] = rho;
  aux_.h[a] = h;
  aux_.omega[a] = 1;
  if (!(rho > 0) || !std::isfinite(h)) {
    w.failed = 3;
    w.failed_particle = a;
  } else if (!(h < verlet_.Coverage(a, disp_[a], d_max_))) {
    w.uncovered = true;
  }
}

PetscErrorCode Hydro::DensityPassResult(bool *uncovered) const {
  PetscFunctionBeginUser;
  *uncovered = false;
  for (const ThreadWork &w : work_) {
    PetscCheck(w.failed != 1, PETSC_COMM_SELF, PETSC_ERR_NOT_CONVERGED,
               "No smoothing length for %s", DiagnoseSmoothingLength(w.failed_particle).c_str());
    PetscCheck(w.failed != 2, PETSC_COMM_SELF, PETSC_ERR_LIB, "The neighbour search failed");
    PetscCheck(w.failed != 3, PETSC_COMM_SELF, PETSC_ERR_FP,
               "Particle %" PetscInt_FMT " has density %g: the integration has gone unstable",
               w.failed_particle, aux_.rho[w.failed_particle]);
    *uncovered = *uncovered || w.uncovered;
  }
  PetscFunctionReturn(0);
}

PetscErrorCode Hydro::DensityPass(const double *y) {
  PetscFunctionBeginUser;
  PetscCall(PrepareNeighbours(y));
  const bool par = n_ >= kMinParallel;
  PetscCall(PetscLogEventBegin(ev_density, 0, 0, 0, 0));
  for (ThreadWork &w : work_) {
    w.failed = 0;
    w.uncovered = false;
  }
  const bool summation = opts_.density == DensityMethod::kSummation;
  if (summation) {
    // Chunks of consecutive particles along the space-filling curve: the first particle of a
    // chunk starts its h from the k-NN guess, the others from their predecessor's converged h.
    // Chunks, not threads, define the guesses, so results do not depend on the thread count,
    // and the guesses depend on Y alone.
    PetscCall(PetscLogEventBegin(ev_tree, 0, 0, 0, 0));
    SpaceFillingOrder();
    PetscCall(PetscLogEventEnd(ev_tree, 0, 0, 0, 0));
    // The list distances, kept for the passes after this one (Hydro::ListR).
    if (list_r_.size() < (size_t)verlet_.entries()) list_r_.resize(verlet_.entries());
    store_list_r_ = true;
#pragma omp parallel if (par)
    {
      const int t = omp_get_thread_num();
      ThreadWork &w = work_[t];
      const PetscInt nchunks = (n_ + kChunk - 1) / kChunk;
      // Runs of kChunksPerGrab chunks per thread: neighbours along the curve share cache lines
      // of h, rho, Omega and the list distances, which a thread should not write while another
      // writes the same line (single chunks dealt alternately did: 10-15% more CPU on 2 threads).
#pragma omp for schedule(dynamic, kChunksPerGrab)
      for (PetscInt chunk = 0; chunk < nchunks; ++chunk) {
        double h_prev = 0;
        for (PetscInt i = chunk * kChunk; i < std::min(n_, (chunk + 1) * kChunk); ++i) {
          const PetscInt a = order_[i];
          if ((this->*solve_)(a, t, h_prev)) w.failed = 2;
          h_prev = w.failed ? 0 : aux_.h[a];
        }
      }
    }
  } else {
    // Continuity: rho from Y, h = eta (m/rho)^(1/d), no grad-h term.
#pragma omp parallel for schedule(static) if (par)
    for (PetscInt a = 0; a < n_; ++a) ContinuityDensity(y, a, omp_get_thread_num());
  }
  store_list_r_ = false;
  bool uncovered = false;
  PetscCall(DensityPassResult(&uncovered));
  h_valid_ = true;
  list_r_valid_ = summation && !uncovered;  // a rebuild below would change the lists
  PetscCall(PetscLogEventEnd(ev_density, 0, 0, 0, 0));
  // Some h outgrew its list: the force pass needs lists built for the new h.
  if (uncovered) PetscCall(RebuildNeighbours(true));
  PetscFunctionReturn(0);
}

PetscErrorCode Hydro::Auxiliaries(const double *y, HydroAuxiliaries *aux) {
  PetscFunctionBeginUser;
  // At the Y of the last F or CFL query (a run's first snapshot after the set-up's CFL limit)
  // the density pass is done: bit-identical inputs, bit-identical auxiliaries.
  if (!(aux_state_valid_ && std::equal(y, y + (size_t)n_ * layout_.bs, rhs_state_.begin()))) {
    PetscCall(DensityPass(y));
    ParticleState(y);
    std::copy(y, y + (size_t)n_ * layout_.bs, rhs_state_.begin());
    aux_state_valid_ = true;
  }
  if (aux) *aux = aux_;
  PetscFunctionReturn(0);
}

PetscErrorCode Hydro::Rhs(const double *y, double *f) {
  PetscFunctionBeginUser;
  ++rhs_calls_;
  PetscCall(DensityPass(y));
  ParticleState(y);
  {
    int bad = 0;  // (a threaded test; the first bad particle is named below)
#pragma omp parallel for schedule(static) if (n_ >= kMinParallel) reduction(max : bad)
    for (PetscInt a = 0; a < n_; ++a)
      if (!(aux_.pressure[a] >= 0 && std::isfinite(aux_.pressure[a]))) bad = 1;
    for (PetscInt a = 0; bad && a < n_; ++a)
      PetscCheck(aux_.pressure[a] >= 0 && std::isfinite(aux_.pressure[a]), PETSC_COMM_SELF,
                 PETSC_ERR_FP,
                 "Particle %" PetscInt_FMT " has pressure %g (internal energy %g): the integration "
                 "has gone unstable or the input is bad",
                 a, aux_.pressure[a], energy_[a]);
  }
  PetscCall(PetscLogEventBegin(ev_force, 0, 0, 0, 0));
  if (opts_.static_medium) {  // no hydrodynamic forces: every derivative is zero
    std::fill(f, f + (size_t)n_ * layout_.bs, 0.0);
    for (PetscInt a = 0; a < n_; ++a) aux_.v_sig[a] = 2 * aux_.sound_speed[a];
  } else {
    if (prepare_) PetscCall((this->*prepare_)(y));
    (this->*force_)(y, f);
    if (layout_.HasAlpha()) (this->*switch_pass_)(y, f);
    if (layout_.HasAlphaU()) (this->*conduction_switch_pass_)(y, f);
  }
  PetscCall(PetscLogEventEnd(ev_force, 0, 0, 0, 0));
  // Remember the state: a CFL query at the same Y reuses h and v_sig (bit-identical inputs give
  // bit-identical results, so this changes nothing but the cost).
  {
    const PetscInt len = n_ * layout_.bs;
    double *to = rhs_state_.data();
#pragma omp parallel for schedule(static) if (n_ >= kMinParallel)
    for (PetscInt i = 0; i < len; ++i) to[i] = y[i];
  }
  rhs_state_valid_ = aux_state_valid_ = true;
  PetscFunctionReturn(0);
}

PetscErrorCode Hydro::CflTimeStep(const double *y, double *dt) {
  PetscFunctionBeginUser;
  PetscCall(PetscLogEventBegin(ev_cfl, 0, 0, 0, 0));
  const int bs = layout_.bs;
  double dt_min = INFINITY;
  // (Threaded: the minimum is exact in any order.)
  const bool par = n_ >= kMinParallel;
  const double cfl = opts_.cfl;
  const double *h = aux_.h.data(), *v_sig = aux_.v_sig.data();
  auto limit = [&]() {
#pragma omp parallel for schedule(static) if (par) reduction(min : dt_min)
    for (PetscInt a = 0; a < n_; ++a) dt_min = std::min(dt_min, cfl * h[a] / v_sig[a]);
  };
  bool same = rhs_state_valid_;
  if (same) {
    int differ = 0;
    const PetscInt len = n_ * bs;
    const double *last = rhs_state_.data();
#pragma omp parallel for schedule(static) if (par) reduction(max : differ)
    for (PetscInt i = 0; i < len; ++i)
      if (!(y[i] == last[i])) differ = 1;  // (assigned, not or-ed: max starts its copies at INT_MIN)
    same = !differ;
  }
  if (same) {
    // F was just evaluated at this Y: its force pass has every v_sig already.
    limit();
    *dt = dt_min;
    PetscCall(PetscLogEventEnd(ev_cfl, 0, 0, 0, 0));
    PetscFunctionReturn(0);
  }
  PetscCall(DensityPass(y));
  ParticleState(y);
  PetscCall(SignalVelocities(y));
  limit();
  *dt = dt_min;
  std::copy(y, y + (size_t)n_ * bs, rhs_state_.begin());  // its auxiliaries, for Auxiliaries at y
  aux_state_valid_ = true;
  PetscCall(PetscLogEventEnd(ev_cfl, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

}  // namespace sphark
