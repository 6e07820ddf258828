// The coloured finite-difference Jacobian of include/sphark/neighbour_jacobian.hpp.
#include "sphark/neighbour_jacobian.hpp"

#include <algorithm>

namespace sphark {

NeighbourJacobian::~NeighbourJacobian() {
  (void)MatFDColoringDestroy(&coloring_);
  (void)MatDestroy(&matrix_);
}

PetscErrorCode NeighbourJacobian::Attach(TS ts, Hydro *hydro) {
  PetscFunctionBeginUser;
  ts_ = ts;
  hydro_ = hydro;
  const PetscInt bs = hydro->layout().bs, n = hydro->size() * bs;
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

// A new matrix structure (bs x bs blocks at the particle pattern) and its colouring.
PetscErrorCode NeighbourJacobian::Rebuild(Mat B, const std::vector<PetscInt> &offset,
                                          const std::vector<PetscInt> &column) {
  PetscFunctionBeginUser;
  const PetscInt bs = hydro_->layout().bs, np = hydro_->size();
  std::vector<PetscInt> nnz((size_t)np * bs);
  for (PetscInt a = 0; a < np; ++a)
    for (PetscInt j = 0; j < bs; ++j) nnz[(size_t)a * bs + j] = (offset[a + 1] - offset[a]) * bs;
  PetscCall(MatSeqAIJSetPreallocation(B, 0, nnz.data()));
  std::vector<PetscInt> cols;
  std::vector<PetscScalar> zeros;
  for (PetscInt a = 0; a < np; ++a) {
    cols.clear();
    for (PetscInt q = offset[a]; q < offset[a + 1]; ++q)
      for (PetscInt j = 0; j < bs; ++j) cols.push_back(column[q] * bs + j);
    zeros.assign(cols.size(), 0.0);
    for (PetscInt i = 0; i < bs; ++i) {
      const PetscInt r = a * bs + i;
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
  PetscCall(MatColoringSetType(mc, MATCOLORINGSL));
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
  PetscErrorCode ierr = self->Pattern(y, &offset, &column);
  PetscCall(VecRestoreArrayRead(Y, &y));
  PetscCall(ierr);
  if (!self->coloring_ || offset != self->offset_ || column != self->column_) {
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
