// Rate classes and the time-step limiter (include/sphark/rate_classes.hpp: Saitoh & Makino 2009,
// ApJ 697, L99; Durier & Dalla Vecchia 2012, MNRAS 419, 465).
#include "sphark/rate_classes.hpp"

#include <algorithm>
#include <cmath>

namespace sphark {

int LevelOfStep(double dt, double dt0, int max_level) {
  if (!(dt > 0) || !std::isfinite(dt)) return max_level;
  if (dt >= dt0) return 0;
  // Smallest L with dt0 / 2^L <= dt; log2 then checked exactly against the power of two.
  int level = (int)std::ceil(std::log2(dt0 / dt));
  while (level > 0 && std::ldexp(dt0, -(level - 1)) <= dt) --level;
  while (level < max_level && std::ldexp(dt0, -level) > dt) ++level;
  return std::clamp(level, 0, max_level);
}

PetscInt AssignLevels(const double *dt, PetscInt n, double dt0, int max_level, int *level) {
  PetscInt capped = 0;
  for (PetscInt a = 0; a < n; ++a) {
    level[a] = LevelOfStep(dt[a], dt0, max_level);
    capped += level[a] == max_level && !(std::ldexp(dt0, -max_level) <= dt[a]);
  }
  return capped;
}

PetscInt LimitLevels(PetscInt n, NeighbourRows rows, int max_diff, int *level) {
  std::vector<char> raised(n, 0);
  for (bool changed = true; changed;) {
    changed = false;
    for (PetscInt a = 0; a < n; ++a)
      for (PetscInt c = rows.offset[a]; c < rows.offset[a + 1]; ++c) {
        const PetscInt b = rows.index[c];
        // Both directions of the pair: the slower one is raised.
        if (level[a] < level[b] - max_diff) {
          level[a] = level[b] - max_diff;
          raised[a] = changed = true;
        } else if (level[b] < level[a] - max_diff) {
          level[b] = level[a] - max_diff;
          raised[b] = changed = true;
        }
      }
  }
  PetscInt count = 0;
  for (char r : raised) count += r;
  return count;
}

std::vector<PetscInt> WakeUp(PetscInt n, NeighbourRows rows, int max_diff, int max_level,
                             std::int64_t now, const bool *due, int *level,
                             std::int64_t *step_end) {
  std::vector<char> woken(n, 0);
  auto wake = [&](PetscInt a, int demanded) {
    if (due[a] || level[a] >= demanded) return;
    level[a] = demanded;
    const std::int64_t ticks = LevelTicks(demanded, max_level);
    // The first tick after `now` on the new level's grid.
    const std::int64_t end = (now / ticks + 1) * ticks;
    step_end[a] = std::min(step_end[a], end);
    woken[a] = 1;
  };
  for (PetscInt a = 0; a < n; ++a)
    for (PetscInt c = rows.offset[a]; c < rows.offset[a + 1]; ++c) {
      const PetscInt b = rows.index[c];
      if (due[b]) wake(a, level[b] - max_diff);
      if (due[a]) wake(b, level[a] - max_diff);
    }
  std::vector<PetscInt> list;
  for (PetscInt a = 0; a < n; ++a)
    if (woken[a]) list.push_back(a);
  return list;
}

}  // namespace sphark
