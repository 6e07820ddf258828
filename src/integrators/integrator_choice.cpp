// integrators/integrator_choice.cpp — the rule of -ts_type auto (include/sphark/integrator_choice.hpp).
#include "sphark/integrator_choice.hpp"

#include <algorithm>
#include <cstdio>
#include <limits>

namespace sphark {

StepSpread StableStepSpread(const double *h, const double *v_sig, PetscInt n) {
  StepSpread s;
  double lo = std::numeric_limits<double>::infinity(), hi = 0, rate_sum = 0;
  for (PetscInt a = 0; a < n; ++a) {
    if (!(v_sig[a] > 0)) continue;
    const double dt = h[a] / v_sig[a];
    lo = std::min(lo, dt), hi = std::max(hi, dt);
    rate_sum += 1 / dt;
    ++s.counted;
  }
  if (s.counted == 0) return s;
  s.min_dt = lo, s.max_dt = hi;
  s.spread = hi / lo;
  s.work_ratio = (double)s.counted / (lo * rate_sum);
  return s;
}

IntegratorChoice ChooseIntegrator(const StepSpread &s, double threshold, const std::string &cannot,
                                  const std::string &single_type) {
  IntegratorChoice c;
  char measured[160];
  std::snprintf(measured, sizeof(measured),
                "the stable steps h/v_sig at the start span a factor %.3g (work ratio %.3g)",
                s.spread, s.work_ratio);
  char cut[64];
  std::snprintf(cut, sizeof(cut), "%g", threshold);
  if (!cannot.empty()) {
    c.type = single_type;
    c.reason = cannot + "; " + measured;
  } else if (s.spread > threshold) {
    c.type = "kdkbins";
    c.multirate = true;
    c.reason = std::string(measured) + " > " + cut;
  } else {
    c.type = single_type;
    c.reason = std::string(measured) + " <= " + cut;
  }
  return c;
}

}  // namespace sphark
