// The rates of change of total momentum and total energy, sum_a m_a dv_a/dt and
// sum_a m_a (v_a . dv_a/dt + de_a/dt), from a state y and its F, with their scales (the sums of
// the absolute values of the terms): the tests of exact conservation compare the first with a
// small multiple of the second.
#pragma once

#include <cmath>
#include <cstddef>
#include <vector>

#include "sphark/state_layout.hpp"

namespace sphark::testutil {

struct ConservationSums {
  double momentum[3] = {0, 0, 0}, momentum_scale = 0;
  double energy = 0, energy_scale = 0;
};

inline ConservationSums SumRates(const StateLayout &L, const std::vector<double> &mass, const double *y,
                                 const double *f) {
  ConservationSums c;
  for (size_t a = 0; a < mass.size(); ++a) {
    const double m = mass[a];
    for (int k = 0; k < L.dim; ++k) {
      const double acc = f[a * L.bs + L.v + k];
      c.momentum[k] += m * acc;
      c.momentum_scale += std::fabs(m * acc);
      c.energy += m * y[a * L.bs + L.v + k] * acc;
      c.energy_scale += std::fabs(m * y[a * L.bs + L.v + k] * acc);
    }
    if (L.HasEnergy()) {
      c.energy += m * f[a * L.bs + L.e];
      c.energy_scale += std::fabs(m * f[a * L.bs + L.e]);
    }
  }
  return c;
}

}  // namespace sphark::testutil
