// sphark/density_knn.hpp — the seed's density exercise: SPH density with h from k-NN.
//
// For every particle a: h_a = the distance to its k-th nearest particle, counting a itself as
// the first (so k - 1 others), and rho_a = sum_b m_b W(|r_a - r_b|, h_a) over all b including
// a (Monaghan 1992, ARA&A 30, 543, eq. 2.5 with the scatter form h = h_a). Because every kernel's
// support radius is h, the sum runs over the k-NN list only; ties at r = h contribute W(h) = 0.
#pragma once

#include <petscsys.h>

#include <vector>

#include "sphark/kernel.hpp"
#include "sphark/particles.hpp"

namespace sphark {

// Contribution of neighbour b to the density of a (pure pair arithmetic).
inline double IactDensity(const Kernel &kernel, double r_ab, double h_a, double m_b) {
  return m_b * kernel.W(r_ab, h_a);
}

struct KnnDensityResult {
  std::vector<double> h;                 // smoothing length per particle
  std::vector<std::vector<double>> rho;  // density per kernel, per particle
};

// Computes h (k-NN) and the density for each kernel. Errors if k < 2, k > N, or (on a
// periodic axis) h exceeds half the box so that minimum image would be ambiguous.
PetscErrorCode KnnDensity(const ParticleSet &parts, PetscInt k, const std::vector<Kernel> &kernels,
                          KnnDensityResult *result);

// The same for the particles which[0..count) of parts only (row j of result is which[j]'s, bit
// for bit what KnnDensity gives it when parts holds every particle within its h), their
// neighbours taken from all of parts: a rank's owned particles among its ghosts.
PetscErrorCode KnnDensityOf(const ParticleSet &parts, const PetscInt *which, PetscInt count, PetscInt k,
                            const std::vector<Kernel> &kernels, KnnDensityResult *result);

}  // namespace sphark
