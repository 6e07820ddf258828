// Noisy initial conditions for every scene (-scene_jitter): each particle moves by a uniform
// random offset of up to +-F/2 of its nearest-neighbour distance per axis, so a lattice keeps
// its density on average but loses its symmetry (the stress tests' "noisy ICs").
#include <cmath>
#include <random>
#include <vector>

#include "sphark/neighbours.hpp"
#include "sphark/scene.hpp"

namespace sphark {

PetscErrorCode JitterParticles(double fraction, std::uint64_t seed, ParticleSet *p) {
  PetscFunctionBeginUser;
  PetscCheck(fraction >= 0 && fraction < 0.5, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-scene_jitter %g must be in [0, 0.5): a fraction of each particle's nearest-"
             "neighbour distance (0.5 or more could make particles cross or coincide)",
             fraction);
  const PetscInt n = p->size();
  if (fraction == 0 || n < 2) PetscFunctionReturn(0);
  KdTree tree;
  PetscCall(tree.Build(p->x.data(), n, 3, p->box));
  std::vector<PetscInt> index(2 * (size_t)n);
  std::vector<double> r2(2 * (size_t)n);
  PetscCall(tree.KNearestAll(2, index.data(), r2.data()));
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  const Box &box = p->box;
  for (PetscInt a = 0; a < n; ++a) {
    const double d = std::sqrt(r2[2 * (size_t)a + 1]);
    for (int k = 0; k < box.dim; ++k) {
      double x = p->x[3 * (size_t)a + k] + fraction * d * u(rng);
      if (box.periodic[k]) x = box.wrap(k, x);
      else x = std::min(std::max(x, box.lo[k]), box.lo[k] + box.len[k]);
      p->x[3 * (size_t)a + k] = x;
    }
  }
  PetscFunctionReturn(0);
}

}  // namespace sphark
