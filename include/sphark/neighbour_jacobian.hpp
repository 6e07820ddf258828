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
//
// On several MPI ranks (a DistributedHydro) the matrix is MPIAIJ with the owned particles' rows
// and columns in the state Vec's global numbering: each owned row's one-hop set (its gather and
// scatter lists, complete for an owned particle over the local set) in that numbering, the
// two-hop pattern as the structure of the product A A of that one-hop matrix (MatMatMult: the
// rows of neighbours owned elsewhere come from their owners), the colouring PETSc's parallel
// greedy distance-2 one (MATCOLORINGGREEDY; one rank keeps the smallest-last MATCOLORINGSL).
#pragma once

#include <petscts.h>

#include <vector>

#include "sphark/distributed_hydro.hpp"
#include "sphark/hydro.hpp"

namespace sphark {

class NeighbourJacobian {
 public:
  ~NeighbourJacobian();
  // Sets ts's RHS Jacobian to this matrix, evaluated by colouring at each Jacobian request; F is
  // the TS's RHS function and `hydro` the right-hand side whose neighbour lists give the pattern.
  // dist: the distributed right-hand side on more than one rank (hydro its local Hydro), with
  // local_rows the rows of the state Vec this rank owns; null on one rank. Attach again after
  // the owners change (a migration): the old matrix is dropped.
  PetscErrorCode Attach(TS ts, Hydro *hydro, DistributedHydro *dist = nullptr, PetscInt local_rows = -1);
  bool attached() const { return matrix_ != nullptr; }

  PetscInt colours() const { return colours_; }       // of the last colouring
  PetscInt rebuilds() const { return rebuilds_; }     // pattern rebuilds so far
  PetscInt evaluations() const { return evaluations_; }  // Jacobian evaluations so far

 private:
  static PetscErrorCode Evaluate(TS ts, PetscReal t, Vec Y, Mat A, Mat B, void *ctx);
  static PetscErrorCode Function(void *ts, Vec x, Vec f, void *ctx);
  // The two-hop pattern of this rank's particle rows, columns in the Vec's particle numbering.
  PetscErrorCode Pattern(const double *y, std::vector<PetscInt> *offset,
                         std::vector<PetscInt> *column);
  PetscErrorCode DistributedPattern(const double *y, std::vector<PetscInt> *offset,
                                    std::vector<PetscInt> *column);
  PetscErrorCode Rebuild(Mat B, const std::vector<PetscInt> &offset,
                         const std::vector<PetscInt> &column);

  Hydro *hydro_ = nullptr;
  DistributedHydro *dist_ = nullptr;
  PetscInt first_ = 0;  // this rank's first particle in the Vec's numbering
  TS ts_ = nullptr;
  Mat matrix_ = nullptr;
  MatFDColoring coloring_ = nullptr;
  PetscReal time_ = 0;                           // t of the Jacobian being evaluated
  std::vector<PetscInt> offset_, column_;        // the current particle pattern (CSR)
  PetscInt colours_ = 0, rebuilds_ = 0, evaluations_ = 0;
};

}  // namespace sphark
