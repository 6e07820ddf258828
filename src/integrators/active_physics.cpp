// The physics of individual time steps on one rank (include/sphark/active_physics.hpp): the
// limiter's and the wake-up's neighbour reductions over Hydro's lists, restricted to the pairs
// of F (r_ab < max(h_a, h_b)) so that they do not depend on the lists' skin.
#include "sphark/active_physics.hpp"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <climits>

namespace sphark {

namespace {
// Sources (targets) per thread below which the reductions run on one thread.
constexpr PetscInt kMinParallelSpread = 64;
}  // namespace

PetscErrorCode ActivePhysics::SumOverRanks(std::int64_t *v, int n) const {
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_INT64_T, MPI_SUM, comm()));
  PetscFunctionReturn(0);
}

PetscErrorCode ActivePhysics::MaxOverRanks(int *v, int n) const {
  PetscFunctionBeginUser;
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_INT, MPI_MAX, comm()));
  PetscFunctionReturn(0);
}

PetscErrorCode HydroActivePhysics::PartnerMax(const int *value, const PetscInt *targets, PetscInt k, int *out) {
  PetscFunctionBeginUser;
#pragma omp parallel for schedule(dynamic, 64) if (k >= 2 * kMinParallelSpread)
  for (PetscInt i = 0; i < k; ++i) out[i] = PartnerMaxOf(*hydro_, targets[i], value);
  PetscFunctionReturn(0);
}

PetscErrorCode LimiterFixedPoint(ActivePhysics &physics, int delta, int finest, const std::vector<PetscInt> &candidates,
                                 int *level, PetscInt n, LimiterScratch *s) {
  PetscFunctionBeginUser;
  s->limited = candidates;
  for (;;) {
    const PetscInt m = (PetscInt)s->limited.size();
    s->partner.resize(m);
    PetscCall(physics.PartnerMax(level, s->limited.data(), m, s->partner.data()));
    s->raised.clear();
    for (PetscInt i = 0; i < m; ++i) {
      const PetscInt a = s->limited[i];
      if (s->partner[i] != INT_MIN && s->partner[i] - delta > level[a]) {
        level[a] = s->partner[i] - delta;
        s->raised.push_back(a);
      }
    }
    int changed = !s->raised.empty();
    PetscCall(physics.MaxOverRanks(&changed, 1));
    if (!changed) break;
    s->mark.assign(n, 0);
    PetscCall(physics.PartnerMark(s->raised.data(), (PetscInt)s->raised.size(), s->mark.data()));
    s->limited.clear();
    for (PetscInt a : candidates)
      if (s->mark[a] && level[a] < finest - delta) s->limited.push_back(a);
  }
  PetscFunctionReturn(0);
}

PetscErrorCode HydroActivePhysics::PartnerMark(const PetscInt *sources, PetscInt k, char *mark) {
  PetscFunctionBeginUser;
  for (PetscInt i = 0; i < k; ++i) ForEachPartner(*hydro_, sources[i], [&](PetscInt b) { mark[b] = 1; });
  PetscFunctionReturn(0);
}

PetscErrorCode HydroActivePhysics::SpreadMax(const int *value, const int *floor, const PetscInt *sources, PetscInt k,
                                             int *out, std::vector<PetscInt> *touched) {
  PetscFunctionBeginUser;
  source_value_.resize(k);
  for (PetscInt i = 0; i < k; ++i) source_value_[i] = value[sources[i]];
  SpreadMaxOver(*hydro_, sources, source_value_.data(), k, floor, out, touched);
  PetscFunctionReturn(0);
}

namespace {

// *p = max(*p, v) atomically; true if this call raised it from INT_MIN.
inline bool RaiseTo(int *p, int v) {
  std::atomic_ref<int> ref(*p);
  int cur = ref.load(std::memory_order_relaxed);
  while (cur < v)
    if (ref.compare_exchange_weak(cur, v, std::memory_order_relaxed)) return cur == INT_MIN;
  return false;
}

}  // namespace

void SpreadMaxOver(const Hydro &hydro, const PetscInt *sources, const int *value, PetscInt k, const int *floor,
                   int *out, std::vector<PetscInt> *touched) {
  if (k == 0) return;
  // A node whose floors are all >= value[i] holds no b that source i can raise.
  std::vector<int> node_min;
  hydro.ListTreeNodeMinimum(floor, &node_min);
  const int *nmin = node_min.data();
  const int threads = k >= 2 * kMinParallelSpread ? std::max(1, omp_get_max_threads()) : 1;
  std::vector<std::vector<PetscInt>> found(touched ? threads : 0);
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    std::vector<PetscInt> *mine = touched ? &found[omp_get_thread_num()] : nullptr;
#pragma omp for schedule(dynamic, 16)
    for (PetscInt i = 0; i < k; ++i) {
      const int v = value[i];
      ForEachWakeableIf(
          hydro, sources[i], [&](PetscInt b) { return v > floor[b]; }, [&](PetscInt node) { return v > nmin[node]; },
          [&](PetscInt b) {
            if (RaiseTo(&out[b], v) && mine) mine->push_back(b);
          });
    }
  }
  if (!touched) return;
  const size_t before = touched->size();
  for (const std::vector<PetscInt> &f : found) touched->insert(touched->end(), f.begin(), f.end());
  std::sort(touched->begin() + (std::ptrdiff_t)before, touched->end());
}

}  // namespace sphark
