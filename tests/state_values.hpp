// Test helpers for comparing states: a Vec's local values as a std::vector, and the largest
// absolute difference between two such vectors.
#pragma once

#include <petscvec.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace sphark_test {

inline std::vector<double> LocalValues(Vec v) {
  PetscInt n;
  VecGetLocalSize(v, &n);
  const PetscScalar *p;
  VecGetArrayRead(v, &p);
  std::vector<double> out(p, p + n);
  VecRestoreArrayRead(v, &p);
  return out;
}

inline double MaxDiff(const std::vector<double> &a, const std::vector<double> &b) {
  double d = 0;
  for (size_t i = 0; i < a.size(); ++i) d = std::max(d, std::fabs(a[i] - b[i]));
  return d;
}

}  // namespace sphark_test
