// sphark/integrator_choice.hpp — `-ts_type auto`: single rate or multirate (the KDK leapfrog on
// time bins, -ts_type kdkbins), chosen from the spread of the particles' stable steps at the
// start of the run. The rule and its evidence: docs/multirate.md, "Defaults: -ts_type auto".
//
// A particle's stable step is its CFL step C h_a / v_sig,a (Monaghan 1997, J. Comput. Phys.
// 136, 298, eq. 4.6); the rule reads only ratios, so C drops out. The spread is
// max_a dt_a / min_a dt_a. Individual steps pay where few particles set the global step: the
// most a scheme on each particle's own step can save over one global step is the work ratio
// N / sum_a (dt_min / dt_a) (every particle updated at its own rate instead of the fastest).
#pragma once

#include <petscsys.h>

#include <string>

namespace sphark {

// Spread of the stable steps dt_a = h_a / v_sig,a of n particles. Particles with v_sig <= 0
// (no signal: any step is stable) are left out; with none left the spread is 1.
struct StepSpread {
  double min_dt = 0, max_dt = 0;
  double spread = 1;      // max_dt / min_dt
  double work_ratio = 1;  // N / sum_a (min_dt / dt_a): global-step updates over individual ones
  PetscInt counted = 0;   // particles with v_sig > 0
};
StepSpread StableStepSpread(const double *h, const double *v_sig, PetscInt n);

// What -ts_type auto picks, and why (one line, for the start of the run and -ts_view).
struct IntegratorChoice {
  std::string type;    // a registered TS type: "kdkbins" or the single-rate one
  bool multirate = false;
  std::string reason;
};

// The rule: multirate (kdkbins) when the spread exceeds `threshold` and kdkbins can take the
// run (`cannot` empty; else why not: more than one rank, implicit physics, the IAD scheme);
// otherwise `single_type`.
IntegratorChoice ChooseIntegrator(const StepSpread &s, double threshold, const std::string &cannot,
                                  const std::string &single_type);

}  // namespace sphark
