// src/neighbours/verlet_list.cpp — building the symmetric Verlet (1967) lists of
// include/sphark/verlet_list.hpp from a k-d tree (KdTree::SymmetricWithin), and the
// displacements of the skin criterion.
#include "sphark/verlet_list.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>

namespace sphark {

namespace {
// Below this many particles the loops run on one thread.
constexpr PetscInt kMinParallel = 4096;
}  // namespace

PetscErrorCode VerletList::BuildTree(const double *x, const double *raw, PetscInt n, const Box &box) {
  PetscFunctionBeginUser;
  built_ = false;
  box_ = box;
  n_ = n;
  PetscCall(tree_.Build(x, n, 3, box));
  x0_.assign(x, x + 3 * (size_t)n);
  raw0_.assign(raw, raw + 3 * (size_t)n);
  double scale = 0;
  for (size_t i = 0; i < 3 * (size_t)n; ++i) scale = std::max(scale, std::fabs(x0_[i]));
  for (int k = 0; k < box.dim; ++k)
    if (box.periodic[k]) scale = std::max(scale, std::fabs(box.lo[k]) + box.len[k]);
  margin_ = 1e-14 * scale;
  PetscFunctionReturn(0);
}

PetscErrorCode VerletList::BuildLists(const double *radius) {
  PetscFunctionBeginUser;
  radius_.assign(radius, radius + n_);
  PetscCall(tree_.SymmetricWithin(radius, &offset_, &index_));
  built_ = true;
  ++builds_;
  PetscFunctionReturn(0);
}

double VerletList::Displacements(const double *raw, double *disp) const {
  const int d = box_.dim;
  double d2max = 0;
#pragma omp parallel for schedule(static) reduction(max : d2max) if (n_ >= kMinParallel)
  for (PetscInt a = 0; a < n_; ++a) {
    double s = 0;
    for (int k = 0; k < d; ++k) {
      const double dk = raw[3 * (size_t)a + k] - raw0_[3 * (size_t)a + k];
      s += dk * dk;
    }
    disp[a] = std::sqrt(s);
    d2max = std::max(d2max, s);
  }
  return std::sqrt(d2max);
}

}  // namespace sphark
