// Two-class multirate integration with ARKODE MRIStep (include/sphark/multirate.hpp): classes
// from the stable steps (include/sphark/rate_classes.hpp), slow and fast right-hand sides on
// their rows (Hydro::RhsActive), the inner ERK at fixed steps, and the wake-up redo.
#include "sphark/multirate.hpp"

#include <arkode/arkode_arkstep.h>
#include <arkode/arkode_mristep.h>
#include <nvector/nvector_petsc.h>
#include <sundials/sundials_context.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "sphark/rate_classes.hpp"

namespace sphark {

namespace {

MPI_Comm self_comm = MPI_COMM_SELF;

// Relative cost of a fast row: the h solves of its neighbours come with it (measured in
// tests/test_rate_classes.cpp: a compact active set of 27 visits 6 times the pairs of its rows
// alone; large sets far less). 2 is a middle value for the compact fast regions of blasts.
constexpr double kFastWeight = 2;  // SUNContext_Create keeps a pointer to the communicator

int SlowCallback(realtype t, N_Vector y, N_Vector f, void *ctx) {
  return static_cast<MultirateMRI *>(ctx)->SlowRhs(t, y, f);
}
int FastCallback(realtype t, N_Vector y, N_Vector f, void *ctx) {
  return static_cast<MultirateMRI *>(ctx)->FastRhs(t, y, f);
}

// A SUNDIALS flag as a PETSc error with ARKODE's name for it.
PetscErrorCode Flag(int flag, const char *what) {
  PetscFunctionBeginUser;
  PetscCheck(flag >= 0, PETSC_COMM_SELF, PETSC_ERR_LIB, "%s failed: %s", what,
             MRIStepGetReturnFlagName(flag));
  PetscFunctionReturn(0);
}

}  // namespace

PetscErrorCode MultirateOptionsRead(PetscOptionItems *PetscOptionsObject, MultirateOptions *o) {
  PetscFunctionBeginUser;
  PetscCall(PetscOptionsInt("-mr_levels", "Largest ratio of slow to fast step, as a power of 2 (the ratio of each step is chosen by a cost estimate)", nullptr, o->levels, &o->levels, nullptr));
  PetscCall(PetscOptionsInt("-mr_limiter", "Time-step limiter: at most this many levels slower than any neighbour", nullptr, o->limiter, &o->limiter, nullptr));
  PetscCall(PetscOptionsString("-mr_coupling", "MRIStep coupling table (ARKODE_MRI_GARK_ERK33a, ARKODE_MIS_KW3, ARKODE_MRI_GARK_ERK45a)", nullptr, o->coupling, o->coupling, sizeof(o->coupling), nullptr));
  PetscCall(PetscOptionsString("-mr_fast_table", "ERK table of the fast (inner) integration", nullptr, o->fast_table, o->fast_table, sizeof(o->fast_table), nullptr));
  PetscCall(PetscOptionsReal("-mr_wake", "Wake-up: a slow step is taken again when a slow particle's stable step at its end is below this times the step", nullptr, o->wake_safety, &o->wake_safety, nullptr));
  PetscCall(PetscOptionsReal("-mr_dt_max", "Largest slow step (0: no cap)", nullptr, o->dt_max, &o->dt_max, nullptr));
  PetscCall(MultirateOptionsCheck(*o));
  PetscFunctionReturn(0);
}

PetscErrorCode MultirateOptionsFromCommandLine(MultirateOptions *o) {
  PetscFunctionBeginUser;
  PetscOptionsBegin(PETSC_COMM_WORLD, nullptr, "Multirate integration by rate class (-ts_type mri)", nullptr);
  PetscCall(MultirateOptionsRead(PetscOptionsObject, o));
  PetscOptionsEnd();
  PetscFunctionReturn(0);
}

PetscErrorCode MultirateOptionsCheck(const MultirateOptions &opts) {
  const MultirateOptions *o = &opts;
  PetscFunctionBeginUser;
  PetscCheck(o->levels >= 1 && o->levels <= 20, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-mr_levels %" PetscInt_FMT " is out of range: give 1 to 20", o->levels);
  PetscCheck(o->limiter >= 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-mr_limiter %" PetscInt_FMT " is negative: give 0 or more levels", o->limiter);
  PetscCheck(o->wake_safety > 0 && o->wake_safety <= 1, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-mr_wake %g is out of range: give a fraction in (0, 1]", o->wake_safety);
  PetscCheck(o->dt_max >= 0 && std::isfinite(o->dt_max), PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-mr_dt_max %g: give a finite step >= 0", o->dt_max);
  MRIStepCoupling c = MRIStepCoupling_LoadTableByName(o->coupling);
  PetscCheck(c, PETSC_COMM_WORLD, PETSC_ERR_ARG_UNKNOWN_TYPE,
             "Unknown MRIStep coupling %s: give ARKODE_MRI_GARK_ERK33a, ARKODE_MIS_KW3 or "
             "ARKODE_MRI_GARK_ERK45a", o->coupling);
  const bool explicit_only = c->G == nullptr;
  MRIStepCoupling_Free(c);
  PetscCheck(explicit_only, PETSC_COMM_WORLD, PETSC_ERR_ARG_WRONG,
             "MRIStep coupling %s is implicit: the multirate hydrodynamics is explicit; give "
             "ARKODE_MRI_GARK_ERK33a, ARKODE_MIS_KW3 or ARKODE_MRI_GARK_ERK45a", o->coupling);
  ARKodeButcherTable b = ARKodeButcherTable_LoadERKByName(o->fast_table);
  PetscCheck(b, PETSC_COMM_WORLD, PETSC_ERR_ARG_UNKNOWN_TYPE,
             "Unknown ERK table %s for -mr_fast_table: give an ARKODE ERK name such as "
             "ARKODE_BOGACKI_SHAMPINE_4_2_3", o->fast_table);
  ARKodeButcherTable_Free(b);
  PetscFunctionReturn(0);
}

MultirateMRI::~MultirateMRI() { Free(); }

void MultirateMRI::Free() {
  if (mri_) MRIStepFree(&mri_);
  if (stepper_) {
    auto s = static_cast<MRIStepInnerStepper>(stepper_);
    MRIStepInnerStepper_Free(&s);
    stepper_ = nullptr;
  }
  if (inner_) ARKStepFree(&inner_);
  if (ny_) N_VDestroy(ny_);
  ny_ = nullptr;
  if (sunctx_) {
    auto ctx = static_cast<SUNContext>(sunctx_);
    SUNContext_Free(&ctx);
    sunctx_ = nullptr;
  }
  if (y_start_) VecDestroy(&y_start_);
}

PetscErrorCode MultirateMRI::Setup(Hydro *hydro, const MultirateOptions &opts, Vec y, double t0) {
  PetscFunctionBeginUser;
  Free();
  hydro_ = hydro;
  opts_ = opts;
  y_ = y;
  t_ = t0;
  PetscInt len;
  PetscCall(VecGetLocalSize(y, &len));
  PetscCheck(len == hydro->size() * hydro->layout().bs, PETSC_COMM_SELF, PETSC_ERR_ARG_SIZ,
             "The state has %" PetscInt_FMT " values; the physics expects %" PetscInt_FMT, len,
             hydro->size() * hydro->layout().bs);
  PetscCall(VecDuplicate(y, &y_start_));
  SUNContext ctx;
  PetscCheck(SUNContext_Create(&self_comm, &ctx) == 0, PETSC_COMM_SELF, PETSC_ERR_LIB, "SUNContext_Create failed");
  sunctx_ = ctx;
  ny_ = N_VMake_Petsc(y, ctx);
  PetscCheck(ny_, PETSC_COMM_SELF, PETSC_ERR_LIB, "N_VMake_Petsc failed");
  // The fast (inner) integration: explicit ARKStep at fixed steps.
  inner_ = ARKStepCreate(FastCallback, nullptr, t0, ny_, ctx);
  PetscCheck(inner_, PETSC_COMM_SELF, PETSC_ERR_LIB, "ARKStepCreate failed");
  PetscCall(Flag(ARKStepSetUserData(inner_, this), "ARKStepSetUserData"));
  PetscCall(Flag(ARKStepSetTableName(inner_, "ARKODE_DIRK_NONE", opts.fast_table), "ARKStepSetTableName"));
  PetscCall(Flag(ARKStepSetFixedStep(inner_, 1), "ARKStepSetFixedStep"));
  PetscCall(Flag(ARKStepSetMaxNumSteps(inner_, 1 << 20), "ARKStepSetMaxNumSteps"));
  MRIStepInnerStepper stepper;
  PetscCall(Flag(ARKStepCreateMRIStepInnerStepper(inner_, &stepper), "ARKStepCreateMRIStepInnerStepper"));
  stepper_ = stepper;
  mri_ = MRIStepCreate(SlowCallback, nullptr, t0, ny_, stepper, ctx);
  PetscCheck(mri_, PETSC_COMM_SELF, PETSC_ERR_LIB, "MRIStepCreate failed");
  PetscCall(Flag(MRIStepSetUserData(mri_, this), "MRIStepSetUserData"));
  MRIStepCoupling c = MRIStepCoupling_LoadTableByName(opts.coupling);
  PetscCheck(c, PETSC_COMM_SELF, PETSC_ERR_ARG_UNKNOWN_TYPE, "Unknown MRIStep coupling %s", opts.coupling);
  const int flag = MRIStepSetCoupling(mri_, c);
  MRIStepCoupling_Free(c);
  PetscCall(Flag(flag, "MRIStepSetCoupling"));
  PetscCall(Flag(MRIStepSetMaxNumSteps(mri_, 1 << 20), "MRIStepSetMaxNumSteps"));
  const PetscInt n = hydro->size();
  fast_.assign(n, 0);
  dt_.assign(n, 0);
  level_.assign(n, 0);
  fixed_ = false;
  dt_fresh_ = false;
  stats_ = MultirateStats();
  PetscFunctionReturn(0);
}

void MultirateMRI::FixClasses(const std::vector<char> &fast, double H) {
  fixed_ = true;
  fast_ = fast;
  fixed_H_ = H;
}

// F on `rows` into those rows of f, every other row 0.
PetscErrorCode MultirateMRI::RhsRows(const double *y, const std::vector<PetscInt> &rows, double *f) {
  PetscFunctionBeginUser;
  const size_t len = (size_t)hydro_->size() * hydro_->layout().bs;
  std::fill(f, f + len, 0.0);
  if (!rows.empty()) PetscCall(hydro_->RhsActive(y, rows.data(), (PetscInt)rows.size(), f));
  stats_.particle_updates += (std::int64_t)rows.size();
  PetscFunctionReturn(0);
}

int MultirateMRI::SlowRhs(double, N_Vector y, N_Vector f) {
  const double *py;
  double *pf;
  Vec vy = N_VGetVector_Petsc(y), vf = N_VGetVector_Petsc(f);
  if (VecGetArrayRead(vy, &py) || VecGetArray(vf, &pf)) return -1;
  error_ = RhsRows(py, slow_rows_, pf);
  ++stats_.slow_evals;
  if (VecRestoreArrayRead(vy, &py) || VecRestoreArray(vf, &pf)) return -1;
  return error_ ? -1 : 0;
}

int MultirateMRI::FastRhs(double, N_Vector y, N_Vector f) {
  const double *py;
  double *pf;
  Vec vy = N_VGetVector_Petsc(y), vf = N_VGetVector_Petsc(f);
  if (VecGetArrayRead(vy, &py) || VecGetArray(vf, &pf)) return -1;
  error_ = RhsRows(py, fast_rows_, pf);
  ++stats_.fast_evals;
  if (VecRestoreArrayRead(vy, &py) || VecRestoreArray(vf, &pf)) return -1;
  return error_ ? -1 : 0;
}

// dt_a = C h_a / v_sig,a for every particle at y (one full F: every v_sig).
PetscErrorCode MultirateMRI::StableSteps(const double *y) {
  PetscFunctionBeginUser;
  std::vector<double> f((size_t)hydro_->size() * hydro_->layout().bs);
  PetscCall(hydro_->Rhs(y, f.data()));
  stats_.particle_updates += hydro_->size();
  const HydroAuxiliaries &aux = hydro_->last();
  const double cfl = hydro_->options().cfl;
  for (PetscInt a = 0; a < hydro_->size(); ++a) dt_[a] = cfl * aux.h[a] / aux.v_sig[a];
  PetscFunctionReturn(0);
}

PetscErrorCode MultirateMRI::Classify(const double *y, double t_stop) {
  PetscFunctionBeginUser;
  const PetscInt n = hydro_->size();
  const int L = (int)opts_.levels;
  if (fixed_) {
    H_ = std::min(fixed_H_, t_stop - t_);
  } else {
    if (!dt_fresh_) PetscCall(StableSteps(y));
    dt_fresh_ = false;
    dt_start_ = dt_;
    const double dt_min = *std::min_element(dt_.begin(), dt_.end());
    PetscCheck(dt_min > 0 && std::isfinite(dt_min), PETSC_COMM_SELF, PETSC_ERR_FP,
               "The stable step is %g: the integration has gone unstable", dt_min);
    // The ratio 2^j (j <= levels) of least estimated cost per unit time: the slow step
    // H_j = 2^j dt_min, the fast class the particles with dt_a < H_j, each fast row weighted
    // kFastWeight (its neighbours' h solves) and evaluated 2^j times as often.
    std::vector<double> sorted = dt_;
    std::sort(sorted.begin(), sorted.end());
    double best = INFINITY;
    ratio_ = 0;
    for (int j = 0; j <= L; ++j) {
      double H = std::ldexp(dt_min, j);
      if (opts_.dt_max > 0) H = std::min(H, opts_.dt_max);
      H = std::min(H, t_stop - t_);
      const double nfast = (double)(std::lower_bound(sorted.begin(), sorted.end(), H) - sorted.begin());
      const double cost = ((n - nfast) + kFastWeight * nfast * std::ldexp(1.0, j)) / H;
      if (cost < best * (1 - 1e-9)) {
        best = cost;
        ratio_ = j;
        H_ = H;
      }
    }
    AssignLevels(dt_.data(), n, H_, ratio_, level_.data());
    // Particles woken in a redo of this step stay fast.
    for (PetscInt a = 0; a < n; ++a)
      if (fast_[a] == 2) level_[a] = std::max(ratio_, 1);
    const NeighbourList &rows = hydro_->scatter();
    LimitLevels(n, {rows.offset.data(), rows.index.data()}, (int)opts_.limiter, level_.data());
    for (PetscInt a = 0; a < n; ++a) fast_[a] = fast_[a] == 2 ? 2 : (level_[a] > 0);
  }
  fast_rows_.clear();
  slow_rows_.clear();
  for (PetscInt a = 0; a < n; ++a) (fast_[a] ? fast_rows_ : slow_rows_).push_back(a);
  PetscFunctionReturn(0);
}

PetscErrorCode MultirateMRI::Step(double t_stop, double *t_out) {
  PetscFunctionBeginUser;
  PetscCheck(t_stop > t_, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "Stop time %g is not after the current time %g", t_stop, t_);
  PetscCall(VecCopy(y_, y_start_));
  if (!fixed_) std::fill(fast_.begin(), fast_.end(), 0);
  for (PetscInt attempt = 0;; ++attempt) {
    {
      const double *y;
      PetscCall(VecGetArrayRead(y_, &y));
      PetscCall(Classify(y, t_stop));
      PetscCall(VecRestoreArrayRead(y_, &y));
    }
    // Woken particles need a fast class below the slow step.
    if (!fixed_ && ratio_ == 0 && !fast_rows_.empty()) ratio_ = 1;
    if (fixed_) ratio_ = (int)opts_.levels;
    const double h_fast = std::ldexp(H_, -ratio_);
    PetscCall(Flag(MRIStepReset(mri_, t_, ny_), "MRIStepReset"));
    PetscCall(Flag(MRIStepSetFixedStep(mri_, H_), "MRIStepSetFixedStep"));
    PetscCall(Flag(ARKStepSetFixedStep(inner_, h_fast), "ARKStepSetFixedStep"));
    PetscCall(Flag(MRIStepSetStopTime(mri_, t_ + H_), "MRIStepSetStopTime"));
    long inner_before = 0, inner_after = 0;
    ARKStepGetNumSteps(inner_, &inner_before);
    realtype t_reached = t_;
    error_ = 0;
    const int flag = MRIStepEvolve(mri_, t_ + H_, ny_, &t_reached, ARK_ONE_STEP);
    PetscCall(error_);
    PetscCall(Flag(flag, "MRIStepEvolve"));
    ARKStepGetNumSteps(inner_, &inner_after);
    stats_.fast_steps += inner_after - inner_before;
    if (fixed_) {
      t_ = t_reached;
      break;
    }
    // Wake-up: slow particles whose stable step at the end is shorter than the step taken.
    const double *y;
    PetscCall(VecGetArrayRead(y_, &y));
    PetscCall(StableSteps(y));
    PetscCall(VecRestoreArrayRead(y_, &y));
    PetscInt woken = 0;
    for (PetscInt a = 0; a < hydro_->size(); ++a)
      if (!fast_[a] && dt_[a] < opts_.wake_safety * H_) {
        fast_[a] = 2;
        ++woken;
      }
    dt_fresh_ = true;  // the next step classifies from these
    if (!woken || attempt >= opts_.max_redo) {
      t_ = t_reached;
      break;
    }
    dt_ = dt_start_;  // the redo classifies from the start's steps
    // Again from the start, the woken particles in the fast class.
    stats_.redone++;
    stats_.woken += woken;
    for (PetscInt a = 0; a < hydro_->size(); ++a)
      if (fast_[a] == 1) fast_[a] = 0;
    PetscCall(VecCopy(y_start_, y_));
  }
  stats_.slow_steps++;
  stats_.fast_particle_steps += (std::int64_t)fast_rows_.size();
  *t_out = t_;
  PetscFunctionReturn(0);
}

PetscErrorCode MultirateMRI::Evolve(double t_stop) {
  PetscFunctionBeginUser;
  const double eps = 1e-12 * std::max(1.0, std::fabs(t_stop));
  while (t_ < t_stop - eps) {
    double t;
    PetscCall(Step(t_stop, &t));
  }
  PetscFunctionReturn(0);
}

}  // namespace sphark
