// The coloured finite-difference Jacobian of include/sphark/neighbour_jacobian.hpp.
#include "sphark/neighbour_jacobian.hpp"

#include <algorithm>

namespace sphark {

NeighbourJacobian::~NeighbourJacobian() {
  (void)MatFDColoringDestroy(&coloring_);
  (void)MatDestroy(&matrix_);
}

PetscErrorCode NeighbourJacobian::Attach(TS ts, Hydro *hydro, DistributedHydro *dist, PetscInt local_rows) {
  PetscFunctionBeginUser;
  ts_ = ts;
  hydro_ = hydro;
  dist_ = dist;
  PetscCall(MatFDColoringDestroy(&coloring_));
  PetscCall(MatDestroy(&matrix_));
  offset_.clear();
  column_.clear();
  const PetscInt bs = hydro->layout().bs, n = dist ? local_rows : hydro->size() * bs;
  first_ = 0;
  if (dist) {
    PetscInt np = n / bs;
    PetscCallMPI(MPI_Exscan(&np, &first_, 1, MPIU_INT, MPI_SUM, PetscObjectComm((PetscObject)ts)));
    PetscMPIInt rank;
    PetscCallMPI(MPI_Comm_rank(PetscObjectComm((PetscObject)ts), &rank));
    if (rank == 0) first_ = 0;  // (MPI_Exscan leaves rank 0's result undefined)
  }
  PetscCall(MatCreate(PetscObjectComm((PetscObject)ts), &matrix_));
  PetscCall(MatSetSizes(matrix_, n, n, PETSC_DETERMINE, PETSC_DETERMINE));
  PetscCall(MatSetType(matrix_, MATAIJ));
  PetscCall(MatSetBlockSize(matrix_, bs));
  PetscCall(MatSetUp(matrix_));
  PetscCall(TSSetRHSJacobian(ts, matrix_, matrix_, Evaluate, this));
  PetscFunctionReturn(0);
}

// Particle pattern: for each a, every c within one neighbour of a neighbour b of a (a included).
PetscErrorCode NeighbourJacobian::Pattern(const double *y, std::vector<PetscInt> *offset,
                                          std::vector<PetscInt> *column) {
  PetscFunctionBeginUser;
  PetscCall(hydro_->Auxiliaries(y, nullptr));  // the neighbour lists at y
  const NeighbourList &g = hydro_->gather(), &s = hydro_->scatter();
  const PetscInt np = hydro_->size();
  std::vector<std::vector<PetscInt>> one(np);
  for (PetscInt a = 0; a < np; ++a) {
    std::vector<PetscInt> &l = one[a];
    l.assign(g.index.begin() + g.offset[a], g.index.begin() + g.offset[a + 1]);
    l.insert(l.end(), s.index.begin() + s.offset[a], s.index.begin() + s.offset[a + 1]);
    l.push_back(a);
    std::sort(l.begin(), l.end());
    l.erase(std::unique(l.begin(), l.end()), l.end());
  }
  offset->assign(1, 0);
  column->clear();
  std::vector<PetscInt> row;
  for (PetscInt a = 0; a < np; ++a) {
    row.clear();
    for (PetscInt b : one[a]) row.insert(row.end(), one[b].begin(), one[b].end());
    std::sort(row.begin(), row.end());
    row.erase(std::unique(row.begin(), row.end()), row.end());
    column->insert(column->end(), row.begin(), row.end());
    offset->push_back((PetscInt)column->size());
  }
  PetscFunctionReturn(0);
}

// The same on several ranks: the owned particles' one-hop sets in the Vec's numbering (each
// local particle's place there from its owner through the ghost pattern), as the rows of a
// particle matrix A; the two-hop rows are those of A A.
PetscErrorCode NeighbourJacobian::DistributedPattern(const double *y, std::vector<PetscInt> *offset,
                                                     std::vector<PetscInt> *column) {
  PetscFunctionBeginUser;
  MPI_Comm comm = PetscObjectComm((PetscObject)ts_);
  PetscCall(dist_->Auxiliaries(y, nullptr));  // the local set's neighbour lists at y (collective)
  const std::vector<PetscInt> &owned = dist_->owned_local();
  const PetscInt n_own = (PetscInt)owned.size(), n_loc = dist_->local_size();
  std::vector<double> place_own(n_own), place(n_loc);  // (exact integers in doubles)
  for (PetscInt i = 0; i < n_own; ++i) place_own[i] = (double)(first_ + i);
  PetscCall(dist_->BroadcastValues(place_own.data(), place.data()));
  const NeighbourList *g = nullptr, *s = nullptr;
  if (n_loc > 0) {
    g = &hydro_->gather();
    s = &hydro_->scatter();
  }
  Mat A, A2;
  PetscCall(MatCreate(comm, &A));
  PetscCall(MatSetSizes(A, n_own, n_own, PETSC_DETERMINE, PETSC_DETERMINE));
  PetscCall(MatSetType(A, MATAIJ));
  std::vector<std::vector<PetscInt>> one(n_own);
  std::vector<PetscInt> dnz(n_own), onz(n_own);
  for (PetscInt i = 0; i < n_own; ++i) {
    const PetscInt a = owned[i];
    std::vector<PetscInt> &l = one[i];
    for (PetscInt q = g->offset[a]; q < g->offset[a + 1]; ++q) l.push_back((PetscInt)place[g->index[q]]);
    for (PetscInt q = s->offset[a]; q < s->offset[a + 1]; ++q) l.push_back((PetscInt)place[s->index[q]]);
    l.push_back(first_ + i);
    std::sort(l.begin(), l.end());
    l.erase(std::unique(l.begin(), l.end()), l.end());
    for (PetscInt c : l) (c >= first_ && c < first_ + n_own ? dnz[i] : onz[i])++;
  }
  PetscCall(MatSeqAIJSetPreallocation(A, 0, dnz.data()));
  PetscCall(MatMPIAIJSetPreallocation(A, 0, dnz.data(), 0, onz.data()));
  for (PetscInt i = 0; i < n_own; ++i) {
    const PetscInt r = first_ + i;
    std::vector<PetscScalar> ones(one[i].size(), 1.0);
    PetscCall(MatSetValues(A, 1, &r, (PetscInt)one[i].size(), one[i].data(), ones.data(), INSERT_VALUES));
  }
  PetscCall(MatAssemblyBegin(A, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(A, MAT_FINAL_ASSEMBLY));
  PetscCall(MatMatMult(A, A, MAT_INITIAL_MATRIX, PETSC_DEFAULT, &A2));
  offset->assign(1, 0);
  column->clear();
  for (PetscInt i = 0; i < n_own; ++i) {
    PetscInt nc;
    const PetscInt *cols;
    PetscCall(MatGetRow(A2, first_ + i, &nc, &cols, nullptr));
    column->insert(column->end(), cols, cols + nc);  // (sorted)
    PetscCall(MatRestoreRow(A2, first_ + i, &nc, &cols, nullptr));
    offset->push_back((PetscInt)column->size());
  }
  PetscCall(MatDestroy(&A2));
  PetscCall(MatDestroy(&A));
  PetscFunctionReturn(0);
}

// A new matrix structure (bs x bs blocks at the particle pattern) and its colouring.
PetscErrorCode NeighbourJacobian::Rebuild(Mat B, const std::vector<PetscInt> &offset,
                                          const std::vector<PetscInt> &column) {
  PetscFunctionBeginUser;
  const PetscInt bs = hydro_->layout().bs, np = (PetscInt)offset.size() - 1;
  // Blocks per particle row in the diagonal (this rank's columns) and off-diagonal parts.
  std::vector<PetscInt> dnz(np, 0), onz(np, 0);
  for (PetscInt a = 0; a < np; ++a)
    for (PetscInt q = offset[a]; q < offset[a + 1]; ++q)
      (column[q] >= first_ && column[q] < first_ + np ? dnz[a] : onz[a])++;
  PetscCall(MatSetOption(B, MAT_NEW_NONZERO_LOCATION_ERR, PETSC_FALSE));  // (set at the last build)
  PetscCall(MatXAIJSetPreallocation(B, bs, dnz.data(), onz.data(), nullptr, nullptr));
  std::vector<PetscInt> cols;
  std::vector<PetscScalar> zeros;
  for (PetscInt a = 0; a < np; ++a) {
    cols.clear();
    for (PetscInt q = offset[a]; q < offset[a + 1]; ++q)
      for (PetscInt j = 0; j < bs; ++j) cols.push_back(column[q] * bs + j);
    zeros.assign(cols.size(), 0.0);
    for (PetscInt i = 0; i < bs; ++i) {
      const PetscInt r = (first_ + a) * bs + i;
      PetscCall(MatSetValues(B, 1, &r, (PetscInt)cols.size(), cols.data(), zeros.data(),
                             INSERT_VALUES));
    }
  }
  PetscCall(MatAssemblyBegin(B, MAT_FINAL_ASSEMBLY));
  PetscCall(MatAssemblyEnd(B, MAT_FINAL_ASSEMBLY));
  PetscCall(MatSetOption(B, MAT_NEW_NONZERO_LOCATION_ERR, PETSC_TRUE));
  MatColoring mc;
  ISColoring iscoloring;
  PetscCall(MatColoringCreate(B, &mc));
  PetscCall(MatColoringSetType(mc, dist_ ? MATCOLORINGGREEDY : MATCOLORINGSL));
  PetscCall(MatColoringSetDistance(mc, 2));
  PetscCall(MatColoringApply(mc, &iscoloring));
  PetscCall(MatColoringDestroy(&mc));
  PetscCall(ISColoringGetIS(iscoloring, PETSC_USE_POINTER, &colours_, nullptr));
  PetscCall(ISColoringRestoreIS(iscoloring, PETSC_USE_POINTER, nullptr));
  PetscCall(MatFDColoringDestroy(&coloring_));
  PetscCall(MatFDColoringCreate(B, iscoloring, &coloring_));
  PetscCall(MatFDColoringSetFunction(
      coloring_, reinterpret_cast<PetscErrorCode (*)(void)>(reinterpret_cast<void (*)(void)>(Function)),
      this));
  PetscCall(MatFDColoringSetFromOptions(coloring_));
  PetscCall(MatFDColoringSetUp(B, iscoloring, coloring_));
  PetscCall(ISColoringDestroy(&iscoloring));
  ++rebuilds_;
  PetscFunctionReturn(0);
}

PetscErrorCode NeighbourJacobian::Function(void *, Vec x, Vec f, void *ctx) {
  PetscFunctionBeginUser;
  auto *self = static_cast<NeighbourJacobian *>(ctx);
  PetscCall(TSComputeRHSFunction(self->ts_, self->time_, x, f));
  PetscFunctionReturn(0);
}

PetscErrorCode NeighbourJacobian::Evaluate(TS, PetscReal t, Vec Y, Mat, Mat B, void *ctx) {
  PetscFunctionBeginUser;
  auto *self = static_cast<NeighbourJacobian *>(ctx);
  std::vector<PetscInt> offset, column;
  const PetscScalar *y;
  PetscCall(VecGetArrayRead(Y, &y));
  PetscErrorCode ierr = self->dist_ ? self->DistributedPattern(y, &offset, &column) : self->Pattern(y, &offset, &column);
  PetscCall(VecRestoreArrayRead(Y, &y));
  PetscCall(ierr);
  int changed = !self->coloring_ || offset != self->offset_ || column != self->column_;
  if (self->dist_)  // a new structure on any rank is a new one on all (the colouring is collective)
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &changed, 1, MPI_INT, MPI_MAX, PetscObjectComm((PetscObject)B)));
  if (changed) {
    PetscCall(self->Rebuild(B, offset, column));
    self->offset_.swap(offset);
    self->column_.swap(column);
  }
  self->time_ = t;
  PetscCall(MatFDColoringApply(B, self->coloring_, Y, self));
  ++self->evaluations_;
  PetscFunctionReturn(0);
}

}  // namespace sphark
