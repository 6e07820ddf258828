// sphark::Problem on more than one MPI rank (include/sphark/problem.hpp): the decomposition of
// the particles at SetUp (include/sphark/distributed_hydro.hpp).
#include <algorithm>
#include <cmath>
#include <numeric>

#include "problem/problem_impl.hpp"

namespace sphark {

PetscErrorCode Problem::Impl::Distribute() {
  PetscFunctionBeginUser;
  const PetscInt n = init.parts.size();
  const Box &box = init.parts.box;
  std::vector<double> xw(3 * (size_t)n, 0.0);
  for (PetscInt a = 0; a < n; ++a)
    for (int k = 0; k < box.dim; ++k) xw[3 * (size_t)a + k] = box.wrap(k, init.parts.x[3 * (size_t)a + k]);
  std::vector<PetscInt> mine;
  PetscCall(DecomposeByOrb(comm, box, xw.data(), n, {}, &mine));
  // This rank's share, in global order.
  HydroInitialState own;
  own.parts.box = box;
  own.parts.time = init.parts.time;
  auto take = [&](const auto &from, auto &to, int width) {
    if (from.empty()) return;
    to.resize(mine.size() * width);
    for (size_t i = 0; i < mine.size(); ++i)
      for (int w = 0; w < width; ++w) to[i * width + w] = from[(size_t)mine[i] * width + w];
  };
  take(init.parts.x, own.parts.x, 3);
  take(init.parts.mass, own.parts.mass, 1);
  take(init.parts.id, own.parts.id, 1);
  take(init.velocity, own.velocity, 3);
  take(init.energy, own.energy, 1);
  take(init.density, own.density, 1);
  init = std::move(own);
  gid.assign(mine.begin(), mine.end());
  if (!ev_migrate) PetscCall(PetscLogEventRegister("SPHMigrate", PETSC_OBJECT_CLASSID, &ev_migrate));
  dist = std::make_unique<DistributedHydro>();
  PetscCall(dist->Setup(comm, &hydro, ho, box, layout, init.parts.mass, gid));
  dist_active = std::make_unique<DistributedActivePhysics>(dist.get());
  if (implicit.active()) {
    dimplicit = std::make_unique<DistributedImplicit>();
    PetscCall(dimplicit->Setup(comm, dist.get(), ho, layout));
  }
  PetscFunctionReturn(0);
}

PetscErrorCode Problem::Migrate(TS ts, Vec *Y, const MigrateOptions &o, PetscBool *migrated) {
  PetscFunctionBeginUser;
  Impl &c = *impl_;
  if (migrated) *migrated = PETSC_FALSE;
  if (!c.dist) PetscFunctionReturn(0);
  PetscCall(PetscLogEventBegin(c.ev_migrate, 0, 0, 0, 0));
  PetscMPIInt rank, size;
  PetscCallMPI(MPI_Comm_rank(c.comm, &rank));
  PetscCallMPI(MPI_Comm_size(c.comm, &size));
  const StateLayout &L = c.layout;
  const int bs = L.bs, dim = L.dim;
  const Box &box = c.init.parts.box;
  const PetscInt n = c.local_count();
  // The current (wrapped) positions and the measured costs of every particle in global order
  // on every rank (O(N) per rank: a parallel bisection would avoid it), cut by orthogonal
  // recursive bisection at equal shares of the cost.
  const PetscScalar *y;
  PetscCall(VecGetArrayRead(*Y, &y));
  std::vector<double> xw(3 * (size_t)n, 0.0);
  for (PetscInt a = 0; a < n; ++a)
    for (int k = 0; k < dim; ++k) xw[3 * (size_t)a + k] = box.wrap(k, y[(size_t)a * bs + L.r + k]);
  const std::vector<double> cost = c.dist->Costs();
  std::vector<int> counts(size), displ(size + 1, 0), counts3(size), displ3(size + 1, 0);
  const int nn = (int)n;
  PetscCallMPI(MPI_Allgather(&nn, 1, MPI_INT, counts.data(), 1, MPI_INT, c.comm));
  for (int r = 0; r < size; ++r) {
    displ[r + 1] = displ[r] + counts[r];
    counts3[r] = 3 * counts[r];
    displ3[r + 1] = 3 * displ[r + 1];
  }
  const PetscInt N = displ[size];
  std::vector<std::int64_t> all_gid(N);
  std::vector<double> all_x(3 * (size_t)N), all_cost(N);
  PetscCallMPI(MPI_Allgatherv(c.gid.data(), nn, MPI_INT64_T, all_gid.data(), counts.data(), displ.data(), MPI_INT64_T, c.comm));
  PetscCallMPI(MPI_Allgatherv(xw.data(), 3 * nn, MPI_DOUBLE, all_x.data(), counts3.data(), displ3.data(), MPI_DOUBLE, c.comm));
  PetscCallMPI(MPI_Allgatherv(cost.data(), nn, MPI_DOUBLE, all_cost.data(), counts.data(), displ.data(), MPI_DOUBLE, c.comm));
  std::vector<double> x_g(3 * (size_t)N);
  std::vector<double> cost_g(N);
  for (PetscInt j = 0; j < N; ++j) {
    std::copy(&all_x[3 * (size_t)j], &all_x[3 * (size_t)j + 3], &x_g[3 * (size_t)all_gid[j]]);
    cost_g[all_gid[j]] = all_cost[j];
  }
  std::vector<int> owner;
  PetscCall(AssignOwnersOrb(size, box, x_g.data(), N, cost_g, &owner));
  // Whether to move: particles outside their rank's range, or the cost out of balance.
  double stats[2] = {0, 0};  // particles that would move, this rank's cost
  for (PetscInt a = 0; a < n; ++a) {
    stats[0] += owner[c.gid[a]] != rank;
    stats[1] += cost[a];
  }
  double moving = 0, max_cost = 0, total_cost = 0;
  PetscCallMPI(MPI_Allreduce(&stats[0], &moving, 1, MPI_DOUBLE, MPI_SUM, c.comm));
  PetscCallMPI(MPI_Allreduce(&stats[1], &max_cost, 1, MPI_DOUBLE, MPI_MAX, c.comm));
  PetscCallMPI(MPI_Allreduce(&stats[1], &total_cost, 1, MPI_DOUBLE, MPI_SUM, c.comm));
  const double imbalance = total_cost > 0 ? max_cost / (total_cost / size) : 1;
  c.last_imbalance = imbalance;
  if (!(moving > o.fraction * N || imbalance > o.imbalance)) {
    PetscCall(VecRestoreArrayRead(*Y, &y));
    PetscCall(PetscLogEventEnd(c.ev_migrate, 0, 0, 0, 0));
    PetscFunctionReturn(0);
  }
  // Each particle's row, mass, ID, global index, last h and -ts_type mprk split (or -1) to its
  // new owner.
  const int w = bs + 5;
  const std::vector<double> &h = c.dist->smoothing_lengths();
  const std::vector<int> mprk_role = c.MprkRoles();
  std::vector<std::vector<double>> out(size);
  for (PetscInt a = 0; a < n; ++a) {
    std::vector<double> &o_r = out[owner[c.gid[a]]];
    o_r.insert(o_r.end(), &y[(size_t)a * bs], &y[(size_t)(a + 1) * bs]);
    o_r.push_back(c.init.parts.mass[a]);
    o_r.push_back((double)c.init.parts.id[a]);
    o_r.push_back((double)c.gid[a]);
    o_r.push_back(h[a]);
    o_r.push_back(mprk_role.empty() ? -1.0 : (double)mprk_role[a]);
  }
  PetscCall(VecRestoreArrayRead(*Y, &y));
  std::vector<int> sc(size), rc(size), sd(size + 1, 0), rd(size + 1, 0);
  for (int r = 0; r < size; ++r) sc[r] = (int)out[r].size();
  PetscCallMPI(MPI_Alltoall(sc.data(), 1, MPI_INT, rc.data(), 1, MPI_INT, c.comm));
  for (int r = 0; r < size; ++r) sd[r + 1] = sd[r] + sc[r], rd[r + 1] = rd[r] + rc[r];
  std::vector<double> sbuf(sd[size]), rbuf(rd[size]);
  for (int r = 0; r < size; ++r) std::copy(out[r].begin(), out[r].end(), sbuf.begin() + sd[r]);
  PetscCallMPI(MPI_Alltoallv(sbuf.data(), sc.data(), sd.data(), MPI_DOUBLE, rbuf.data(), rc.data(), rd.data(), MPI_DOUBLE, c.comm));
  // The new owned set, in global order.
  const PetscInt m = (PetscInt)(rbuf.size() / w);
  std::vector<PetscInt> order(m);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](PetscInt a, PetscInt b) { return rbuf[(size_t)a * w + bs + 2] < rbuf[(size_t)b * w + bs + 2]; });
  HydroInitialState own;
  own.parts.box = box;
  own.parts.time = c.init.parts.time;
  own.parts.x.assign(3 * (size_t)m, 0.0);
  own.parts.mass.resize(m);
  own.parts.id.resize(m);
  own.velocity.assign(3 * (size_t)m, 0.0);
  if (L.HasEnergy()) own.energy.resize(m);
  if (L.HasDensity()) own.density.resize(m);
  std::vector<double> rows((size_t)m * bs), h_new(m);
  std::vector<int> role_new(m);
  c.gid.resize(m);
  for (PetscInt i = 0; i < m; ++i) {
    const double *e = &rbuf[(size_t)order[i] * w];
    std::copy(e, e + bs, &rows[(size_t)i * bs]);
    for (int k = 0; k < dim; ++k) {
      own.parts.x[3 * (size_t)i + k] = e[L.r + k];
      own.velocity[3 * (size_t)i + k] = e[L.v + k];
    }
    if (L.HasEnergy()) own.energy[i] = e[L.e];
    if (L.HasDensity()) own.density[i] = e[L.rho];
    own.parts.mass[i] = e[bs];
    own.parts.id[i] = (std::int64_t)e[bs + 1];
    c.gid[i] = (std::int64_t)e[bs + 2];
    h_new[i] = e[bs + 3];
    role_new[i] = (int)e[bs + 4];
  }
  c.init = std::move(own);
  // A clean restart of the TS at the same time, step number and step size on the new Vec.
  PetscReal t, dt;
  PetscInt step;
  PetscCall(TSGetTime(ts, &t));
  PetscCall(TSGetTimeStep(ts, &dt));
  PetscCall(TSGetStepNumber(ts, &step));
  PetscCall(c.FreeTSObjects());
  PetscCall(TSReset(ts));
  PetscCall(VecDestroy(&c.templ));
  PetscCall(VecCreate(c.comm, &c.templ));
  PetscCall(VecSetSizes(c.templ, m * bs, PETSC_DECIDE));
  PetscCall(VecSetBlockSize(c.templ, bs));
  PetscCall(VecSetFromOptions(c.templ));
  PetscCall(VecDestroy(Y));
  PetscCall(VecDuplicate(c.templ, Y));
  PetscScalar *yn;
  PetscCall(VecGetArray(*Y, &yn));
  std::copy(rows.begin(), rows.end(), yn);
  PetscCall(VecRestoreArray(*Y, &yn));
  PetscCall(c.dist->Setup(c.comm, &c.hydro, c.ho, box, L, c.init.parts.mass, c.gid));
  c.dist->SetSmoothingLengths(h_new);
  c.geometry_positions.clear();  // the implicit geometry is taken again on the new local set
  if (c.dimplicit) c.dimplicit->Reset();
  PetscCall(TSSetSolution(ts, *Y));
  PetscCall(TSSetTime(ts, t));
  PetscCall(TSSetTimeStep(ts, dt));
  PetscCall(TSSetStepNumber(ts, step));
  PetscCall(c.SetSplits());
  if (!mprk_role.empty()) PetscCall(c.RestoreMprkSplits(ts, role_new));  // the same classes and step
  PetscCall(c.SetFieldTolerances());
  if (c.coloured_jacobian.attached())  // its rows are the new owned particles'
    PetscCall(c.coloured_jacobian.Attach(ts, &c.hydro, c.dist.get(), m * bs));
  ++c.migrations;
  if (migrated) *migrated = PETSC_TRUE;
  PetscCall(PetscLogEventEnd(c.ev_migrate, 0, 0, 0, 0));
  PetscFunctionReturn(0);
}

PetscErrorCode Problem::ViewParallel(bool per_rank) const {
  PetscFunctionBeginUser;
  if (!impl_->dist) PetscFunctionReturn(0);
  PetscCall(impl_->dist->View(per_rank));
  PetscCall(PetscPrintf(impl_->comm, "parallel: %" PetscInt_FMT " migrations; cost imbalance (max / mean) %.3f at the last check\n",
                        impl_->migrations, impl_->last_imbalance));
  PetscFunctionReturn(0);
}

}  // namespace sphark
