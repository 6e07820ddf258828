// sphark/neighbour_jacobian.hpp — an assembled, coloured finite-difference Jacobian dF/dY of the
// SPH right-hand side for PETSc's implicit TS types (-sph_implicit_jacobian coloring).
//
// F of particle a depends on the state of its neighbours b (r_ab < max(h_a, h_b)) and, through
// their densities and smoothing lengths, on the neighbours of those: the sparsity of dF/dY is the
// two-hop neighbourhood of a, all bs values of each particle. The pattern is taken from the
// neighbour lists of an evaluation at the Jacobian's state, coloured (MatColoring, greedy
// distance-2) and differenced (MatFDColoring: Curtis, Powell & Reid 1974, IMA J. Appl. Math. 13,
// 117; one F evaluation per colour). The pattern, colouring and matrix are rebuilt whenever the
// neighbour lists change.
#pragma once

#include <petscts.h>

#include <vector>

#include "sphark/hydro.hpp"

namespace sphark {

class NeighbourJacobian {
 public:
  ~NeighbourJacobian();
  // Sets ts's RHS Jacobian to this matrix, evaluated by colouring at each Jacobian request; F is
  // the TS's RHS function and `hydro` the right-hand side whose neighbour lists give the pattern.
  PetscErrorCode Attach(TS ts, Hydro *hydro);

  PetscInt colours() const { return colours_; }       // of the last colouring
  PetscInt rebuilds() const { return rebuilds_; }     // pattern rebuilds so far
  PetscInt evaluations() const { return evaluations_; }  // Jacobian evaluations so far

 private:
  static PetscErrorCode Evaluate(TS ts, PetscReal t, Vec Y, Mat A, Mat B, void *ctx);
  static PetscErrorCode Function(void *ts, Vec x, Vec f, void *ctx);
  PetscErrorCode Pattern(const double *y, std::vector<PetscInt> *offset,
                         std::vector<PetscInt> *column);
  PetscErrorCode Rebuild(Mat B, const std::vector<PetscInt> &offset,
                         const std::vector<PetscInt> &column);

  Hydro *hydro_ = nullptr;
  TS ts_ = nullptr;
  Mat matrix_ = nullptr;
  MatFDColoring coloring_ = nullptr;
  PetscReal time_ = 0;                           // t of the Jacobian being evaluated
  std::vector<PetscInt> offset_, column_;        // the current particle pattern (CSR)
  PetscInt colours_ = 0, rebuilds_ = 0, evaluations_ = 0;
};

}  // namespace sphark
