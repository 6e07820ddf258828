// Space-filling-curve decomposition (include/sphark/distributed_hydro.hpp): Morton keys of the
// positions (Warren & Salmon 1993, Supercomputing '93, 12) and contiguous ranges of the key
// order cut at equal shares of a per-particle weight (the cost model of GADGET-2's domain
// decomposition, Springel 2005, MNRAS 364, 1105, §5: work, not particle number, is balanced).
#include <algorithm>
#include <cmath>
#include <numeric>

#include "sphark/distributed_hydro.hpp"

namespace sphark {

std::vector<std::uint64_t> MortonKeys(const double *x, PetscInt n, int dim) {
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  for (int k = 0; k < dim; ++k) {
    lo[k] = INFINITY;
    hi[k] = -INFINITY;
    for (PetscInt a = 0; a < n; ++a) {
      lo[k] = std::min(lo[k], x[3 * (size_t)a + k]);
      hi[k] = std::max(hi[k], x[3 * (size_t)a + k]);
    }
  }
  return MortonKeys(x, n, dim, lo, hi);
}

std::vector<std::uint64_t> MortonKeys(const double *x, PetscInt n, int dim, const double *lo,
                                      const double *hi) {
  // One scale for all axes, over the longest extent: the curve's cells are cubes, so its first
  // cuts go across the longest axis (an elongated box scaled per axis would be cut across its
  // short axes, the largest interfaces). Shorter axes use the low part of their 21 bits.
  double extent = 0;
  for (int k = 0; k < dim; ++k) extent = std::max(extent, hi[k] - lo[k]);
  const double scale = extent > 0 ? 2097151.0 / extent : 0.0;
  std::vector<std::uint64_t> keys(n, 0);
  for (PetscInt a = 0; a < n; ++a) {
    std::uint64_t c[3] = {0, 0, 0}, key = 0;
    for (int k = 0; k < dim; ++k)
      c[k] = (std::uint64_t)std::clamp((x[3 * (size_t)a + k] - lo[k]) * scale, 0.0, 2097151.0);
    for (int bit = 0; bit < 21; ++bit)  // bit b of axis k to bit dim b + k
      for (int k = 0; k < dim; ++k) key |= ((c[k] >> bit) & 1ULL) << (dim * bit + k);
    keys[a] = key;
  }
  return keys;
}

PetscErrorCode DecomposeByKey(MPI_Comm comm, const std::vector<std::uint64_t> &keys,
                              const std::vector<double> &weight, std::vector<PetscInt> *mine) {
  PetscFunctionBeginUser;
  PetscMPIInt rank, size;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  PetscCallMPI(MPI_Comm_size(comm, &size));
  std::vector<int> owner;
  PetscCall(AssignOwners(size, keys, weight, &owner));
  mine->clear();
  for (size_t a = 0; a < owner.size(); ++a)
    if (owner[a] == rank) mine->push_back((PetscInt)a);
  PetscFunctionReturn(0);
}

PetscErrorCode AssignOwners(int size, const std::vector<std::uint64_t> &keys,
                            const std::vector<double> &weight, std::vector<int> *owner) {
  PetscFunctionBeginUser;
  const PetscInt n = (PetscInt)keys.size();
  PetscCheck(weight.empty() || (PetscInt)weight.size() == n, PETSC_COMM_SELF, PETSC_ERR_ARG_SIZ,
             "AssignOwners: %zu weights for %" PetscInt_FMT " keys", weight.size(), n);
  std::vector<PetscInt> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](PetscInt a, PetscInt b) {
    return keys[a] != keys[b] ? keys[a] < keys[b] : a < b;
  });
  // Prefix sums of the weights along the curve; rank r takes the particles whose cumulative
  // weight before them lies in [r W / P, (r + 1) W / P).
  double total = 0;
  for (PetscInt a = 0; a < n; ++a) total += weight.empty() ? 1.0 : weight[a];
  owner->assign(n, 0);
  double before = 0;
  for (PetscInt i = 0; i < n; ++i) {
    const PetscInt a = order[i];
    const double w = weight.empty() ? 1.0 : weight[a];
    const double mid = before + 0.5 * w;  // the particle's centre of weight decides
    (*owner)[a] = total > 0 ? std::min(size - 1, (int)(mid * size / total)) : 0;
    before += w;
  }
  PetscFunctionReturn(0);
}

}  // namespace sphark
