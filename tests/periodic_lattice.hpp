// A test state: a periodic unit lattice of side^dim equal-mass particles at rest, e = 1.5, every
// other field of the layout 0 (the tests set the switches' coefficients they need).
#pragma once

#include <petscsys.h>

#include <vector>

#include "sphark/neighbours.hpp"
#include "sphark/state_layout.hpp"

namespace sphark::testutil {

struct Lattice {
  Box box;
  StateLayout layout;
  std::vector<double> mass, y;
};

inline Lattice PeriodicLattice(const StateLayout &layout, PetscInt side) {
  Lattice p;
  const int dim = layout.dim;
  p.box.dim = dim;
  for (int k = 0; k < dim; ++k) p.box.periodic[k] = true;
  p.layout = layout;
  PetscInt n = 1;
  for (int k = 0; k < dim; ++k) n *= side;
  p.mass.assign(n, 1.0 / n);
  p.y.assign(n * layout.bs, 0);
  for (PetscInt a = 0; a < n; ++a) {
    PetscInt rest = a;
    for (int k = 0; k < dim; ++k, rest /= side) p.y[a * layout.bs + k] = (rest % side + 0.5) / side;
    p.y[a * layout.bs + layout.e] = 1.5;
  }
  return p;
}

}  // namespace sphark::testutil
