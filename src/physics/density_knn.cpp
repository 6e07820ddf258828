// SPH density with the smoothing length from the k nearest neighbours (the seed's exercise;
// see include/sphark/density_knn.hpp). One k-NN query per particle, threaded with OpenMP;
// the k-NN lists come from one KNearestAll call, then the sums run in parallel.
#include "sphark/density_knn.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "sphark/neighbours.hpp"

namespace sphark {

PetscErrorCode KnnDensity(const ParticleSet &parts, PetscInt k, const std::vector<Kernel> &kernels,
                          KnnDensityResult *result) {
  PetscFunctionBeginUser;
  PetscCall(KnnDensityOf(parts, nullptr, parts.size(), k, kernels, result));
  PetscFunctionReturn(0);
}

PetscErrorCode KnnDensityOf(const ParticleSet &parts, const PetscInt *which, PetscInt count, PetscInt k,
                            const std::vector<Kernel> &kernels, KnnDensityResult *result) {
  PetscFunctionBeginUser;
  const PetscInt n = parts.size();
  PetscCheck(k >= 2, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "k = %" PetscInt_FMT " nearest neighbours is too few: h would be zero (use k >= 2)",
             k);
  PetscCheck(k <= n, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "k = %" PetscInt_FMT " nearest neighbours but only %" PetscInt_FMT
             " particles: lower -density_knn or give more particles",
             k, n);
  PetscCheck(!kernels.empty(), PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG, "No kernel given");
  for (const Kernel &kern : kernels)
    PetscCheck(kern.dim() == parts.box.dim, PETSC_COMM_SELF, PETSC_ERR_ARG_INCOMP,
               "Kernel %s is for %d-D but the particles are %d-D", kern.name(), kern.dim(),
               parts.box.dim);

  KdTree tree;
  PetscCall(tree.Build(parts.x.data(), n, 3, parts.box));
  const Box &box = tree.box();
  const size_t nk = kernels.size();
  const PetscInt rows = which ? count : n;
  result->h.assign(rows, 0.0);
  result->rho.assign(nk, std::vector<double>(rows, 0.0));

  // Half the smallest periodic side: beyond it minimum image is ambiguous.
  double half_box = INFINITY;
  for (int d = 0; d < box.dim; ++d)
    if (box.periodic[d]) half_box = std::min(half_box, 0.5 * box.len[d]);

  // All k-nearest lists at once (the tree queries them in its own, cache-friendly order).
  // (new[] without value-initialisation: the search writes every entry, in parallel, so the
  // first-touch page faults are spread over the threads instead of a serial zero fill.)
  std::unique_ptr<PetscInt[]> index(new PetscInt[(size_t)rows * k]);
  std::unique_ptr<double[]> r2(new double[(size_t)rows * k]);
  // (A subset is checked below, its message naming the particle's ID.)
  if (which) PetscCall(tree.KNearestOf(which, count, k, index.get(), r2.get(), false));
  else PetscCall(tree.KNearestAll(k, index.get(), r2.get()));
  PetscInt too_wide = -1;
  const PetscErrorCode query_error = 0;
#pragma omp parallel for schedule(static)
  for (PetscInt a = 0; a < rows; ++a) {
    const PetscInt *ia = &index[(size_t)a * k];
    const double *ra = &r2[(size_t)a * k];
    const double h = std::sqrt(ra[k - 1]);
    result->h[a] = h;
    if (h > half_box) {
#pragma omp atomic write
      too_wide = a;
    }
    // rho_a = sum_b m_b W(r_ab, h_a), nearest first.
    for (size_t s = 0; s < nk; ++s) {
      double rho = 0;
      for (PetscInt j = 0; j < k; ++j)
        rho += IactDensity(kernels[s], std::sqrt(ra[j]), h, parts.mass[ia[j]]);
      result->rho[s][a] = rho;
    }
  }
  PetscCheck(!query_error, PETSC_COMM_SELF, PETSC_ERR_LIB, "The neighbour search failed");
  PetscCheck(too_wide < 0 || !which, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "The particle with ID %" PetscInt64_FMT " has h = %g, more than half the periodic box "
             "(%g): lower -density_knn or use more particles",
             (PetscInt64)parts.id[which[std::max<PetscInt>(too_wide, 0)]], too_wide >= 0 ? result->h[too_wide] : 0.0, half_box);
  PetscCheck(too_wide < 0, PETSC_COMM_SELF, PETSC_ERR_ARG_OUTOFRANGE,
             "Particle %" PetscInt_FMT " has h = %g, more than half the periodic box (%g): "
             "lower -density_knn or use more particles",
             too_wide, result->h[too_wide], half_box);
  PetscFunctionReturn(0);
}

}  // namespace sphark
