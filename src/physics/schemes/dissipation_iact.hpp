// Pair arithmetic of the dissipation terms that several SPH schemes share: pure functions of two
// particles, no traversal (the schemes' pair functions in src/physics/schemes/<scheme>/ call
// them).
//
// Notation: r_ab = r_a - r_b (minimum image), r = |r_ab|, v_ab = v_a - v_b, w_ab = v_ab . r_ab / r.
//
//  signal velocity  v_sig = c_a + c_b - beta min(w_ab, 0)          (Monaghan 1997, J. Comput.
//                                                                   Phys. 136, 298, eq. 4.6)
//  viscosity        Pi_ab = -(alpha_ab / 2) v_sig min(w_ab, 0) / rho_ab, rho_ab = (rho_a + rho_b)/2
//                                                                  (Monaghan 1997, eqs. 4.5, 4.7)
//  Balsara switch   f_a = |div v| / (|div v| + |curl v| + 1e-4 c_a / h_a)   (Balsara 1995,
//                   J. Comput. Phys. 121, 357; the form SWIFT's SPHENIX uses, hydro.h
//                   hydro_prepare_gradient, with h the kernel's support radius here)
#pragma once

#include <algorithm>
#include <cmath>

namespace sphark::iact {

// Signal velocity of a pair, for the CFL condition and the viscosity: c_a + c_b - beta
// min(w_ab, 0).
inline double SignalVelocity(double beta, double c_a, double c_b, double w_ab) {
  return c_a + c_b - beta * std::min(w_ab, 0.0);
}

// Monaghan (1997) viscosity Pi_ab = -(alpha_ab/2) v_sig min(w_ab, 0) / rho_ab: zero (of either
// sign) for receding pairs, without a branch. v_sig is SignalVelocity(...); inv_rho_ab is
// 1 / rho_ab (the force pass computes both once per pair).
inline double ViscosityPi(double alpha_ab, double v_sig, double w_ab, double inv_rho_ab) {
  return -0.5 * alpha_ab * v_sig * std::min(w_ab, 0.0) * inv_rho_ab;
}

// Balsara (1995) factor from |div v|, |curl v|, the sound speed and 1/h.
inline double BalsaraFactor(double abs_div, double abs_curl, double c, double inv_h) {
  return abs_div / (abs_div + abs_curl + 1e-4 * c * inv_h);
}

}  // namespace sphark::iact
