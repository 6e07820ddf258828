// Gathering a distributed state (src/parallel/gather.hpp).
#include "parallel/gather.hpp"

#include <algorithm>
#include <numeric>

namespace sphark {

namespace {

// The values of every rank (width per particle) in rank order, then permuted to global order.
template <class T>
PetscErrorCode GatherField(MPI_Comm comm, MPI_Datatype type, const std::vector<int> &counts,
                           const std::vector<PetscInt> &where, int width, std::vector<T> *field) {
  PetscFunctionBeginUser;
  const int size = (int)counts.size();
  std::vector<int> rc(size), displ(size + 1, 0);
  for (int r = 0; r < size; ++r) {
    rc[r] = counts[r] * width;
    displ[r + 1] = displ[r] + rc[r];
  }
  std::vector<T> all(displ[size]);
  PetscCallMPI(MPI_Allgatherv(field->data(), (int)field->size(), type, all.data(), rc.data(), displ.data(), type, comm));
  field->assign(all.size(), T());
  for (size_t j = 0; j < where.size(); ++j)
    for (int w = 0; w < width; ++w) (*field)[(size_t)where[j] * width + w] = all[j * width + w];
  PetscFunctionReturn(0);
}

// Every rank's particle count and where each gathered particle goes: its global index.
PetscErrorCode GatherPlaces(MPI_Comm comm, const std::vector<std::int64_t> &gid, std::vector<int> *counts,
                            std::vector<PetscInt> *where) {
  PetscFunctionBeginUser;
  PetscMPIInt size;
  PetscCallMPI(MPI_Comm_size(comm, &size));
  counts->assign(size, 0);
  const int n = (int)gid.size();
  PetscCallMPI(MPI_Allgather(&n, 1, MPI_INT, counts->data(), 1, MPI_INT, comm));
  std::vector<std::int64_t> g = gid;
  std::vector<int> displ(size + 1, 0);
  for (int r = 0; r < size; ++r) displ[r + 1] = displ[r] + (*counts)[r];
  std::vector<std::int64_t> all(displ[size]);
  PetscCallMPI(MPI_Allgatherv(g.data(), n, MPI_INT64_T, all.data(), counts->data(), displ.data(), MPI_INT64_T, comm));
  where->assign(all.begin(), all.end());
  PetscFunctionReturn(0);
}

}  // namespace

PetscErrorCode GatherGlobalOrder(MPI_Comm comm, const std::vector<std::int64_t> &gid, int width,
                                 std::vector<double> *field) {
  PetscFunctionBeginUser;
  std::vector<int> counts;
  std::vector<PetscInt> where;
  PetscCall(GatherPlaces(comm, gid, &counts, &where));
  PetscCall(GatherField(comm, MPI_DOUBLE, counts, where, width, field));
  PetscFunctionReturn(0);
}

PetscErrorCode GatherStateView(MPI_Comm comm, const std::vector<std::int64_t> &gid, ProblemStateView *v) {
  PetscFunctionBeginUser;
  std::vector<int> counts;
  std::vector<PetscInt> where;
  PetscCall(GatherPlaces(comm, gid, &counts, &where));
  const int n = (int)gid.size();
  PetscCall(GatherField(comm, MPI_DOUBLE, counts, where, 3, &v->parts.x));
  PetscCall(GatherField(comm, MPI_DOUBLE, counts, where, 1, &v->parts.mass));
  PetscCall(GatherField(comm, MPI_INT64_T, counts, where, 1, &v->parts.id));
  PetscCall(GatherField(comm, MPI_DOUBLE, counts, where, 3, &v->velocity));
  // The fields a state may lack: the energy (an ideal gas), the switches' alpha and alpha_u (a
  // rank without particles has none of them to say which are there).
  for (auto *f : {&v->energy, &v->alpha, &v->alpha_u}) {
    int has = f->empty() ? 0 : 1, any = 0;
    PetscCallMPI(MPI_Allreduce(&has, &any, 1, MPI_INT, MPI_MAX, comm));
    if (any) {
      f->resize(n);
      PetscCall(GatherField(comm, MPI_DOUBLE, counts, where, 1, f));
    }
  }
  for (auto *f : {&v->aux.h, &v->aux.rho, &v->aux.omega, &v->aux.pressure, &v->aux.sound_speed, &v->aux.v_sig}) {
    f->resize(n);
    PetscCall(GatherField(comm, MPI_DOUBLE, counts, where, 1, f));
  }
  PetscFunctionReturn(0);
}

}  // namespace sphark
