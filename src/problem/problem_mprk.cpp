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
//
// On several ranks (DistributedHydro, include/sphark/distributed_hydro.hpp) each split's index
// set holds this rank's owned rows of it (an IS over the owned range of the state Vec), and each
// split's function evaluates them through DistributedHydro::RhsActive (ghosts, pair sums in
// global order). The classes and the buffer are the one-rank ones: min_a dt_a is an MPI
// minimum, dt_a < h is per particle, and the buffer's hops follow the relation r_ab < h_b (the
// scatter lists) through DistributedHydro::ScatterMark, which marks across ranks; which splits
// exist, the checks and the counts are decided on global sums. A migration (Problem::Migrate,
// between TSSolve calls) carries each particle's split with it and sets the splits again on
// the new owned rows (RestoreMprkSplits): classes, buffer and step stay those of the start.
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
  PetscErrorCode ierr = dist ? dist->RhsActive(u, rows.data(), (PetscInt)rows.size(), mprk.f.data(), nullptr)
                             : hydro.RhsActive(u, rows.data(), (PetscInt)rows.size(), mprk.f.data());
  PetscCall(VecRestoreArrayRead(U, &u));
  PetscCall(ierr);
  PetscCall(VecGetArray(F, &out));
  for (size_t i = 0; i < rows.size(); ++i)
    std::copy_n(&mprk.f[(size_t)rows[i] * bs], bs, &out[i * bs]);
  PetscCall(VecRestoreArray(F, &out));
  mprk.info.updates += mprk.total[split];  // the split's rows on all ranks (every call is collective)
  PetscFunctionReturn(0);
}

// Whether cond holds on some rank (the same answer on every rank). Collective.
PetscErrorCode Impl::AnyRank(bool cond, bool *any) const {
  PetscFunctionBeginUser;
  int v = cond ? 1 : 0;
  if (dist) PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_INT, MPI_MAX, comm));
  *any = v != 0;
  PetscFunctionReturn(0);
}

// The index sets of the splits over this rank's rows (mprk.rows), their functions, the fixed
// step; mprk.total and the counts of mprk.info from the rows on all ranks. A split exists when
// some rank has rows in it. Collective.
PetscErrorCode Impl::InstallMprkSplits(TS t) {
  PetscFunctionBeginUser;
  const int bs = layout.bs;
  for (int s = 0; s < 3; ++s) mprk.total[s] = (std::int64_t)mprk.rows[s].size();
  if (dist) PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, mprk.total, 3, MPI_INT64_T, MPI_SUM, comm));
  PetscInt first;
  PetscCall(VecGetOwnershipRange(templ, &first, nullptr));
  for (int s = 0; s < 3; ++s) {
    PetscCall(ISDestroy(&mprk.is[s]));
    if (mprk.total[s] == 0) continue;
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
  PetscCall(TSSetTimeStep(t, mprk.info.dt));
  mprk.info.slow = (PetscInt)mprk.total[0];
  mprk.info.buffer = (PetscInt)mprk.total[1];
  mprk.info.fast = (PetscInt)mprk.total[2];
  if (mprk.f.size() != (size_t)local_count() * bs) mprk.f.assign((size_t)local_count() * bs, 0);
  PetscFunctionReturn(0);
}

std::vector<int> Impl::MprkRoles() const {
  std::vector<int> role;
  if (!(mprk.info.ratio && completed_type == TSMPRK)) return role;
  role.assign(local_count(), -1);
  for (int s = 0; s < 3; ++s)
    for (PetscInt a : mprk.rows[s]) role[a] = s;
  return role;
}

PetscErrorCode Impl::RestoreMprkSplits(TS t, const std::vector<int> &role) {
  PetscFunctionBeginUser;
  const PetscInt n = local_count();
  PetscCheck((PetscInt)role.size() == n, PETSC_COMM_SELF, PETSC_ERR_PLIB,
             "-ts_type mprk: %zu splits carried for %" PetscInt_FMT " particles", role.size(), n);
  for (auto &r : mprk.rows) r.clear();
  mprk.info.classes.assign(n, 0);
  for (PetscInt a = 0; a < n; ++a) {
    PetscCheck(role[a] >= 0 && role[a] < 3, PETSC_COMM_SELF, PETSC_ERR_PLIB,
               "-ts_type mprk: particle %" PetscInt_FMT " carried no split", a);
    mprk.rows[role[a]].push_back(a);
    mprk.info.classes[a] = role[a] == 2;
  }
  PetscCall(InstallMprkSplits(t));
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
    const PetscErrorCode ierr = HydroRhs(y, mprk.f.data());
    PetscCall(VecRestoreArrayRead(Y, &y));
    PetscCall(ierr);
    if (dist) {
      for (PetscInt a = 0; a < n; ++a) dt[a] = dist->options().cfl * dist->h(a) / dist->v_sig(a);
    } else {
      const auto &aux = hydro.last();
      for (PetscInt a = 0; a < n; ++a) dt[a] = hydro.options().cfl * aux.h[a] / aux.v_sig[a];
    }
  }
  double dt_min = n > 0 ? *std::min_element(dt.begin(), dt.end()) : PETSC_INFINITY;
  if (dist) PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &dt_min, 1, MPI_DOUBLE, MPI_MIN, comm));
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
  bool any_given, wrong_size;
  PetscCall(AnyRank(!mprk.given.empty(), &any_given));
  PetscCall(AnyRank(any_given && (PetscInt)mprk.given.size() != n, &wrong_size));
  PetscCheck(!wrong_size, comm, PETSC_ERR_ARG_SIZ,
             "SetMprkClasses: the classes given do not match the particles (%zu classes for %" PetscInt_FMT
             " particles on this rank: give one per owned particle)", mprk.given.size(), n);
  if (any_given) {
    cls = mprk.given;
  } else {
    for (PetscInt a = 0; a < n; ++a) cls[a] = dt[a] < h ? 1 : 0;
  }
  // The buffer: slow particles within two hops of a fast one (b one hop from a: r_ab < h_b).
  std::vector<int> hops(n, 3);
  for (PetscInt a = 0; a < n; ++a)
    if (cls[a]) hops[a] = 0;
  if (!dist) {
    const NeighbourList &lists = hydro.scatter();
    for (int k = 1; k <= 2; ++k)
      for (PetscInt a = 0; a < n; ++a)
        if (hops[a] == k - 1)
          for (PetscInt j = lists.offset[a]; j < lists.offset[a + 1]; ++j)
            hops[lists.index[j]] = std::min(hops[lists.index[j]], k);
  } else {  // the same hops across the ranks: this rank's sources, the marks on their owners
    std::vector<PetscInt> sources;
    std::vector<char> mark;
    for (int k = 1; k <= 2; ++k) {
      sources.clear();
      for (PetscInt a = 0; a < n; ++a)
        if (hops[a] == k - 1) sources.push_back(a);
      mark.assign(n, 0);
      PetscCall(dist->ScatterMark(sources.data(), (PetscInt)sources.size(), mark.data()));
      for (PetscInt a = 0; a < n; ++a)
        if (mark[a]) hops[a] = std::min(hops[a], k);
    }
  }
  for (auto &r : mprk.rows) r.clear();
  for (PetscInt a = 0; a < n; ++a) mprk.rows[cls[a] ? 2 : hops[a] <= 2 ? 1 : 0].push_back(a);
  std::int64_t counts[3] = {(std::int64_t)mprk.rows[0].size(), (std::int64_t)mprk.rows[1].size(),
                            (std::int64_t)mprk.rows[2].size()};
  if (dist) PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, counts, 3, MPI_INT64_T, MPI_SUM, comm));
  PetscCheck(counts[2] > 0, comm, PETSC_ERR_ARG_WRONG, "-ts_type mprk: no particle is in the fast class");
  PetscCheck(counts[0] + counts[1] > 0, comm, PETSC_ERR_ARG_WRONG,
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
    counts[0] += counts[1];
    counts[1] = 0;
  }
  // With no buffer the slow split is TSMPRK's "slow" region evaluated at every stage (it takes
  // "slow" as its buffer when none is given); with no other slow particle the buffer is it.
  if (counts[0] == 0) std::swap(mprk.rows[0], mprk.rows[1]);
  mprk.info.ratio = ratio;
  mprk.info.dt = h;
  PetscCall(InstallMprkSplits(t));
  mprk.info.updates = counts[0] + counts[1] + counts[2];  // the classification's full F
  mprk.info.classes = cls;
  PetscCall(PetscInfo(t, "TSMPRK %s: %" PetscInt_FMT " slow, %" PetscInt_FMT " buffer, %" PetscInt_FMT
                      " fast particles, step %g (ratio %d)\n", type, mprk.info.slow,
                      mprk.info.buffer, mprk.info.fast, (double)h, ratio));
  PetscFunctionReturn(0);
}

PetscErrorCode Impl::MprkStepLimit(double *dt) {
  PetscFunctionBeginUser;
  double m[2] = {PETSC_INFINITY, PETSC_INFINITY};  // slow, fast
  if (dist) {  // h and v_sig of the owned particles at the last CFL evaluation
    const double cfl = dist->options().cfl;
    for (int s = 0; s < 3; ++s)
      for (PetscInt a : mprk.rows[s]) m[s == 2] = std::min(m[s == 2], cfl * dist->h(a) / dist->v_sig(a));
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, m, 2, MPI_DOUBLE, MPI_MIN, comm));
  } else {
    const auto &aux = hydro.last();
    const double cfl = hydro.options().cfl;
    for (int s = 0; s < 3; ++s)
      for (PetscInt a : mprk.rows[s]) m[s == 2] = std::min(m[s == 2], cfl * aux.h[a] / aux.v_sig[a]);
  }
  *dt = std::min(m[0], mprk.info.ratio * m[1]);
  PetscFunctionReturn(0);
}

PetscErrorCode Problem::SetMprkClasses(const std::vector<int> &cls) {
  PetscFunctionBeginUser;
  impl_->mprk.given = cls;
  PetscFunctionReturn(0);
}

const ProblemMprkSplit &Problem::mprk_split() const { return impl_->mprk.info; }

}  // namespace sphark
