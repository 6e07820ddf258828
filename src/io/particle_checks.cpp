// Checks of particle sets and memory estimates (see include/sphark/particle_checks.hpp).
#include "sphark/particle_checks.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numeric>
#include <string>
#include <vector>

namespace sphark {

PetscErrorCode CheckParticleSet(const ParticleSet &p, PetscInt64 min_count, const char *what) {
  PetscFunctionBeginUser;
  const PetscInt64 n = p.size();
  const int dim = p.box.dim;
  PetscCheck(n >= min_count, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "%s has only %lld particles, fewer than the %lld the kernel needs as neighbours: use more "
             "particles (or, for density, a smaller -density_knn)",
             what, (long long)n, (long long)min_count);
  // Coincident particles: equal positions are neighbours in lexicographic order.
  std::vector<PetscInt64> order(n);
  std::iota(order.begin(), order.end(), 0);
  auto less = [&](PetscInt64 a, PetscInt64 b) {
    for (int k = 0; k < dim; ++k)
      if (p.x[3 * a + k] != p.x[3 * b + k]) return p.x[3 * a + k] < p.x[3 * b + k];
    return a < b;
  };
  std::sort(order.begin(), order.end(), less);
  for (PetscInt64 i = 1; i < n; ++i) {
    const PetscInt64 a = order[i - 1], b = order[i];
    bool same = true;
    for (int k = 0; k < dim; ++k) same = same && p.x[3 * a + k] == p.x[3 * b + k];
    PetscCheck(!same, PETSC_COMM_WORLD, PETSC_ERR_ARG_WRONG,
               "%s: particles %lld and %lld (IDs %lld, %lld) are at the same position (%g, %g, %g): "
               "SPH cannot separate coincident particles; remove or move one of them",
               what, (long long)std::min(a, b), (long long)std::max(a, b),
               (long long)p.id[std::min(a, b)], (long long)p.id[std::max(a, b)], p.x[3 * a],
               p.x[3 * a + 1], p.x[3 * a + 2]);
  }
  // A set on a plane or a line in 2-D/3-D: the covariance of the positions is singular.
  if (dim > 1 && n > dim) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (PetscInt64 a = 0; a < n; ++a)
      for (int k = 0; k < dim; ++k) mean[k] += p.x[3 * a + k] / n;
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (PetscInt64 a = 0; a < n; ++a) {
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      for (int k = 0; k < dim; ++k) d[k] = p.x[3 * a + k] - mean[k];
      cov += d * d.transpose() / n;
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov.topLeftCorner(3, 3));
    const Eigen::Vector3d ev = eig.eigenvalues();  // ascending; 3 - dim of them are 0
    const double smallest = ev[3 - dim], largest = ev[2];
    PetscCheck(largest > 0 && smallest > 1e-20 * largest, PETSC_COMM_WORLD, PETSC_ERR_ARG_WRONG,
               "%s: all %lld particles lie on a %s in %d-D, so the kernel sums are degenerate; "
               "give a %d-D set or run in fewer dimensions (Header/Dimension)",
               what, (long long)n, dim == 3 ? "plane" : "line", dim, dim);
  }
  PetscFunctionReturn(0);
}

PetscErrorCode CheckMemory(double bytes, PetscInt64 n, const char *what) {
  PetscFunctionBeginUser;
  std::ifstream in("/proc/meminfo");
  std::string key;
  double kb = -1, value;
  std::string unit;
  while (in >> key >> value >> unit)
    if (key == "MemAvailable:") kb = value;
  if (kb > 0)
    PetscCheck(bytes <= kb * 1024, PETSC_COMM_WORLD, PETSC_ERR_MEM,
               "%s: %lld particles need about %.3g GB, but only %.3g GB of memory are available: "
               "use fewer particles",
               what, (long long)n, bytes / 1e9, kb * 1024 / 1e9);
  PetscFunctionReturn(0);
}

}  // namespace sphark
