// sphark/state_layout.hpp — where each field of a particle lives in the state vector Y.
//
// Y is interleaved per particle (block size bs): position r (dim values), velocity v (dim),
// then the density rho only when it is integrated (continuity equation), the specific
// internal energy e only for a non-isothermal gas, the viscosity coefficient alpha only with
// the time-dependent (Cullen & Dehnen) switch, and the conductivity coefficient alpha_u only with
// the conduction switch (SPHENIX's). Nothing else hard-codes these offsets.
#pragma once

namespace sphark {

struct StateLayout {
  int dim = 3;   // spatial dimension
  int r = 0;     // offset of the position
  int v = 3;     // offset of the velocity
  int rho = -1;  // offset of the density, -1 if not in Y (summation density)
  int e = -1;    // offset of the specific internal energy, -1 if not in Y (isothermal)
  int alpha = -1;  // offset of the viscosity coefficient, -1 if not in Y (no evolving switch)
  int alpha_u = -1;  // offset of the conductivity coefficient, -1 if not in Y (no conduction switch)
  int bs = 6;    // values per particle

  static StateLayout Make(int dim, bool has_density, bool has_energy, bool has_alpha = false,
                          bool has_alpha_u = false) {
    StateLayout s;
    s.dim = dim;
    s.r = 0;
    s.v = dim;
    int next = 2 * dim;
    s.rho = has_density ? next++ : -1;
    s.e = has_energy ? next++ : -1;
    s.alpha = has_alpha ? next++ : -1;
    s.alpha_u = has_alpha_u ? next++ : -1;
    s.bs = next;
    return s;
  }
  bool HasDensity() const { return rho >= 0; }
  bool HasEnergy() const { return e >= 0; }
  bool HasAlpha() const { return alpha >= 0; }
  bool HasAlphaU() const { return alpha_u >= 0; }
};

}  // namespace sphark
