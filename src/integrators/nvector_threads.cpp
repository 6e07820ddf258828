// Threaded vector operations for the SUNDIALS N_Vector that wraps a PETSc Vec (N_VMake_Petsc).
//
// This PETSc build runs its Vec operations on one thread, and so do SUNDIALS' PETSc vector
// operations; on the 3-D Sod tube they were the largest serial part of a 2-thread run after the
// set-up (the weighted RMS norm, the linear sums and copies of the ERK stages). The operations an
// explicit Runge-Kutta step calls are replaced here, in the N_Vector's ops table (which its clones
// copy), by OpenMP loops over the local array:
//   - elementwise operations (linear sum, scale, const, product, quotient, |x|, 1/x, x + b), and
//     the fused linear combination and scale-add-multi (SUNDIALS' own element arithmetic, one
//     pass instead of one per term): each element computed by one thread, the same bits on any
//     number of threads;
//   - the weighted RMS norm and its local sum of squares: partial sums over fixed blocks of
//     kSumBlock entries, each in index order, then added in block order, so the result does not
//     depend on the thread count either (it differs from SUNDIALS' single running sum at round-off);
//     the sum over ranks stays an MPI_Allreduce on the Vec's communicator.
// Loops below kMinParallel local entries run on one thread (the same arithmetic).
#include "integrators/nvector_threads.hpp"

#include <mpi.h>
#include <nvector/nvector_petsc.h>
#include <omp.h>
#include <petscvec.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace sphark::internal {

namespace {

constexpr PetscInt kMinParallel = 32768;  // local entries
constexpr PetscInt kSumBlock = 4096;      // entries per partial sum of a reduction

Vec V(N_Vector v) { return N_VGetVector_Petsc(v); }

// Local length and arrays: write access to z, read access to the inputs (PETSc lets a Vec be
// both, as the aliasing calls of the integrators need).
struct Local {
  PetscInt n = 0;
  explicit Local(N_Vector z) { VecGetLocalSize(V(z), &n); }
};

PetscScalar *Write(N_Vector z) {
  PetscScalar *p = nullptr;
  VecGetArray(V(z), &p);
  return p;
}
void Done(N_Vector z, PetscScalar *p) { VecRestoreArray(V(z), &p); }
const PetscScalar *Read(N_Vector x) {
  const PetscScalar *p = nullptr;
  VecGetArrayRead(V(x), &p);
  return p;
}
void Done(N_Vector x, const PetscScalar *p) { VecRestoreArrayRead(V(x), &p); }

// z[i] = op(i) for every local i, threaded above kMinParallel (the compiler vectorises the
// operations it can; a forced "simd" only made clang warn about the ones it cannot).
template <class Op>
void ForEach(PetscInt n, Op op) {
#pragma omp parallel for schedule(static) if (n >= kMinParallel)
  for (PetscInt i = 0; i < n; ++i) op(i);
}

// sum_i term(i) over fixed blocks (see the header): the same bits on any number of threads.
template <class Term>
double BlockSum(PetscInt n, Term term) {
  const PetscInt nb = (n + kSumBlock - 1) / kSumBlock;
  thread_local std::vector<double> partial;
  partial.assign((size_t)nb, 0.0);
  double *ps = partial.data();
#pragma omp parallel for schedule(static) if (n >= kMinParallel)
  for (PetscInt b = 0; b < nb; ++b) {
    double s = 0;
    const PetscInt end = std::min(n, (b + 1) * kSumBlock);
    for (PetscInt i = b * kSumBlock; i < end; ++i) s += term(i);
    ps[b] = s;
  }
  double s = 0;
  for (PetscInt b = 0; b < nb; ++b) s += ps[b];
  return s;
}

void LinearSum(realtype a, N_Vector x, realtype b, N_Vector y, N_Vector z) {
  const Local l(z);
  const PetscScalar *xd = Read(x), *yd = Read(y);
  PetscScalar *zd = Write(z);
  // (Read and written through the same pointer where z is x or y: element i reads before it writes.)
  ForEach(l.n, [=](PetscInt i) { zd[i] = a * xd[i] + b * yd[i]; });
  Done(z, zd);
  Done(y, yd);
  Done(x, xd);
}

void Const(realtype c, N_Vector z) {
  const Local l(z);
  PetscScalar *zd = Write(z);
  ForEach(l.n, [=](PetscInt i) { zd[i] = c; });
  Done(z, zd);
}

void Prod(N_Vector x, N_Vector y, N_Vector z) {
  const Local l(z);
  const PetscScalar *xd = Read(x), *yd = Read(y);
  PetscScalar *zd = Write(z);
  ForEach(l.n, [=](PetscInt i) { zd[i] = xd[i] * yd[i]; });
  Done(z, zd);
  Done(y, yd);
  Done(x, xd);
}

void Div(N_Vector x, N_Vector y, N_Vector z) {
  const Local l(z);
  const PetscScalar *xd = Read(x), *yd = Read(y);
  PetscScalar *zd = Write(z);
  ForEach(l.n, [=](PetscInt i) { zd[i] = xd[i] / yd[i]; });
  Done(z, zd);
  Done(y, yd);
  Done(x, xd);
}

void Scale(realtype c, N_Vector x, N_Vector z) {
  const Local l(z);
  const PetscScalar *xd = Read(x);
  PetscScalar *zd = Write(z);
  ForEach(l.n, [=](PetscInt i) { zd[i] = c * xd[i]; });
  Done(z, zd);
  Done(x, xd);
}

void Abs(N_Vector x, N_Vector z) {
  const Local l(z);
  const PetscScalar *xd = Read(x);
  PetscScalar *zd = Write(z);
  ForEach(l.n, [=](PetscInt i) { zd[i] = std::fabs(xd[i]); });
  Done(z, zd);
  Done(x, xd);
}

void Inv(N_Vector x, N_Vector z) {
  const Local l(z);
  const PetscScalar *xd = Read(x);
  PetscScalar *zd = Write(z);
  ForEach(l.n, [=](PetscInt i) { zd[i] = 1.0 / xd[i]; });
  Done(z, zd);
  Done(x, xd);
}

void AddConst(N_Vector x, realtype b, N_Vector z) {
  const Local l(z);
  const PetscScalar *xd = Read(x);
  PetscScalar *zd = Write(z);
  ForEach(l.n, [=](PetscInt i) { zd[i] = xd[i] + b; });
  Done(z, zd);
  Done(x, xd);
}

realtype WSqrSumLocal(N_Vector x, N_Vector w) {
  const Local l(x);
  const PetscScalar *xd = Read(x), *wd = Read(w);
  const double s = BlockSum(l.n, [=](PetscInt i) {
    const double t = xd[i] * wd[i];
    return t * t;
  });
  Done(w, wd);
  Done(x, xd);
  return s;
}

realtype WrmsNorm(N_Vector x, N_Vector w) {
  double s = WSqrSumLocal(x, w);
  MPI_Comm comm;
  PetscObjectGetComm((PetscObject)V(x), &comm);
  MPI_Allreduce(MPI_IN_PLACE, &s, 1, MPI_DOUBLE, MPI_SUM, comm);
  PetscInt ng = 0;
  VecGetSize(V(x), &ng);
  return std::sqrt(s / (double)ng);
}

// z = sum_i c_i X_i, element by element in SUNDIALS' order (c_0 X_0 first, then + c_i X_i; z
// += ... where X_0 is z and c_0 is 1).
int LinearCombination(int nvec, realtype *c, N_Vector *X, N_Vector z) {
  if (nvec < 1) return -1;
  const Local l(z);
  const bool accumulate = X[0] == z && c[0] == 1.0;
  std::vector<const PetscScalar *> xd((size_t)nvec, nullptr);
  for (int k = 0; k < nvec; ++k)
    if (X[k] != z) xd[(size_t)k] = Read(X[k]);
  PetscScalar *zd = Write(z);
  for (int k = 0; k < nvec; ++k)
    if (X[k] == z) xd[(size_t)k] = zd;
  const PetscScalar *const *xs = xd.data();
#pragma omp parallel for schedule(static) if (l.n >= kMinParallel)
  for (PetscInt i = 0; i < l.n; ++i) {
    double s = accumulate ? zd[i] : c[0] * xs[0][i];
    for (int k = 1; k < nvec; ++k) s += c[k] * xs[k][i];
    zd[i] = s;
  }
  Done(z, zd);
  for (int k = 0; k < nvec; ++k)
    if (X[k] != z) Done(X[k], xd[(size_t)k]);
  return 0;
}

// Z_k = a_k x + Y_k, k < nvec.
int ScaleAddMulti(int nvec, realtype *a, N_Vector x, N_Vector *Y, N_Vector *Z) {
  if (nvec < 1) return -1;
  for (int k = 0; k < nvec; ++k) LinearSum(a[k], x, 1.0, Y[k], Z[k]);
  return 0;
}

}  // namespace

PetscErrorCode UseThreadedVectorOps(N_Vector v) {
  PetscFunctionBegin;
  PetscCheck(v && v->ops && N_VGetVectorID(v) == SUNDIALS_NVEC_PETSC, PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG,
             "UseThreadedVectorOps needs an N_Vector made by N_VMake_Petsc");
  N_Vector_Ops o = v->ops;
  o->nvlinearsum = LinearSum;
  o->nvconst = Const;
  o->nvprod = Prod;
  o->nvdiv = Div;
  o->nvscale = Scale;
  o->nvabs = Abs;
  o->nvinv = Inv;
  o->nvaddconst = AddConst;
  o->nvwrmsnorm = WrmsNorm;
  o->nvwsqrsumlocal = WSqrSumLocal;
  o->nvlinearcombination = LinearCombination;
  o->nvscaleaddmulti = ScaleAddMulti;
  PetscFunctionReturn(0);
}

}  // namespace sphark::internal
