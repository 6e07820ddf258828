// sphark/active_physics.hpp — what an integrator on individual time steps (-ts_type kdkbins,
// include/sphark/timebins.hpp) needs of the physics, on one rank or on many: F on an active
// subset of the owned particles, each owned particle's h and v_sig, and the two neighbour
// reductions of the time-step limiter (Saitoh & Makino 2009, ApJ 697, L99) and the wake-up
// (Durier & Dalla Vecchia 2012, MNRAS 419, 465).
//
// The neighbour relation of the limiter is the pair relation of F, r_ab < max(h_a, h_b)
// (minimum image; h the kernel support), that of the wake-up r_ab < max(1.3 h_a, h_b) (below),
// at the positions and h of the last RhsActive, and every pair either is asked about has an
// active particle a: every b with r_ab < h_b is among the particles whose h that call solved
// (the members of a's list), so the h read are fresh and the relation is a function of the
// state, not of the history of the neighbour lists (a Verlet list also holds particles within
// its skin, and the lists of ranks are rebuilt at other times than one rank's). So the levels,
// and hence the active sets, do not depend on the rank count (to the rounding of h and of the
// distances at a threshold).
//
// One rank: HydroActivePhysics (src/integrators/active_physics.cpp) over Hydro::RhsActive and
// its lists. More ranks: DistributedActivePhysics (include/sphark/distributed_hydro.hpp,
// src/parallel/distributed_active.cpp), the same over the ghosts.
#pragma once

#include <petscsys.h>

#include <algorithm>
#include <climits>
#include <cstdint>
#include <vector>

#include "sphark/hydro.hpp"

namespace sphark {

class ActivePhysics {
 public:
  virtual ~ActivePhysics() = default;
  virtual MPI_Comm comm() const = 0;                  // PETSC_COMM_SELF on one rank
  virtual PetscInt size() const = 0;                  // owned particles: the rows of the state
  virtual const StateLayout &layout() const = 0;
  virtual const HydroOptions &options() const = 0;
  virtual int dim() const = 0;
  // The rows active[0..k) (owned indices, ascending) of f as Hydro::RhsActive writes them at y
  // (n owned rows of bs values); the other rows of f hold each particle's derivatives of its
  // last update (others_in_f: the viscosity switch reads its neighbours' accelerations from
  // them) and are left as they are. cost: this rank's counts. Collective.
  virtual PetscErrorCode RhsActive(const double *y, const PetscInt *active, PetscInt k, double *f,
                                   Hydro::ActiveCost *cost) = 0;
  // F on every owned row at y (n owned rows of bs values; -ts_type mri's classification): then
  // h and v_sig below are this evaluation's for every owned particle, and the neighbour
  // reductions read its pairs (every owned particle counts as active in it). Collective.
  virtual PetscErrorCode Rhs(const double *y, double *f) = 0;
  // h and v_sig of owned particle a at the last RhsActive that had it active (or the last Rhs).
  virtual double h(PetscInt a) const = 0;
  virtual double v_sig(PetscInt a) const = 0;
  // out[i] = max of value[b] over the owned or other ranks' particles b paired with owned
  // particle targets[i] (b != a), INT_MIN with none. value: one per owned particle, on every
  // rank. The targets must have been active in the last RhsActive. Collective.
  virtual PetscErrorCode PartnerMax(const int *value, const PetscInt *targets, PetscInt k, int *out) = 0;
  // mark[b] = 1 for every owned b paired with a source a (r_ab < max(h_a, h_b), b != a; the
  // sources active in the last RhsActive, on any rank; sources[0..k) this rank's, owned
  // indices); mark: one per owned particle, left as it is elsewhere. Collective.
  virtual PetscErrorCode PartnerMark(const PetscInt *sources, PetscInt k, char *mark) = 0;
  // out[b] = max(out[b], value[a]) for every owned b and every source a (active in the last
  // RhsActive, on any rank; sources[0..k) are this rank's, owned indices) with
  // r_ab < max(kWakeReach h_a, h_b) (ForEachWakeable below), b != a, and value[a] > floor[b]
  // (the only sources that can matter to b: a floor of INT_MAX leaves b out, at no distance).
  // value, floor and out: one per owned particle; out is INT_MIN on entry except where set
  // before. touched gets every owned b whose out was INT_MIN and is not now, once each,
  // ascending. Collective.
  virtual PetscErrorCode SpreadMax(const int *value, const int *floor, const PetscInt *sources, PetscInt k,
                                   int *out, std::vector<PetscInt> *touched) = 0;
  // Sums and maxima over the ranks (identity on one rank). Collective.
  virtual PetscErrorCode SumOverRanks(std::int64_t *v, int n) const;
  virtual PetscErrorCode MaxOverRanks(int *v, int n) const;
};

// One rank: all particles are owned.
class HydroActivePhysics : public ActivePhysics {
 public:
  explicit HydroActivePhysics(Hydro *hydro) : hydro_(hydro) {}
  MPI_Comm comm() const override { return PETSC_COMM_SELF; }
  PetscInt size() const override { return hydro_->size(); }
  const StateLayout &layout() const override { return hydro_->layout(); }
  const HydroOptions &options() const override { return hydro_->options(); }
  int dim() const override { return hydro_->kernel().dim(); }
  PetscErrorCode RhsActive(const double *y, const PetscInt *active, PetscInt k, double *f,
                           Hydro::ActiveCost *cost) override {
    return hydro_->RhsActive(y, active, k, f, cost, /*others_in_f=*/true);
  }
  PetscErrorCode Rhs(const double *y, double *f) override { return hydro_->Rhs(y, f); }
  double h(PetscInt a) const override { return hydro_->last().h[a]; }
  double v_sig(PetscInt a) const override { return hydro_->last().v_sig[a]; }
  PetscErrorCode PartnerMax(const int *value, const PetscInt *targets, PetscInt k, int *out) override;
  PetscErrorCode PartnerMark(const PetscInt *sources, PetscInt k, char *mark) override;
  PetscErrorCode SpreadMax(const int *value, const int *floor, const PetscInt *sources, PetscInt k, int *out,
                           std::vector<PetscInt> *touched) override;

 private:
  Hydro *hydro_;
  std::vector<int> source_value_;
};

// The time-step limiter's fixed point over the pairs of F (Saitoh & Makino 2009, ApJ 697, L99;
// ActivePhysics::PartnerMax): the levels of the candidates (owned indices, each below
// finest - delta; finest the finest level of all, over the ranks) raised until
// level_a >= level_b - delta for every candidate a and pair partner b. The least such levels,
// whatever the order of the raises, so the same on any number of ranks. A particle at
// finest - delta or above is never raised (no partner is finer than finest); after the first
// sweep only the candidates paired with one just raised are asked again, whether or not the last
// sweep asked them (the others' partner maxima are unchanged). level: one per owned particle
// (n); scratch: kept between calls. Collective.
struct LimiterScratch {
  std::vector<PetscInt> limited, raised;
  std::vector<int> partner;
  std::vector<char> mark;
};
PetscErrorCode LimiterFixedPoint(ActivePhysics &physics, int delta, int finest, const std::vector<PetscInt> &candidates,
                                 int *level, PetscInt n, LimiterScratch *scratch);

// The pair relation of the reductions, over a Hydro's lists (its wrapped positions and h of the
// last evaluation): fn(b) for every b in a's list with r_ab < max(h_a, h_b), b != a.
template <class Fn>
inline void ForEachPartner(const Hydro &hydro, PetscInt a, Fn &&fn) {
  const double *x = hydro.wrapped_positions().data();
  const std::vector<double> &h = hydro.last().h;
  const Box &box = hydro.box();
  for (const PetscInt *pb = hydro.list_begin(a); pb != hydro.list_end(a); ++pb) {
    const PetscInt b = *pb;
    if (b == a) continue;
    const double r = std::max(h[a], h[b]);
    if (box.distance2(&x[3 * (size_t)a], &x[3 * (size_t)b]) < r * r) fn(b);
  }
}

// The largest value[b] over a's partners (ForEachPartner), INT_MIN with none: an entry that
// cannot raise the maximum found so far is not measured (the same maximum, fewer distances).
inline int PartnerMaxOf(const Hydro &hydro, PetscInt a, const int *value) {
  const double *x = hydro.wrapped_positions().data();
  const std::vector<double> &h = hydro.last().h;
  const Box &box = hydro.box();
  int m = INT_MIN;
  for (const PetscInt *pb = hydro.list_begin(a); pb != hydro.list_end(a); ++pb) {
    const PetscInt b = *pb;
    if (b == a || value[b] <= m) continue;
    const double r = std::max(h[a], h[b]);
    if (box.distance2(&x[3 * (size_t)a], &x[3 * (size_t)b]) < r * r) m = value[b];
  }
  return m;
}

// The wake-up's relation, wider than the pairs: r_ab < max(kWakeReach h_a, h_b) for a waking
// particle a. With the pairs alone (r_ab < max(h_a, h_b), as SWIFT's limiter) Sedov 3-D at 32^3
// (gamma 1.4, CFL 0.2) changed its energy by 1.11e-3; the particles just outside a's kernel
// enter it within their long steps: waking them too (1.3 h_a) gives 8.7e-4 (docs/multirate.md).
// Where a's list is known to hold every particle within kWakeReach h_a (its coverage, the list
// radius less the displacements since the build, exceeds it) the relation is the list filtered
// by the exact criterion at the current positions: the same set as a tree query, whenever the
// lists were built. Elsewhere a tree query for the first part and the list for the second (b is
// among a's list members, whose h are fresh). fallbacks, if given, counts the tree queries.
inline constexpr double kWakeReach = 1.3;
// The same for the b that wanted(b) accepts (tested before any distance), with the tree query
// skipping the nodes keep(node) refuses (it may refuse only nodes that hold no wanted b).
template <class Wanted, class Keep, class Fn>
inline void ForEachWakeableIf(const Hydro &hydro, PetscInt a, Wanted &&wanted, Keep &&keep, Fn &&fn,
                              std::int64_t *fallbacks = nullptr) {
  const double *x = hydro.wrapped_positions().data();
  const std::vector<double> &h = hydro.last().h;
  const Box &box = hydro.box();
  const double reach = kWakeReach * h[a], reach2 = reach * reach;
  const double *xa = &x[3 * (size_t)a];
  if (reach < hydro.list_coverage(a)) {
    for (const PetscInt *pb = hydro.list_begin(a); pb != hydro.list_end(a); ++pb) {
      const PetscInt b = *pb;
      if (b == a || !wanted(b)) continue;
      const double d2 = box.distance2(xa, &x[3 * (size_t)b]);
      if (d2 < reach2 || d2 < h[b] * h[b]) fn(b);
    }
    return;
  }
  if (fallbacks) ++*fallbacks;
  hydro.ForEachWithinIf(a, reach, wanted, keep, fn);
  for (const PetscInt *pb = hydro.list_begin(a); pb != hydro.list_end(a); ++pb) {
    const PetscInt b = *pb;
    if (b == a || !wanted(b)) continue;
    const double d2 = box.distance2(xa, &x[3 * (size_t)b]);
    if (d2 >= reach2 && d2 < h[b] * h[b]) fn(b);
  }
}
template <class Fn>
inline void ForEachWakeable(const Hydro &hydro, PetscInt a, Fn &&fn, std::int64_t *fallbacks = nullptr) {
  ForEachWakeableIf(
      hydro, a, [](PetscInt) { return true; }, [](PetscInt) { return true; }, fn, fallbacks);
}

// The wake-up's spread over one Hydro's particles (the owned and ghost particles of a rank):
// out[b] = max(out[b], value[i]) for every source a = sources[i] and every b with
// ForEachWakeable(a) and value[i] > floor[b]. The sources are divided among the threads; out is
// raised atomically (a maximum: the same whatever the order). touched, if given, gets every b
// whose out was INT_MIN and is not now, once each, ascending. The tree queries skip the nodes
// whose floors are all at least value[i] (KdTree::NodeMinimum).
void SpreadMaxOver(const Hydro &hydro, const PetscInt *sources, const int *value, PetscInt k, const int *floor,
                   int *out, std::vector<PetscInt> *touched);

}  // namespace sphark
