// The time-dependent artificial-viscosity switch: pure arithmetic on one particle's estimates,
// no traversal (src/physics/hydro_switch.cpp computes the estimates and calls these).
//
// Cullen & Dehnen (2010, MNRAS 408, 669) detect a shock before it arrives from the rate of
// change of the velocity divergence following the flow, D_a = d(div v)_a / dt, and raise alpha
// there; elsewhere alpha decays. We take the form of SWIFT's SPHENIX (Borrow et al. 2022,
// MNRAS 511, 2367, section 2.4; hydro_prepare_force in src/hydro/SPHENIX/hydro.h), with h the
// kernel's support radius:
//   S_a       = h_a^2 max(-D_a, 0) where (div v)_a < 0, else 0             (shock indicator)
//   alpha_loc = alpha_max S_a / (c_a^2 + S_a)
// SPHENIX sets alpha_a = alpha_loc where alpha_loc > alpha_a and otherwise relaxes alpha_a
// towards alpha_loc over the time h_a / (l c_a), bounded below by alpha_min. Here alpha_a is a
// field of the state Y, so the switch must be an ordinary differential equation whose right-hand
// side is a continuous function of Y (the error controller integrates it like any other field):
//   target    = max(alpha_loc, alpha_min)
//   d alpha_a/dt = (target - alpha_a) v_sig,a / h_a   where target > alpha_a  (rise in the time
//                                                      a signal crosses the kernel: about 1/C
//                                                      CFL steps, never stiff)
//                = (target - alpha_a) l c_a / h_a     otherwise               (SPHENIX's decay)
// Both branches vanish at alpha_a = target, so the rate is continuous in alpha_a.
//
// D_a is computed from Y alone, exactly as the derivative of the SPH divergence following the
// flow of its continuum counterpart: D = d/dt (d_i v_i) = d_i a_i - (d_i v_j)(d_j v_i), with the
// SPH estimates of grad v and div a at the same state (Cullen & Dehnen 2010, section 3 use the
// same identity, with their matrix-corrected gradients; we use the standard SPH gradient,
// (grad v)_a = (1/rho_a) sum_b m_b (v_b - v_a) (x) grad_a W_ab(h_a)). No value of an earlier
// call enters F, so F stays a function of (t, Y).
#pragma once

#include <algorithm>

namespace sphark::iact {

// S = h^2 max(-ddiv_dt, 0) in a converging flow (div_v < 0), else 0.
inline double ShockIndicator(double div_v, double ddiv_dt, double h) {
  return div_v < 0 ? h * h * std::max(-ddiv_dt, 0.0) : 0.0;
}

// alpha_loc = alpha_max S / (c^2 + S) (0 where S = 0, also for a cold gas).
inline double AlphaLocal(double alpha_max, double S, double c) {
  return S > 0 ? alpha_max * S / (c * c + S) : 0.0;
}

// d alpha / dt: rise towards max(alpha_loc, alpha_min) at the rate v_sig / h, decay at l c / h.
inline double AlphaRate(double alpha, double alpha_loc, double alpha_min, double c, double v_sig,
                        double inv_h, double decay_length) {
  const double target = std::max(alpha_loc, alpha_min);
  return target > alpha ? (target - alpha) * v_sig * inv_h
                        : (target - alpha) * decay_length * c * inv_h;
}

}  // namespace sphark::iact
