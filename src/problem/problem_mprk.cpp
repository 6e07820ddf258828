// -ts_type mprk: PETSc's multirate partitioned Runge-Kutta methods (TSMPRK; Constantinescu &
// Sandu 2007, J. Sci. Comput. 33, 239) on two rate classes of sphark's particles. PETSc 3.18's
// TSMPRK (src/ts/impls/multirate/mprk.c) steps at a fixed step h (no error estimate, no
// adaptor); its fast rows take `ratio` substeps of the base method, its slow rows one step. With
// split right-hand sides (TSSetUseSplitRHSFunction) it evaluates
//   "fast"       F on the fast rows, at every stage;
//   "slowbuffer" F on the slow rows whose F depends on a fast particle, at every stage (the
//                slow method, with the fast neighbours at each stage's values);
//   "slow"       F on the other slow rows, only at the slow method's own stages (the others
//                repeat one: TSMPRK's rsb table).
// Each evaluates only its rows (Hydro::RhsActive: pair work O(rows x neighbours)) from the whole
// state, and returns them compactly (the split's layout). F_a depends on the particles in a's
// lists and on their densities, i.e. on particles up to two list hops away: the buffer is every
// slow particle within two hops of a fast one, so the slow split needs no fast value.
//
// Classes are fixed over a run: TSMPRK sizes its stage vectors by the index sets at TSSetUp. At
// the start every particle's stable step dt_a = C h_a / v_sig,a is computed (one full F); with
// r the method's ratio (2a22, p2, p3: 2; 2a32: 3) the step is h = r min_a dt_a (or -ts_dt) and
// the fast class is {a : dt_a < h}. The three-partition methods (2a23, 2a33) are refused; p2
// and p3 evaluate every slow row at every stage (see SetMprkSplits).
#include <petscts.h>

#include <algorithm>
#include <cstring>
#include <vector>

#include "problem/problem_impl.hpp"

namespace sphark {

namespace {

using Impl = Problem::Impl;

struct MprkMethod {
  const char *name;
  int ratio;         // substeps of the fast rows per step
  bool slow_region;  // a "slow" region apart from the buffer works (see SetMprkSplits)
};
constexpr MprkMethod kMethods[] = {{"2a22", 2, true}, {"2a32", 3, true}, {"p2", 2, false}, {"p3", 2, false}};
constexpr const char *kSplitName[3] = {"slow", "slowbuffer", "fast"};

template <int split>
PetscErrorCode SplitRhs(TS, PetscReal, Vec U, Vec F, void *ctx) {
  PetscFunctionBeginUser;
  PetscCall(static_cast<Impl *>(ctx)->MprkRhs(split, U, F));
  PetscFunctionReturn(0);
}

}  // namespace

PetscErrorCode Impl::MprkRhs(int split, Vec U, Vec F) {
  PetscFunctionBeginUser;
  const std::vector<PetscInt> &rows = mprk.rows[split];
  const int bs = layout.bs;
  const PetscScalar *u;
  PetscScalar *out;
  PetscCall(VecGetArrayRead(U, &u));
  PetscErrorCode ierr = hydro.RhsActive(u, rows.data(), (PetscInt)rows.size(), mprk.f.data());
  PetscCall(VecRestoreArrayRead(U, &u));
  PetscCall(ierr);
  PetscCall(VecGetArray(F, &out));
  for (size_t i = 0; i < rows.size(); ++i)
    std::copy_n(&mprk.f[(size_t)rows[i] * bs], bs, &out[i * bs]);
  PetscCall(VecRestoreArray(F, &out));
  mprk.info.updates += (std::int64_t)rows.size();
  PetscFunctionReturn(0);
}

PetscErrorCode Impl::SetMprkSplits(TS t) {
  PetscFunctionBeginUser;
  PetscBool is_mprk;
  PetscCall(PetscObjectTypeCompare((PetscObject)t, TSMPRK, &is_mprk));
  if (!is_mprk) PetscFunctionReturn(0);
  TSMPRKType type;
  PetscCall(TSMPRKGetType(t, &type));
  int ratio = 0;
  bool slow_region = false;
  for (const MprkMethod &m : kMethods)
    if (std::strcmp(type, m.name) == 0) ratio = m.ratio, slow_region = m.slow_region;
  PetscCheck(ratio, comm, PETSC_ERR_SUP,
             "-ts_mprk_type %s has three partitions (slow, medium, fast): sphark's TSMPRK split "
             "has two; give 2a22, 2a32, p2 or p3", type);
  PetscCheck(!dist, comm, PETSC_ERR_SUP, "-ts_type mprk runs on one MPI rank only for now");
  PetscCheck(!implicit.active(), comm, PETSC_ERR_SUP,
             "-ts_type mprk integrates the hydrodynamics only: drop -sph_conductivity, "
             "-sph_viscosity and -sph_cooling_rate, or use -ts_type mri (IMEX-MRI) or arkode");
  PetscCheck(terms.empty(), comm, PETSC_ERR_SUP,
             "-ts_type mprk evaluates F by class (Hydro::RhsActive): terms added with AddTerm are "
             "not part of it; use a single-rate type");
  PetscCheck(!layout.HasAlpha(), comm, PETSC_ERR_SUP,
             "-ts_type mprk: the Cullen & Dehnen switch (-sph_av_switch cullen-dehnen) needs the "
             "neighbours' accelerations, which F on a class does not compute; use -ts_type kdkbins "
             "or a single-rate type");
  const PetscInt n = local_count();
  const int bs = layout.bs;
  // The stable steps at the start (one full F).
  Vec Y;
  PetscCall(TSGetSolution(t, &Y));
  PetscCheck(Y, comm, PETSC_ERR_ORDER, "-ts_type mprk: the TS has no solution vector yet");
  mprk.f.assign((size_t)n * bs, 0);
  std::vector<double> dt(n);
  {
    const PetscScalar *y;
    PetscCall(VecGetArrayRead(Y, &y));
    const PetscErrorCode ierr = hydro.Rhs(y, mprk.f.data());
    PetscCall(VecRestoreArrayRead(Y, &y));
    PetscCall(ierr);
    const auto &aux = hydro.last();
    for (PetscInt a = 0; a < n; ++a) dt[a] = hydro.options().cfl * aux.h[a] / aux.v_sig[a];
  }
  const double dt_min = *std::min_element(dt.begin(), dt.end());
  PetscBool dt_given;
  PetscReal h = ratio * dt_min;
  const char *prefix;
  PetscCall(TSGetOptionsPrefix(t, &prefix));
  PetscCall(PetscOptionsHasName(nullptr, prefix, "-ts_dt", &dt_given));
  if (dt_given) PetscCall(TSGetTimeStep(t, &h));
  PetscCheck(h > 0 && h <= ratio * dt_min * (1 + 1e-12), comm, PETSC_ERR_ARG_OUTOFRANGE,
             "-ts_type mprk -ts_mprk_type %s: the step %g gives the fast class substeps of %g, "
             "longer than the smallest stable step %g; give -ts_dt <= %g", type, (double)h,
             (double)h / ratio, dt_min, ratio * dt_min);
  // Classes: given, or fast where the stable step is below the step.
  std::vector<int> cls(n);
  if (!mprk.given.empty()) {
    PetscCheck((PetscInt)mprk.given.size() == n, comm, PETSC_ERR_ARG_SIZ,
               "SetMprkClasses: %zu classes for %" PetscInt_FMT " particles", mprk.given.size(), n);
    cls = mprk.given;
  } else {
    for (PetscInt a = 0; a < n; ++a) cls[a] = dt[a] < h ? 1 : 0;
  }
  // The buffer: slow particles within two list hops of a fast one.
  const NeighbourList &lists = hydro.scatter();
  std::vector<int> hops(n, 3);
  for (PetscInt a = 0; a < n; ++a)
    if (cls[a]) hops[a] = 0;
  for (int k = 1; k <= 2; ++k)
    for (PetscInt a = 0; a < n; ++a)
      if (hops[a] == k - 1)
        for (PetscInt j = lists.offset[a]; j < lists.offset[a + 1]; ++j)
          hops[lists.index[j]] = std::min(hops[lists.index[j]], k);
  for (auto &r : mprk.rows) r.clear();
  for (PetscInt a = 0; a < n; ++a) mprk.rows[cls[a] ? 2 : hops[a] <= 2 ? 1 : 0].push_back(a);
  PetscCheck(!mprk.rows[2].empty(), comm, PETSC_ERR_ARG_WRONG,
             "-ts_type mprk: no particle is in the fast class");
  PetscCheck(mprk.rows[0].size() + mprk.rows[1].size() > 0, comm, PETSC_ERR_ARG_WRONG,
             "-ts_type mprk: every particle is in the fast class (the stable steps are within a "
             "factor %d): use a single-rate type such as rk", ratio);
  // p2 and p3 repeat slow stages between computed ones (rsb = {0,0,2,0,4}, ...), and PETSc
  // 3.18's split step and step completion index the repeated stage's weight by its stage number
  // (ws[rsb[j] - 1]), not by its place among the computed slow stages: right for 2a22 and 2a32
  // (whose repeats follow all computed stages), wrong for p2 and p3 (an O(1) error, measured
  // 0.11 at every step size). For them every slow particle goes to the buffer role: TSMPRK takes
  // "slow" as the buffer when no "slowbuffer" is given and evaluates it at every stage.
  if (!slow_region) {
    mprk.rows[0].insert(mprk.rows[0].end(), mprk.rows[1].begin(), mprk.rows[1].end());
    std::sort(mprk.rows[0].begin(), mprk.rows[0].end());
    mprk.rows[1].clear();
  }
  // With no buffer the slow split is TSMPRK's "slow" region evaluated at every stage (it takes
  // "slow" as its buffer when none is given); with no other slow particle the buffer is it.
  if (mprk.rows[0].empty()) std::swap(mprk.rows[0], mprk.rows[1]);
  PetscInt first;
  PetscCall(VecGetOwnershipRange(templ, &first, nullptr));
  for (int s = 0; s < 3; ++s) {
    PetscCall(ISDestroy(&mprk.is[s]));
    if (mprk.rows[s].empty()) continue;
    std::vector<PetscInt> idx;
    for (PetscInt a : mprk.rows[s])
      for (int j = 0; j < bs; ++j) idx.push_back(first + a * bs + j);
    PetscCall(ISCreateGeneral(comm, (PetscInt)idx.size(), idx.data(), PETSC_COPY_VALUES, &mprk.is[s]));
    PetscCall(TSRHSSplitSetIS(t, kSplitName[s], mprk.is[s]));
  }
  if (mprk.is[0]) PetscCall(TSRHSSplitSetRHSFunction(t, kSplitName[0], nullptr, SplitRhs<0>, this));
  if (mprk.is[1]) PetscCall(TSRHSSplitSetRHSFunction(t, kSplitName[1], nullptr, SplitRhs<1>, this));
  PetscCall(TSRHSSplitSetRHSFunction(t, kSplitName[2], nullptr, SplitRhs<2>, this));
  PetscCall(TSSetUseSplitRHSFunction(t, PETSC_TRUE));
  TSAdapt adapt;
  PetscCall(TSGetAdapt(t, &adapt));
  PetscCall(TSAdaptSetType(adapt, TSADAPTNONE));  // TSMPRK has no error estimate
  PetscCall(TSSetTimeStep(t, h));
  mprk.info.slow = (PetscInt)mprk.rows[0].size();
  mprk.info.buffer = (PetscInt)mprk.rows[1].size();
  mprk.info.fast = (PetscInt)mprk.rows[2].size();
  mprk.info.ratio = ratio;
  mprk.info.dt = h;
  mprk.info.updates = n;  // the classification's full F
  mprk.info.classes = cls;
  PetscCall(PetscInfo(t, "TSMPRK %s: %" PetscInt_FMT " slow, %" PetscInt_FMT " buffer, %" PetscInt_FMT
                      " fast particles, step %g (ratio %d)\n", type, mprk.info.slow,
                      mprk.info.buffer, mprk.info.fast, (double)h, ratio));
  PetscFunctionReturn(0);
}

PetscErrorCode Impl::MprkStepLimit(double *dt) {
  PetscFunctionBeginUser;
  const auto &aux = hydro.last();
  const double cfl = hydro.options().cfl;
  double slow = PETSC_INFINITY, fast = PETSC_INFINITY;
  for (int s = 0; s < 3; ++s)
    for (PetscInt a : mprk.rows[s]) {
      const double dt_a = cfl * aux.h[a] / aux.v_sig[a];
      (s == 2 ? fast : slow) = std::min(s == 2 ? fast : slow, dt_a);
    }
  *dt = std::min(slow, mprk.info.ratio * fast);
  PetscFunctionReturn(0);
}

PetscErrorCode Problem::SetMprkClasses(const std::vector<int> &cls) {
  PetscFunctionBeginUser;
  impl_->mprk.given = cls;
  PetscFunctionReturn(0);
}

const ProblemMprkSplit &Problem::mprk_split() const { return impl_->mprk.info; }

}  // namespace sphark
