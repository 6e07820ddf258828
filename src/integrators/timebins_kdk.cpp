// SWIFT-style kick-drift-kick leapfrog on power-of-two time bins (include/sphark/timebins.hpp),
// with the Saitoh & Makino (2009) limiter and the Durier & Dalla Vecchia (2012) wake-up.
#include "sphark/timebins.hpp"

#include <algorithm>
#include <climits>
#include <cmath>

#include "sphark/rate_classes.hpp"

namespace sphark {

namespace {
// Below this many particles the per-tick streams over N run on one thread.
constexpr PetscInt kMinParallelStream = 4096;
}  // namespace

PetscErrorCode TimeBinKDK::Setup(Hydro *hydro, const TimeBinOptions &opts, Vec y, double t0,
                                 double t_end) {
  PetscFunctionBeginUser;
  own_phys_ = std::make_unique<HydroActivePhysics>(hydro);
  PetscCall(Setup(own_phys_.get(), opts, y, t0, t_end));
  PetscFunctionReturn(0);
}

PetscErrorCode TimeBinKDK::Setup(ActivePhysics *physics, const TimeBinOptions &opts, Vec y, double t0,
                                 double t_end) {
  PetscFunctionBeginUser;
  PetscCheck(t_end > t0, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "The end time %g is not after the start %g", t_end, t0);
  PetscCheck(opts.max_level >= 1 && opts.max_level <= 60, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "Time bins: max level %" PetscInt_FMT " not in 1..60", opts.max_level);
  if (own_phys_.get() != physics) own_phys_.reset();
  phys_ = physics;
  opts_ = opts;
  y_ = y;
  t0_ = t0;
  end_ = std::int64_t(1) << opts.max_level;
  dt_tick_ = (t_end - t0) / (double)end_;
  now_ = 0;
  dim_ = physics->dim();
  bs_ = physics->layout().bs;
  const PetscInt n = physics->size();
  PetscInt len;
  PetscCall(VecGetLocalSize(y, &len));
  PetscCheck(len == n * bs_, PETSC_COMM_SELF, PETSC_ERR_ARG_SIZ,
             "The state has %" PetscInt_FMT " values; the physics expects %" PetscInt_FMT, len, n * bs_);
  const double *py;
  PetscCall(VecGetArrayRead(y, &py));
  state_.assign(py, py + (size_t)n * bs_);
  PetscCall(VecRestoreArrayRead(y, &py));
  v_half_ = state_;  // the half-step values of every kicked field (v, rho, e); r unused
  acc_.assign(state_.size(), 0.0);
  f_.assign(state_.size(), 0.0);
  begin_.assign(n, 0);
  finish_.assign(n, 0);
  level_.assign(n, 0);
  members_.assign(opts.max_level + 1, {});
  slot_.assign(n, -1);
  listed_.assign(n, 0);
  kicked_.clear();
  demand_.assign(n, INT_MIN);
  touched_.clear();
  const StateLayout &lay = physics->layout();
  for (int j = 0; j < bs_; ++j)
    if (j < lay.r || j >= lay.r + dim_) kicked_.push_back(j);
  stats_ = TimeBinStats();
  stats_.per_level.assign(opts.max_level + 1, 0);
  // Every particle is due at the start.
  std::vector<PetscInt> all(n);
  for (PetscInt a = 0; a < n; ++a) all[a] = a;
  PetscCall(Force(all));
  PetscCall(NewSteps(all));
  PetscFunctionReturn(0);
}

// F on the active set at the current (drifted, predicted) state; its rows into acc_.
PetscErrorCode TimeBinKDK::Force(const std::vector<PetscInt> &active) {
  PetscFunctionBeginUser;
  Hydro::ActiveCost cost;
  // f_ keeps every particle's derivatives of its last kick: what the viscosity switch of the
  // active ones reads of an inactive neighbour (its acceleration; SWIFT's time bins likewise).
  PetscCall(phys_->RhsActive(state_.data(), active.data(), (PetscInt)active.size(), f_.data(), &cost));
  stats_.solved += cost.solved;
  stats_.pair_entries += (std::int64_t)cost.density_pairs + cost.force_pairs;
  for (PetscInt a : active)
    for (int j = 0; j < bs_; ++j) acc_[(size_t)a * bs_ + j] = f_[(size_t)a * bs_ + j];
  stats_.particle_updates += (std::int64_t)active.size();
  PetscFunctionReturn(0);
}

// New levels for the active particles (CFL, alignment, limiter), the wake-up of their inactive
// neighbours, and the first half kick of the active ones. Every decision reads the pairs of F
// and the levels as they stand (no particle order), so it is the same on any number of ranks.
PetscErrorCode TimeBinKDK::NewSteps(const std::vector<PetscInt> &active) {
  PetscFunctionBeginUser;
  const int L = (int)opts_.max_level, delta = (int)opts_.limiter;
  const double cfl = phys_->options().cfl, T = dt_tick_ * (double)end_;
  for (PetscInt a : active) {
    int level = LevelOfStep(cfl * phys_->h(a) / phys_->v_sig(a), T, L);
    // A step starts on its own grid: the tick must be a multiple of its length.
    while (level < L && now_ % LevelTicks(level, L) != 0) ++level;
    level_[a] = level;
  }
  // Limiter: no active particle more than delta levels slower than a pair partner, at the
  // partners' levels as they stand (the active ones' just set, the others' current), to its
  // fixed point (LimiterFixedPoint).
  int finest_all = INT_MIN;
  for (int l : level_) finest_all = std::max(finest_all, l);
  PetscCall(phys_->MaxOverRanks(&finest_all, 1));
  candidates_.clear();
  for (PetscInt a : active)
    if (level_[a] < finest_all - delta) candidates_.push_back(a);
  PetscCall(LimiterFixedPoint(*phys_, delta, finest_all, candidates_, level_.data(), (PetscInt)level_.size(), &limiter_));
  // The start of the time line: every particle on the finest level in use (-kdk_fine_start).
  // The levels of the initial state know nothing of the forces to come: next to a hot region the
  // limiter's cascade let each ring of cold particles take 4 times the step of the ring inside
  // it while the hot gas's pressure switched their force on within that step, and no wake-up
  // fires there (the levels never change). From here each particle lengthens its step as the
  // time line allows (step 4 above).
  if (now_ == 0 && opts_.fine_start) {
    int finest = 0;
    for (PetscInt a : active) finest = std::max(finest, level_[a]);
    PetscCall(phys_->MaxOverRanks(&finest, 1));
    for (PetscInt a : active) level_[a] = finest;
  }
  for (PetscInt a : active) begin_[a] = now_;
  // Wake-up: an inactive neighbour too slow for the fastest of its active neighbours, woken once
  // to the level that one demands.
  if (opts_.wake) {
    // Only an inactive particle not due now can be woken, and only by a source more than delta
    // levels finer than it: a source at most delta above the coarsest such particle wakes no
    // one, and leaving it out changes no wake-up (the demand that decides is another source's).
    // floor_[b]: a source wakes b only above it (level_a - delta > level_b), INT_MAX where b
    // cannot be woken; the spread measures no pair a source cannot matter to.
    int coarsest = INT_MAX;
    floor_.resize(level_.size());
    for (PetscInt b = 0; b < (PetscInt)level_.size(); ++b) {
      const bool wakeable = begin_[b] != now_ && finish_[b] > now_;
      floor_[b] = wakeable ? level_[b] + delta : INT_MAX;
      if (wakeable) coarsest = std::min(coarsest, level_[b]);
    }
    int neg = -coarsest;
    PetscCall(phys_->MaxOverRanks(&neg, 1));
    coarsest = -neg;
    limited_.clear();
    for (PetscInt a : active)
      if ((std::int64_t)level_[a] - delta > (std::int64_t)coarsest) limited_.push_back(a);
    PetscCall(phys_->SpreadMax(level_.data(), floor_.data(), limited_.data(), (PetscInt)limited_.size(), demand_.data(), &touched_));
    for (PetscInt b : touched_) {
      const int demanded = demand_[b] - delta;
      demand_[b] = INT_MIN;
      if (level_[b] >= demanded || finish_[b] <= now_ || begin_[b] == now_) continue;  // fast enough, or due now
      const std::int64_t ticks = LevelTicks(demanded, L);
      const std::int64_t end = std::min(finish_[b], (now_ / ticks + 1) * ticks);
      // The half kick of b was for its old step: correct it to the shortened one.
      const double change = 0.5 * dt_tick_ * (double)((end - begin_[b]) - (finish_[b] - begin_[b]));
      for (int j : kicked_) v_half_[(size_t)b * bs_ + j] += change * acc_[(size_t)b * bs_ + j];
      finish_[b] = end;
      level_[b] = demanded;
      Relist(b);
      ++stats_.woken;
    }
    touched_.clear();
  }
  // First half kick of the active particles: v_half = v + a dt/2 (and rho, e likewise).
  for (PetscInt a : active) {
    const std::int64_t ticks = LevelTicks(level_[a], L);
    finish_[a] = now_ + ticks;
    Relist(a);
    const double half = 0.5 * dt_tick_ * (double)ticks;
    for (int j : kicked_) v_half_[(size_t)a * bs_ + j] = state_[(size_t)a * bs_ + j] + half * acc_[(size_t)a * bs_ + j];
    stats_.per_level[level_[a]]++;
  }
  PetscFunctionReturn(0);
}

void TimeBinKDK::Relist(PetscInt a) {
  if (slot_[a] >= 0 && listed_[a] == level_[a]) return;
  if (slot_[a] >= 0) {  // out of its old level: the last member takes its place
    std::vector<PetscInt> &old = members_[listed_[a]];
    const PetscInt moved = old.back();
    old[slot_[a]] = moved;
    slot_[moved] = slot_[a];
    old.pop_back();
  }
  listed_[a] = level_[a];
  slot_[a] = (PetscInt)members_[level_[a]].size();
  members_[level_[a]].push_back(a);
}

PetscErrorCode TimeBinKDK::Step(double *t) {
  PetscFunctionBeginUser;
  PetscCheck(!done(), PETSC_COMM_SELF, PETSC_ERR_ARG_WRONGSTATE, "The time-bin run is at its end");
  const PetscInt n = phys_->size();
  const StateLayout &lay = phys_->layout();
  // The next tick: the end of the current step of the finest level in use; due then are the
  // members of every level whose grid it is on (their steps all end there), in index order as
  // the limiter and wake-up expect.
  const int L = (int)opts_.max_level;
  int finest = L;
  while (finest >= 0 && members_[finest].empty()) --finest;  // -1: this rank has no particle
  PetscCall(phys_->MaxOverRanks(&finest, 1));
  PetscCheck(finest >= 0, PETSC_COMM_SELF, PETSC_ERR_PLIB, "Time bins: no particle is on a level");
  const std::int64_t next = (now_ / LevelTicks(finest, L) + 1) * LevelTicks(finest, L);
  active_.clear();
  for (int l = 0; l <= finest; ++l)
    if (next % LevelTicks(l, L) == 0) active_.insert(active_.end(), members_[l].begin(), members_[l].end());
  std::sort(active_.begin(), active_.end());
  for (PetscInt a : active_)
    PetscCheck(finish_[a] == next, PETSC_COMM_SELF, PETSC_ERR_PLIB,
               "Time bins: particle %" PetscInt_FMT " on level %d ends its step at tick %lld, not %lld",
               a, level_[a], (long long)finish_[a], (long long)next);
  const double dt = dt_tick_ * (double)(next - now_);
  // Drift every position (v_half constant since the particle's last kick), and predict every
  // kicked field to the tick from the last kick: q = q_half + dq/dt (t - t_mid); at a particle's
  // step end this is its second half kick. One stream of a few operations per particle,
  // threaded (each particle's values on their own: the same bits on any thread count).
  const int nk = (int)kicked_.size(), r = lay.r, v = lay.v, d = dim_, bs = bs_;
  const int *kicked = kicked_.data();
  double *state = state_.data();
  const double *half_state = v_half_.data(), *rate = acc_.data();
  const double tick = dt_tick_, t_next = (double)next;
  const std::int64_t *begin = begin_.data(), *finish = finish_.data();
#pragma omp parallel for schedule(static) if (n >= kMinParallelStream)
  for (PetscInt a = 0; a < n; ++a) {
    double *s = state + (size_t)a * bs;
    const double *h = half_state + (size_t)a * bs, *q = rate + (size_t)a * bs;
    for (int k = 0; k < d; ++k) s[r + k] += dt * h[v + k];
    const double since_mid = tick * (t_next - 0.5 * (double)(begin[a] + finish[a]));
    for (int i = 0; i < nk; ++i) s[kicked[i]] = h[kicked[i]] + since_mid * q[kicked[i]];
  }
  now_ = next;
  const std::vector<PetscInt> &active = active_;
  // The force at the drifted positions (with the predicted v and e of the step end), then the
  // second half kick with it: q = q_half + dq/dt(new) dt_old/2.
  PetscCall(Force(active));
  for (PetscInt a : active) {
    const double half = 0.5 * dt_tick_ * (double)(finish_[a] - begin_[a]);
    for (int i = 0; i < nk; ++i) {
      const size_t j = (size_t)a * bs_ + kicked[i];
      state_[j] = v_half_[j] + half * acc_[j];
    }
  }
  if (!done()) PetscCall(NewSteps(active));
  ++stats_.ticks;
  last_dt_ = dt;
  double *py;
  PetscCall(VecGetArray(y_, &py));
  PetscCall(PetscArraycpy(py, state_.data(), state_.size()));
  PetscCall(VecRestoreArray(y_, &py));
  *t = time();
  PetscFunctionReturn(0);
}

}  // namespace sphark

namespace sphark {

PetscErrorCode SumTimeBinStats(const ActivePhysics &physics, TimeBinStats *s) {
  PetscFunctionBeginUser;
  std::vector<std::int64_t> v = {s->particle_updates, s->woken, s->solved, s->pair_entries};
  v.insert(v.end(), s->per_level.begin(), s->per_level.end());
  PetscCall(physics.SumOverRanks(v.data(), (int)v.size()));
  s->particle_updates = v[0];
  s->woken = v[1];
  s->solved = v[2];
  s->pair_entries = v[3];
  std::copy(v.begin() + 4, v.end(), s->per_level.begin());
  PetscFunctionReturn(0);
}

}  // namespace sphark
