// Multirate integration by rate class with ARKODE MRIStep, nested through custom inner steppers
// (include/sphark/multirate.hpp): classes from the stable steps (include/sphark/rate_classes.hpp),
// each class's right-hand side on its rows (ActivePhysics::RhsActive), the fastest class by an
// ERK at fixed steps, and the wake-up redo; on one rank or on several (every global decision
// reduced over the ranks).
#include "sphark/multirate.hpp"

#include <arkode/arkode_erkstep.h>
#include <arkode/arkode_mristep.h>
#include <nvector/nvector_petsc.h>
#include <sundials/sundials_context.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>

#include "integrators/implicit_stages.hpp"
#include "sphark/rate_classes.hpp"

namespace sphark {

namespace {

// Relative cost of a fast row: the h solves of its neighbours come with it (measured in
// tests/test_rate_classes.cpp: a compact active set of 27 visits 6 times the pairs of its rows
// alone; large sets far less). 2 is a middle value for the compact fast regions of blasts.
constexpr double kFastWeight = 2;

int ClassCallback(realtype t, N_Vector y, N_Vector f, void *ctx) {
  auto *l = static_cast<MultirateMRI::Level *>(ctx);
  return l->self->ClassRhs(l->d, t, y, f);
}
MultirateMRI::Level *Content(MRIStepInnerStepper s) {
  void *c = nullptr;
  MRIStepInnerStepper_GetContent(s, &c);
  return static_cast<MultirateMRI::Level *>(c);
}
int InnerEvolve(MRIStepInnerStepper s, realtype t0, realtype tout, N_Vector y) {
  MultirateMRI::Level *l = Content(s);
  return l->self->EvolveClass(l->d, t0, tout, y);
}
int InnerFull(MRIStepInnerStepper s, realtype t, N_Vector y, N_Vector f, int) {
  MultirateMRI::Level *l = Content(s);
  return l->self->InnerFullRhs(l->d, t, y, f);
}

// IMEX-MRI: the slow implicit function and the stage solves' callbacks (user data: level 0).
int ImplicitCallback(realtype t, N_Vector y, N_Vector f, void *ctx) {
  return static_cast<MultirateMRI::Level *>(ctx)->self->ImplicitRhs(t, y, f);
}
internal::ImplicitStages *StagesOfLevel(void *ctx) {
  return static_cast<MultirateMRI::Level *>(ctx)->self->implicit();
}
constexpr internal::ImplicitModuleCalls kMriImplicitCalls = {
    "MRIStep",        MRIStepSetLinearSolver, MRIStepSetJacTimes,       MRIStepSetPreconditioner,
    MRIStepSetLinear, MRIStepSetNonlinear,    MRIStepSetMaxNonlinIters, nullptr,
    MRIStepSetNonlinConvCoef, MRIStepSetEpsLin, MRIStepSetPredictorMethod};

// Whether the coupling named has an explicit part only, an implicit part only, or both.
void CouplingKind(const char *name, bool *loaded, bool *explicit_part, bool *implicit_part) {
  MRIStepCoupling c = MRIStepCoupling_LoadTableByName(name);
  *loaded = c != nullptr;
  *explicit_part = c && c->W;
  *implicit_part = c && c->G;
  if (c) MRIStepCoupling_Free(c);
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
  PetscCall(PetscOptionsInt("-mr_classes", "Rate classes, nested (2: one MRIStep and its inner ERK; more: MRIStep levels nested through custom inner steppers)", nullptr, o->classes, &o->classes, nullptr));
  PetscCall(PetscOptionsInt("-mr_levels", "Largest ratio of a class's step to the next faster class's, as a power of 2 (the ratio of each step is chosen by a cost estimate)", nullptr, o->levels, &o->levels, nullptr));
  PetscCall(PetscOptionsInt("-mr_ratio", "Ratio of a class's step to the next faster class's, any integer >= 2 (0: 2^levels; 3 matches the three equal stage intervals of ARKODE_MRI_GARK_ERK33a)", nullptr, o->ratio, &o->ratio, nullptr));
  PetscCall(PetscOptionsInt("-mr_limiter", "Time-step limiter: at most this many levels slower than any neighbour", nullptr, o->limiter, &o->limiter, nullptr));
  PetscCall(PetscOptionsString("-mr_coupling", "MRIStep coupling table (ARKODE_MRI_GARK_ERK33a, ARKODE_MIS_KW3, ARKODE_MRI_GARK_ERK45a)", nullptr, o->coupling, o->coupling, sizeof(o->coupling), nullptr));
  PetscCall(PetscOptionsString("-mr_imex_coupling", "IMEX-MRI-GARK coupling of the slowest class when implicit physics is on (ARKODE_IMEX_MRI_GARK3a, ARKODE_IMEX_MRI_GARK3b, ARKODE_IMEX_MRI_GARK4)", nullptr, o->imex_coupling, o->imex_coupling, sizeof(o->imex_coupling), nullptr));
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
  PetscCheck(o->classes >= 2 && o->classes <= kMaxClasses, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-mr_classes %" PetscInt_FMT " is out of range: give 2 to %d", o->classes, kMaxClasses);
  PetscCheck(o->ratio == 0 || (o->ratio >= 2 && o->ratio <= 1024), PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-mr_ratio %" PetscInt_FMT " is out of range: give 0 (2^levels) or 2 to 1024", o->ratio);
  PetscCheck(std::log2(o->ratio ? (double)o->ratio : std::ldexp(1.0, (int)o->levels)) * (o->classes - 1) <= 30, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-mr_levels %" PetscInt_FMT " with -mr_classes %" PetscInt_FMT " spans more than 2^30 "
             "in step: give fewer levels or classes", o->levels, o->classes);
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
  bool loaded, ex, im;
  CouplingKind(o->imex_coupling, &loaded, &ex, &im);
  PetscCheck(loaded && ex && im, PETSC_COMM_WORLD, PETSC_ERR_ARG_WRONG,
             "-mr_imex_coupling %s is %s: give ARKODE_IMEX_MRI_GARK3a, ARKODE_IMEX_MRI_GARK3b or "
             "ARKODE_IMEX_MRI_GARK4", o->imex_coupling,
             !loaded ? "not an MRIStep coupling" : ex ? "explicit only" : "implicit only (no explicit part for the hydrodynamics)");
  ARKodeButcherTable b = ARKodeButcherTable_LoadERKByName(o->fast_table);
  PetscCheck(b, PETSC_COMM_WORLD, PETSC_ERR_ARG_UNKNOWN_TYPE,
             "Unknown ERK table %s for -mr_fast_table: give an ARKODE ERK name such as "
             "ARKODE_BOGACKI_SHAMPINE_4_2_3", o->fast_table);
  ARKodeButcherTable_Free(b);
  PetscFunctionReturn(0);
}

MultirateMRI::~MultirateMRI() { Free(); }

void MultirateMRI::Free() {
  for (void *&m : mri_)
    if (m) MRIStepFree(&m);
  for (void *&s : stepper_)
    if (s) {
      auto st = static_cast<MRIStepInnerStepper>(s);
      MRIStepInnerStepper_Free(&st);
      s = nullptr;
    }
  for (void *&e : erk_)
    if (e) ERKStepFree(&e);
  mri_.clear();
  stepper_.clear();
  erk_.clear();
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
  auto own = std::make_unique<HydroActivePhysics>(hydro);
  PetscCall(Setup(own.get(), opts, y, t0));
  own_phys_ = std::move(own);
  PetscFunctionReturn(0);
}

PetscErrorCode MultirateMRI::Setup(ActivePhysics *physics, const MultirateOptions &opts, Vec y, double t0) {
  PetscFunctionBeginUser;
  Free();
  PetscCall(MultirateOptionsCheck(opts));
  // The classes' F leaves the other rows of f at 0, not at their last update: the time-dependent
  // switch's rate, which reads the neighbours' accelerations, cannot be formed (as
  // Hydro::RhsActive without others_in_f).
  PetscCheck(!physics->layout().HasAlpha(), PETSC_COMM_SELF, PETSC_ERR_SUP,
             "-sph_av_switch cullen-dehnen works with individual time steps only in -ts_type "
             "kdkbins (the neighbours' accelerations from their last kick): use kdkbins, a "
             "single-rate integrator, or -sph_av_switch balsara");
  own_phys_.reset();
  phys_ = physics;
  comm_ = physics->comm();
  opts_ = opts;
  y_ = y;
  t_ = t0;
  PetscInt len;
  PetscCall(VecGetLocalSize(y, &len));
  PetscCheck(len == physics->size() * physics->layout().bs, PETSC_COMM_SELF, PETSC_ERR_ARG_SIZ,
             "The state has %" PetscInt_FMT " values; the physics expects %" PetscInt_FMT, len,
             physics->size() * physics->layout().bs);
  PetscCall(VecDuplicate(y, &y_start_));
  SUNContext ctx;
  PetscCheck(SUNContext_Create(&comm_, &ctx) == 0, PETSC_COMM_SELF, PETSC_ERR_LIB, "SUNContext_Create failed");
  sunctx_ = ctx;
  ny_ = N_VMake_Petsc(y, ctx);
  PetscCheck(ny_, PETSC_COMM_SELF, PETSC_ERR_LIB, "N_VMake_Petsc failed");
  const int K = (int)opts.classes;
  mri_.assign(K, nullptr);
  erk_.assign(K, nullptr);
  stepper_.assign(K, nullptr);
  level_ctx_.resize(K);
  for (int d = 0; d < K; ++d) level_ctx_[d] = {this, d};
  MRIStepCoupling c = MRIStepCoupling_LoadTableByName(opts.coupling);
  PetscCheck(c, PETSC_COMM_SELF, PETSC_ERR_ARG_UNKNOWN_TYPE, "Unknown MRIStep coupling %s", opts.coupling);
  // From the fastest level up: level d >= 1 is a custom inner stepper of level d - 1 that
  // integrates classes >= d, with an ERK when d is the fastest class in use and with its own
  // MRIStep (inner stepper: level d + 1) otherwise.
  int flag = 0;
  for (int d = K - 1; d >= 0 && flag >= 0; --d) {
    if (d >= 1) {
      void *erk = ERKStepCreate(ClassCallback, t0, ny_, ctx);
      PetscCheck(erk, PETSC_COMM_SELF, PETSC_ERR_LIB, "ERKStepCreate failed");
      erk_[d] = erk;
      PetscCall(Flag(ERKStepSetUserData(erk, &level_ctx_[d]), "ERKStepSetUserData"));
      PetscCall(Flag(ERKStepSetErrFile(erk, nullptr), "ERKStepSetErrFile"));
      PetscCall(Flag(ERKStepSetTableName(erk, opts.fast_table), "ERKStepSetTableName"));
      PetscCall(Flag(ERKStepSetFixedStep(erk, 1), "ERKStepSetFixedStep"));
      PetscCall(Flag(ERKStepSetMaxNumSteps(erk, 1 << 20), "ERKStepSetMaxNumSteps"));
      MRIStepInnerStepper st;
      PetscCall(Flag(MRIStepInnerStepper_Create(ctx, &st), "MRIStepInnerStepper_Create"));
      stepper_[d] = st;
      PetscCall(Flag(MRIStepInnerStepper_SetContent(st, &level_ctx_[d]), "MRIStepInnerStepper_SetContent"));
      PetscCall(Flag(MRIStepInnerStepper_SetEvolveFn(st, InnerEvolve), "MRIStepInnerStepper_SetEvolveFn"));
      PetscCall(Flag(MRIStepInnerStepper_SetFullRhsFn(st, InnerFull), "MRIStepInnerStepper_SetFullRhsFn"));
    }
    if (d + 1 < K) {
      // IMEX-MRI: the slowest level's implicit part is the implicit physics of every row.
      const bool imex = d == 0 && implicit_;
      void *m = MRIStepCreate(ClassCallback, imex ? ImplicitCallback : nullptr, t0, ny_, static_cast<MRIStepInnerStepper>(stepper_[d + 1]), ctx);
      PetscCheck(m, PETSC_COMM_SELF, PETSC_ERR_LIB, "MRIStepCreate failed");
      mri_[d] = m;
      PetscCall(Flag(MRIStepSetUserData(m, &level_ctx_[d]), "MRIStepSetUserData"));
      PetscCall(Flag(MRIStepSetErrFile(m, nullptr), "MRIStepSetErrFile"));
      if (imex) {
        MRIStepCoupling ci = MRIStepCoupling_LoadTableByName(opts.imex_coupling);
        PetscCheck(ci, PETSC_COMM_SELF, PETSC_ERR_ARG_UNKNOWN_TYPE, "Unknown MRIStep coupling %s", opts.imex_coupling);
        flag = MRIStepSetCoupling(m, ci);
        MRIStepCoupling_Free(ci);
        PetscCall(Flag(flag, "MRIStepSetCoupling (IMEX)"));
        if (vatol_) {
          N_Vector nv = N_VMake_Petsc(vatol_, ctx);  // MRIStep keeps its own copy
          flag = MRIStepSVtolerances(m, rtol_, nv);
          N_VDestroy(nv);
        } else {
          flag = MRIStepSStolerances(m, rtol_, atol_);
        }
        PetscCall(Flag(flag, "MRIStepSStolerances"));
        implicit_->callback_error = &error_;
        PetscCall(internal::ImplicitStagesSetUp(implicit_, ny_, ctx));
        PetscCall(internal::ApplyImplicitStages<StagesOfLevel>(implicit_, m, kMriImplicitCalls));
      } else {
        flag = MRIStepSetCoupling(m, c);
      }
      if (flag >= 0) flag = MRIStepSetMaxNumSteps(m, 1 << 20);
    }
  }
  MRIStepCoupling_Free(c);
  PetscCall(Flag(flag, "MRIStepSetCoupling"));
  const PetscInt n = physics->size();
  fast_.assign(n, 0);
  class_.assign(n, 0);
  dt_.assign(n, 0);
  level_.assign(n, 0);
  forced_.assign(n, -1);
  h_.assign(1, 0);
  depth_ = 1;
  fixed_ = false;
  dt_fresh_ = false;
  stats_ = MultirateStats();
  PetscFunctionReturn(0);
}

void MultirateMRI::FixClasses(const std::vector<char> &fast, double H) {
  std::vector<int> cls(fast.size());
  for (size_t a = 0; a < fast.size(); ++a) cls[a] = fast[a] ? 1 : 0;
  FixClasses(cls, H);
}

void MultirateMRI::FixClasses(const std::vector<int> &cls, double H) {
  fixed_ = true;
  fixed_class_ = cls;
  fixed_H_ = H;
}

// F on `rows` into those rows of f, every other row 0. rows_all: the rows' count over all ranks
// (RhsActive is collective: called on every rank when some rank has rows).
PetscErrorCode MultirateMRI::RhsRows(const double *y, const std::vector<PetscInt> &rows, std::int64_t rows_all,
                                     double *f) {
  PetscFunctionBeginUser;
  const size_t len = (size_t)phys_->size() * phys_->layout().bs;
  std::fill(f, f + len, 0.0);
  if (rows_all > 0) PetscCall(phys_->RhsActive(y, rows.data(), (PetscInt)rows.size(), f, nullptr));
  stats_.particle_updates += (std::int64_t)rows.size();
  PetscFunctionReturn(0);
}

int MultirateMRI::ClassRhs(int d, double t, N_Vector y, N_Vector f) {
  const double *py;
  double *pf;
  Vec vy = N_VGetVector_Petsc(y), vf = N_VGetVector_Petsc(f);
  if (VecGetArrayRead(vy, &py) || VecGetArray(vf, &pf)) return -1;
  error_ = d < depth_ ? RhsRows(py, rows_[d], count_[d], pf) : RhsRows(py, {}, 0, pf);
  if (d < depth_) {
    ++stats_.class_evals[d];
    ++(d == 0 ? stats_.slow_evals : stats_.fast_evals);
  }
  if (VecRestoreArrayRead(vy, &py) || VecRestoreArray(vf, &pf)) return -1;
  if (error_) return -1;
  if (d == 0) return 0;
  // The forcing of the slower classes, r(t) = sum_i forcing_i ((t - tshift) / tscale)^i
  // (MRIStep's polynomial for the inner problem of level d - 1).
  realtype tshift, tscale;
  N_Vector *forcing;
  int nforcing;
  if (MRIStepInnerStepper_GetForcingData(static_cast<MRIStepInnerStepper>(stepper_[d]), &tshift,
                                         &tscale, &forcing, &nforcing))
    return -1;
  const double tau = (t - tshift) / tscale;
  double p = 1;
  for (int i = 0; i < nforcing; ++i, p *= tau) N_VLinearSum(1.0, f, p, forcing[i], f);
  return 0;
}

int MultirateMRI::ImplicitRhs(double t, N_Vector y, N_Vector f) {
  ++stats_.implicit_evals;
  return internal::ImplicitRhsOf(implicit_, t, y, f);
}

int MultirateMRI::InnerFullRhs(int d, double, N_Vector y, N_Vector f) {
  const double *py;
  double *pf;
  Vec vy = N_VGetVector_Petsc(y), vf = N_VGetVector_Petsc(f);
  if (VecGetArrayRead(vy, &py) || VecGetArray(vf, &pf)) return -1;
  error_ = d < depth_ ? RhsRows(py, rows_ge_[d], count_ge_[d], pf) : RhsRows(py, {}, 0, pf);
  if (d < depth_) stats_.full_rhs_rows += (std::int64_t)rows_ge_[d].size();
  if (VecRestoreArrayRead(vy, &py) || VecRestoreArray(vf, &pf)) return -1;
  return error_ ? -1 : 0;
}

// Classes >= d over [t0, tout] at class d's step (at least one step; equal steps that land on
// tout): an ERK when d is the fastest class in use (or no class is left: the forcing alone, in
// one step, exact for its polynomial), the MRIStep of level d otherwise.
int MultirateMRI::EvolveClass(int d, double t0, double tout, N_Vector y) {
  const double span = tout - t0;
  // An interval of length zero (the last stage of an IMEX-MRI-GARK step that ends on the stop
  // time can be asked for one): y is unchanged.
  if (span == 0) return 0;
  const bool last = d + 1 >= depth_;
  const double h = d < depth_ ? h_[d] : span;
  const long n = std::max(1L, (long)std::ceil(span / h * (1 - 1e-10)));
  const double step = span / n;
  realtype t_reached;
  int flag;
  if (last) {
    void *erk = erk_[d];
    if ((flag = ERKStepReset(erk, t0, y)) < 0 || (flag = ERKStepSetFixedStep(erk, step)) < 0 ||
        (flag = ERKStepSetStopTime(erk, tout)) < 0)
      return flag;
    flag = ERKStepEvolve(erk, tout, y, &t_reached, ARK_NORMAL);
  } else {
    void *m = mri_[d];
    if ((flag = MRIStepReset(m, t0, y)) < 0 || (flag = MRIStepSetFixedStep(m, step)) < 0 ||
        (flag = MRIStepSetStopTime(m, tout)) < 0)
      return flag;
    flag = MRIStepEvolve(m, tout, y, &t_reached, ARK_NORMAL);
  }
  if (d < depth_) {
    stats_.class_steps[d] += n;
    if (last) stats_.fast_steps += n;
  }
  return flag < 0 ? flag : 0;
}

// dt_a = C h_a / v_sig,a for every particle at y (one full F: every v_sig; the limiter then
// reads its pairs).
PetscErrorCode MultirateMRI::StableSteps(const double *y) {
  PetscFunctionBeginUser;
  const PetscInt n = phys_->size();
  std::vector<double> f((size_t)n * phys_->layout().bs);
  PetscCall(phys_->Rhs(y, f.data()));
  stats_.particle_updates += n;
  const double cfl = phys_->options().cfl;
  for (PetscInt a = 0; a < n; ++a) dt_[a] = cfl * phys_->h(a) / phys_->v_sig(a);
  PetscFunctionReturn(0);
}

// Saitoh & Makino (2009), as rate_classes.hpp's LimitLevels over the pairs of the last full F
// (r_ab < max(h_a, h_b), both directions; ActivePhysics::PartnerMax): levels raised until
// level_a >= level_b - limiter for every pair. Both give the least levels above the assigned
// ones that meet every pair's bound, whatever the order of the raises: the same levels on any
// number of ranks, and on one rank those of LimitLevels over Hydro::scatter's lists (the same
// pairs); LimiterFixedPoint.
PetscErrorCode MultirateMRI::LimitLevels() {
  PetscFunctionBeginUser;
  const int delta = (int)opts_.limiter;
  int finest = INT_MIN;
  for (int l : level_) finest = std::max(finest, l);
  PetscCall(phys_->MaxOverRanks(&finest, 1));
  candidates_.clear();
  for (PetscInt a = 0; a < (PetscInt)level_.size(); ++a)
    if (level_[a] < finest - delta) candidates_.push_back(a);
  PetscCall(LimiterFixedPoint(*phys_, delta, finest, candidates_, level_.data(), (PetscInt)level_.size(), &limiter_));
  PetscFunctionReturn(0);
}

double MultirateMRI::Ratio() const {
  return opts_.ratio ? (double)opts_.ratio : std::ldexp(1.0, (int)opts_.levels);
}

// The least class c with R^c >= 2^L (class c's step H / R^c is no longer than level L's).
int MultirateMRI::ClassOfLevel(int L) const {
  int c = 0;
  for (double r = 1; r < std::ldexp(1.0, L) * (1 - 1e-12); r *= Ratio()) ++c;
  return c;
}

// The deepest power-of-two level of the fastest class: the largest L with 2^L <= R^(classes-1).
int MultirateMRI::DeepestLevel() const {
  const double span = std::pow(Ratio(), (double)opts_.classes - 1);
  int L = 0;
  while (std::ldexp(1.0, L + 1) <= span * (1 + 1e-12)) ++L;
  return L;
}

// The classes in use from the class of every particle (0 .. classes - 1; class c steps at
// H / min(R^c, 2^step_levels), R the ratio): the empty classes are dropped, the rest numbered
// from 0 (a class in use on any rank is in use on all).
PetscErrorCode MultirateMRI::GroupClasses(const std::vector<int> &cls, int step_levels) {
  PetscFunctionBeginUser;
  const PetscInt n = phys_->size();
  const int K = (int)opts_.classes;
  int used[kMaxClasses] = {}, map[kMaxClasses];
  for (PetscInt a = 0; a < n; ++a) used[cls[a]] = 1;
  PetscCall(phys_->MaxOverRanks(used, K));
  used[0] = 1;  // the slowest class sets the outer step even when empty
  depth_ = 0;
  h_.clear();
  for (int c = 0; c < K; ++c)
    if (used[c]) {
      map[c] = depth_++;
      h_.push_back(H_ / std::min(std::pow(Ratio(), c), std::ldexp(1.0, step_levels)));
    }
  rows_.assign(depth_, {});
  rows_ge_.assign(depth_, {});
  for (PetscInt a = 0; a < n; ++a) {
    class_[a] = map[cls[a]];
    fast_[a] = class_[a] > 0;
    rows_[class_[a]].push_back(a);
    for (int d = 0; d <= class_[a]; ++d) rows_ge_[d].push_back(a);
  }
  std::vector<std::int64_t> counts(2 * (size_t)depth_);
  for (int d = 0; d < depth_; ++d) counts[d] = (std::int64_t)rows_[d].size(), counts[depth_ + d] = (std::int64_t)rows_ge_[d].size();
  PetscCall(phys_->SumOverRanks(counts.data(), 2 * depth_));
  count_.assign(counts.begin(), counts.begin() + depth_);
  count_ge_.assign(counts.begin() + depth_, counts.end());
  ratio_ = (int)std::lround(std::log2(H_ / h_.back()));
  PetscFunctionReturn(0);
}

PetscErrorCode MultirateMRI::Classify(const double *y, double t_stop, int j_cap) {
  PetscFunctionBeginUser;
  const PetscInt n = phys_->size();
  const int K = (int)opts_.classes, Lmax = DeepestLevel();
  if (fixed_) {
    PetscCheck((PetscInt)fixed_class_.size() == n, PETSC_COMM_SELF, PETSC_ERR_ARG_SIZ,
               "FixClasses gave %zu classes for %" PetscInt_FMT " particles", fixed_class_.size(), n);
    // A step that ends within round-off of t_stop lands on it (no sliver of a step after it).
    H_ = fixed_H_ >= (t_stop - t_) * (1 - 1e-10) ? t_stop - t_ : fixed_H_;
    PetscCall(GroupClasses(fixed_class_, 1000));
    PetscFunctionReturn(0);
  }
  if (!dt_fresh_) PetscCall(StableSteps(y));
  dt_fresh_ = false;
  dt_start_ = dt_;
  // The smallest stable step over the ranks (a rank without particles: none).
  const double dt_own = n ? *std::min_element(dt_.begin(), dt_.end()) : INFINITY;
  int bad = n && !(dt_own > 0 && std::isfinite(dt_own));
  PetscCall(phys_->MaxOverRanks(&bad, 1));
  PetscCheck(!bad || n == 0 || (dt_own > 0 && std::isfinite(dt_own)), PETSC_COMM_SELF, PETSC_ERR_FP,
             "The stable step is %g: the integration has gone unstable", dt_own);
  PetscCheck(!bad, PETSC_COMM_SELF, PETSC_ERR_FP,
             "The stable step is not positive on another MPI rank: the integration has gone unstable");
  double dt_min = dt_own;
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &dt_min, 1, MPI_DOUBLE, MPI_MIN, comm_));
  // The ratio 2^j (2^j <= R^(classes - 1)) of least estimated cost per unit time: the slow
  // step H_j = 2^j dt_min; a particle of level L (dt0 = H_j) is in the class c of the least
  // R^c >= 2^L and evaluated min(R^c, 2^j) times per slow step, a row not in the slowest class
  // weighted kFastWeight (its neighbours' h solves); the classification costs one full F.
  // The counts are over all ranks (integer sums): the same choice on any number of ranks.
  std::vector<double> sorted = dt_;
  std::sort(sorted.begin(), sorted.end());
  const int J = std::min(Lmax, j_cap);
  auto slow_step = [&](int j) {
    double H = std::ldexp(dt_min, j);
    if (opts_.dt_max > 0) H = std::min(H, opts_.dt_max);
    return std::min(H, t_stop - t_);
  };
  // below[j (J + 1) + L]: particles with dt < H_j / 2^L (L < j); the last entry: all particles.
  std::vector<std::int64_t> below_all((size_t)(J + 1) * (J + 1) + 1, 0);
  for (int j = 0; j <= J; ++j) {
    const double H = slow_step(j);
    for (int L = 0; L < j; ++L)
      below_all[(size_t)j * (J + 1) + L] = std::lower_bound(sorted.begin(), sorted.end(), std::ldexp(H, -L)) - sorted.begin();
  }
  below_all.back() = n;
  PetscCall(phys_->SumOverRanks(below_all.data(), (int)below_all.size()));
  const std::int64_t n_all = below_all.back();
  double best = INFINITY;
  int j_best = 0;
  for (int j = 0; j <= J; ++j) {
    const double H = slow_step(j);
    // Particles with dt in [H / 2^L, H / 2^(L-1)) are at level L.
    double work = (double)n_all;
    std::int64_t prev_below = n_all;  // particles with dt < H / 2^(L - 1) (all for L = 0)
    for (int L = 0; L <= j; ++L) {
      const std::int64_t below = L == j ? 0 : below_all[(size_t)j * (J + 1) + L];
      const double count = (double)(prev_below - below);  // dt in [H / 2^L, H / 2^(L-1))
      const int c = ClassOfLevel(L);
      work += count * (c ? kFastWeight : 1) * std::min(std::pow(Ratio(), c), std::ldexp(1.0, j));
      prev_below = below;
    }
    const double cost = work / H;
    if (cost < best * (1 - 1e-9)) {
      best = cost;
      j_best = j;
      H_ = H;
    }
  }
  j_best_ = j_best;
  AssignLevels(dt_.data(), n, H_, j_best, level_.data());
  // Particles woken in a redo of this step keep at least the level they were woken to.
  int deepest = j_best;
  for (PetscInt a = 0; a < n; ++a)
    if (forced_[a] >= 0) {
      level_[a] = std::max(level_[a], std::min(forced_[a], Lmax));
      deepest = std::max(deepest, level_[a]);
    }
  PetscCall(phys_->MaxOverRanks(&deepest, 1));
  PetscCall(LimitLevels());
  std::vector<int> cls(n);
  for (PetscInt a = 0; a < n; ++a) cls[a] = std::min(K - 1, ClassOfLevel(level_[a]));
  PetscCall(GroupClasses(cls, deepest));
  PetscFunctionReturn(0);
}

PetscErrorCode MultirateMRI::Step(double t_stop, double *t_out) {
  PetscFunctionBeginUser;
  PetscCheck(t_stop > t_, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "Stop time %g is not after the current time %g", t_stop, t_);
  PetscCall(VecCopy(y_, y_start_));
  std::fill(forced_.begin(), forced_.end(), -1);
  const int Lmax = DeepestLevel();
  int j_cap = Lmax;
  for (PetscInt attempt = 0;; ++attempt) {
    {
      const double *y;
      PetscCall(VecGetArrayRead(y_, &y));
      PetscCall(Classify(y, t_stop, j_cap));
      PetscCall(VecRestoreArrayRead(y_, &y));
    }
    PetscCall(Flag(MRIStepReset(mri_[0], t_, ny_), "MRIStepReset"));
    PetscCall(Flag(MRIStepSetFixedStep(mri_[0], H_), "MRIStepSetFixedStep"));
    PetscCall(Flag(MRIStepSetStopTime(mri_[0], t_ + H_), "MRIStepSetStopTime"));
    realtype t_reached = t_;
    error_ = 0;
    // An unstable step (a particle's pressure or density gone bad: a signal outran the limiter's
    // buffer within one slow step) is taken again with the slow step halved; its error is held
    // back until then.
    long nni0 = 0, nli0 = 0, ncf0 = 0, nni1 = 0, nli1 = 0, ncf1 = 0;
    if (implicit_) {
      MRIStepGetNumNonlinSolvIters(mri_[0], &nni0);
      MRIStepGetNumLinIters(mri_[0], &nli0);
      MRIStepGetNumNonlinSolvConvFails(mri_[0], &ncf0);
    }
    PetscCall(PetscPushErrorHandler(PetscReturnErrorHandler, nullptr));
    const int flag = MRIStepEvolve(mri_[0], t_ + H_, ny_, &t_reached, ARK_ONE_STEP);
    PetscCall(PetscPopErrorHandler());
    if (implicit_) {  // counters since the last reset (a reset may zero them)
      MRIStepGetNumNonlinSolvIters(mri_[0], &nni1);
      MRIStepGetNumLinIters(mri_[0], &nli1);
      MRIStepGetNumNonlinSolvConvFails(mri_[0], &ncf1);
      stats_.newton_iters += nni1 >= nni0 ? nni1 - nni0 : nni1;
      stats_.krylov_iters += nli1 >= nli0 ? nli1 - nli0 : nli1;
      stats_.newton_fails += ncf1 >= ncf0 ? ncf1 - ncf0 : ncf1;
      PetscCheck(error_ || (flag != ARK_CONV_FAILURE && flag != ARK_LSETUP_FAIL && flag != ARK_LSOLVE_FAIL),
                 PETSC_COMM_SELF, PETSC_ERR_NOT_CONVERGED,
                 "The implicit stages of the IMEX-MRI step from t = %g over %g did not converge "
                 "(%s): raise -arkode_krylov_maxl or -arkode_max_nonlin_iters, choose a stronger "
                 "-arkode_pc_type, or give a shorter slow step (-mr_dt_max)", t_, H_,
                 MRIStepGetReturnFlagName(flag));
    }
    // On several ranks the error is every rank's (the physics agrees on failures), its code
    // the failing rank's: whether it is a floating-point one is reduced.
    int failed[2] = {error_ == PETSC_ERR_FP, error_ != 0};
    PetscCall(phys_->MaxOverRanks(failed, 2));
    if (!fixed_ && flag < 0 && failed[0] && j_best_ > 0 && attempt < opts_.max_redo) {
      stats_.redone++;
      stats_.unstable++;
      j_cap = j_best_ - 1;
      PetscCall(VecCopy(y_start_, y_));
      // The limiter's pairs from a full F at the start (the failed step's last F was partial),
      // the stable steps those of the start as before.
      {
        const double *y;
        PetscCall(VecGetArrayRead(y_, &y));
        PetscCall(StableSteps(y));
        PetscCall(VecRestoreArrayRead(y_, &y));
      }
      dt_ = dt_start_;
      dt_fresh_ = true;
      continue;
    }
    if (failed[1]) {
      const char *text = nullptr;
      if (error_) PetscErrorMessage(error_, &text, nullptr);
      SETERRQ(PETSC_COMM_SELF, error_ ? error_ : PETSC_ERR_LIB, "The multirate step from t = %g over %g failed: %s (the "
              "integration has gone unstable, or the input is bad)", t_, H_,
              error_ ? (text ? text : "") : "on another MPI rank (its message says why)");
    }
    PetscCall(Flag(flag, "MRIStepEvolve"));
    stats_.class_steps[0]++;
    if (fixed_) {
      t_ = t_reached;
      break;
    }
    // Wake-up: particles whose stable step at the end is below the step they took.
    const double *y;
    PetscCall(VecGetArrayRead(y_, &y));
    PetscCall(StableSteps(y));
    PetscCall(VecRestoreArrayRead(y_, &y));
    std::int64_t woken = 0;  // over all ranks: every rank redoes the step, or none
    for (PetscInt a = 0; a < phys_->size(); ++a)
      if (dt_[a] < opts_.wake_safety * h_[class_[a]] && level_[a] < Lmax) {
        forced_[a] = std::max(level_[a] + 1, LevelOfStep(dt_[a], H_, Lmax));
        ++woken;
      }
    PetscCall(phys_->SumOverRanks(&woken, 1));
    dt_fresh_ = true;  // the next step classifies from these
    if (!woken || attempt >= opts_.max_redo) {
      t_ = t_reached;
      break;
    }
    dt_ = dt_start_;  // the redo classifies from the start's steps
    dt_fresh_ = true;
    // Again from the start, the woken particles on shorter steps.
    stats_.redone++;
    stats_.woken += woken;
    PetscCall(VecCopy(y_start_, y_));
  }
  stats_.slow_steps++;
  for (int d = 0; d < depth_; ++d) {
    stats_.class_particles[d] += (std::int64_t)rows_[d].size();
    if (d) stats_.fast_particle_steps += (std::int64_t)rows_[d].size();
  }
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

namespace sphark {

PetscErrorCode SumMultirateStats(const ActivePhysics &physics, MultirateStats *s) {
  PetscFunctionBeginUser;
  std::vector<std::int64_t> v = {s->particle_updates, s->full_rhs_rows, s->fast_particle_steps};
  v.insert(v.end(), s->class_particles, s->class_particles + kMaxClasses);
  PetscCall(physics.SumOverRanks(v.data(), (int)v.size()));
  s->particle_updates = v[0];
  s->full_rhs_rows = v[1];
  s->fast_particle_steps = v[2];
  std::copy(v.begin() + 3, v.end(), s->class_particles);
  PetscFunctionReturn(0);
}

}  // namespace sphark
