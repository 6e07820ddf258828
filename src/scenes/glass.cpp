// Glass initial conditions by damped SPH relaxation (include/sphark/glass.hpp for the method and
// its references). The force is the code's own F (Hydro::Rhs) for an isothermal gas with
// summation density and no artificial dissipation, so the glass is at rest for exactly the
// density estimator and kernel of a run that uses the same -sph_kernel and -sph_eta.
#include "sphark/glass.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "parallel/gather.hpp"
#include "sphark/distributed_hydro.hpp"
#include "sphark/hydro.hpp"
#include "sphark/snapshot.hpp"

namespace sphark {
namespace {

HydroOptions RelaxPhysics(const char *kernel, double eta) {
  HydroOptions h;
  std::snprintf(h.kernel, sizeof(h.kernel), "%s", kernel);
  h.eta = eta;
  h.eos = EquationOfState::kIsothermal;
  h.cs = 1;
  h.av_alpha = 0;  // no viscosity: the damping is the explicit velocity factor
  h.ac_alpha = 0;
  return h;
}

// rms and max of rho / <rho> - 1.
void Noise(const std::vector<double> &rho, double *rms, double *max, double *mean) {
  double m = 0;
  for (double r : rho) m += r;
  m /= (double)rho.size();
  double s = 0, mx = 0;
  for (double r : rho) {
    const double d = r / m - 1;
    s += d * d;
    mx = std::max(mx, std::fabs(d));
  }
  *rms = std::sqrt(s / (double)rho.size());
  *max = mx;
  *mean = m;
}

// Why the relaxation stops after this step's F (nullptr: it goes on): the density noise below
// -relax_rho_tol, the rms velocity below -relax_v_tol (not at the start, where it is 0), or
// the step limit.
const char *StopReason(const GlassOptions &o, PetscInt step, double rms, double vrms) {
  if (o.rho_tol > 0 && rms < o.rho_tol) return "rho_tol";
  if (step > 0 && o.v_tol > 0 && vrms < o.v_tol) return "v_tol";
  if (step >= o.max_steps) return "max_steps";
  return nullptr;
}

// The damped kick and the drift of n particles of the state y (F in f), wrapped into the box.
void KickDampDrift(const GlassOptions &o, const StateLayout &layout, const Box &box, int dim, PetscInt n,
                   double dt, const double *f, double *y) {
  const int bs = layout.bs;
  for (PetscInt i = 0; i < n; ++i)
    for (int k = 0; k < dim; ++k) {
      double &v = y[(size_t)i * bs + layout.v + k];
      double &x = y[(size_t)i * bs + layout.r + k];
      v = (1 - o.damping) * (v + dt * f[(size_t)i * bs + layout.v + k]);
      x = box.wrap(k, x + dt * v);
    }
}

// The relaxation of RelaxGlass on the ranks of comm (every rank holds the same start in
// *parts): each rank owns a box of the recursive bisection (AssignOwnersOrb), F is the
// distributed hydro's (ghosts through its PetscSF; include/sphark/distributed_hydro.hpp), the
// noise, the rms velocity and the smallest h are MPI reductions, and the kick-damp-drift update
// is per owned particle. The particles keep their owners for the whole relaxation (the ghost
// layer follows them); at the end every rank gets every position, in the start's order.
PetscErrorCode RelaxDistributed(MPI_Comm comm, const GlassOptions &o, const HydroOptions &h,
                                const StateLayout &layout, ParticleSet *parts, GlassReport *rep,
                                const std::function<void(PetscInt, double, double)> &monitor) {
  PetscFunctionBeginUser;
  ParticleSet &p = *parts;
  const int dim = o.dim, bs = layout.bs;
  const PetscInt total = p.size();
  std::vector<PetscInt> mine;
  PetscCall(DecomposeByOrb(comm, p.box, p.x.data(), total, {}, &mine));
  const PetscInt n = (PetscInt)mine.size();
  std::vector<double> mass(n), y((size_t)n * bs, 0.0), f(y.size());
  std::vector<std::int64_t> gid(n);
  for (PetscInt i = 0; i < n; ++i) {
    gid[i] = mine[i];
    mass[i] = p.mass[mine[i]];
    for (int k = 0; k < dim; ++k) y[(size_t)i * bs + layout.r + k] = p.x[3 * (size_t)mine[i] + k];
  }
  Hydro local;
  PetscCall(local.Setup(h, p.box, {}, layout, true));
  DistributedHydro dist;
  PetscCall(dist.Setup(comm, &local, h, p.box, layout, mass, gid));
  HydroAuxiliaries aux;
  PetscInt step = 0;
  double rms = 0, mx = 0, mean = 0, vrms = 0;
  rep->stopped = "max_steps";
  for (;; ++step) {
    PetscCall(dist.Rhs(y.data(), f.data()));
    dist.LastAuxiliaries(&aux);
    // As Noise: the mean, then the rms and max of rho / <rho> - 1; the rms velocity; min h.
    double sums[2] = {0, 0}, hmin = INFINITY;
    for (PetscInt i = 0; i < n; ++i) {
      sums[0] += aux.rho[i];
      for (int k = 0; k < dim; ++k) sums[1] += y[(size_t)i * bs + layout.v + k] * y[(size_t)i * bs + layout.v + k];
      hmin = std::min(hmin, aux.h[i]);
    }
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, sums, 2, MPI_DOUBLE, MPI_SUM, comm));
    mean = sums[0] / (double)total;
    double dev[2] = {0, 0};  // sum of squares, -max
    for (PetscInt i = 0; i < n; ++i) {
      const double d = aux.rho[i] / mean - 1;
      dev[0] += d * d;
      dev[1] = std::max(dev[1], std::fabs(d));
    }
    double red[2];
    PetscCallMPI(MPI_Allreduce(&dev[0], &red[0], 1, MPI_DOUBLE, MPI_SUM, comm));
    PetscCallMPI(MPI_Allreduce(&dev[1], &red[1], 1, MPI_DOUBLE, MPI_MAX, comm));
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &hmin, 1, MPI_DOUBLE, MPI_MIN, comm));
    rms = std::sqrt(red[0] / (double)total);
    mx = red[1];
    vrms = std::sqrt(sums[1] / (double)total);  // c_s = 1
    if (step == 0) rep->rho_rms_start = rms;
    if (monitor && o.monitor_every > 0 && step % o.monitor_every == 0) monitor(step, rms, vrms);
    if (const char *why = StopReason(o, step, rms, vrms)) {
      rep->stopped = why;
      break;
    }
    KickDampDrift(o, layout, p.box, dim, n, o.cfl * hmin, f.data(), y.data());  // dt = h / c_s, c_s = 1
  }
  std::vector<double> x((size_t)n * 3, 0.0);
  for (PetscInt i = 0; i < n; ++i)
    for (int k = 0; k < dim; ++k) x[3 * (size_t)i + k] = p.box.wrap(k, y[(size_t)i * bs + layout.r + k]);
  PetscCall(GatherGlobalOrder(comm, gid, 3, &x));
  p.x = std::move(x);
  rep->steps = step;
  rep->rho_rms = rms;
  rep->rho_max = mx;
  rep->v_rms = vrms;
  rep->mean_rho = mean;
  PetscFunctionReturn(0);
}

}  // namespace

PetscErrorCode RelaxGlass(const GlassOptions &o, ParticleSet *parts, GlassReport *rep,
                          const std::function<void(PetscInt, double, double)> &monitor) {
  PetscFunctionBeginUser;
  PetscCall(RelaxGlass(PETSC_COMM_SELF, o, parts, rep, monitor));
  PetscFunctionReturn(0);
}

PetscErrorCode RelaxGlass(MPI_Comm comm, const GlassOptions &o, ParticleSet *parts, GlassReport *rep,
                          const std::function<void(PetscInt, double, double)> &monitor) {
  PetscFunctionBeginUser;
  const int dim = o.dim;
  PetscCheck(dim >= 1 && dim <= 3, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "relax: dimension %d must be 1, 2 or 3 (-relax_dim)", dim);
  PetscCheck(o.n >= 4, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "relax: -relax_n %" PetscInt_FMT " must be at least 4 particles per side", o.n);
  for (int k = 0; k < dim; ++k)
    PetscCheck(o.box[k] > 0 && std::isfinite(o.box[k]), comm, PETSC_ERR_ARG_OUTOFRANGE,
               "relax: box side %d is %g: give positive lengths (-relax_box)", k, o.box[k]);
  PetscCheck(o.damping > 0 && o.damping < 1, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "relax: -relax_damping %g must be in (0, 1): the fraction of the velocity removed "
             "per step", o.damping);
  PetscCheck(o.cfl > 0 && o.cfl <= 1, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "relax: -relax_cfl %g must be in (0, 1]", o.cfl);
  PetscCheck(o.max_steps >= 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "relax: -relax_max_steps must not be negative");
  PetscCheck(o.rho_tol >= 0 && o.v_tol >= 0, comm, PETSC_ERR_ARG_OUTOFRANGE,
             "relax: -relax_rho_tol and -relax_v_tol must not be negative");

  // The start: N = n^dim particles, random, on the lattice, or the lattice jittered.
  PetscInt total = 1;
  for (int k = 0; k < dim; ++k) total *= o.n;
  ParticleSet &p = *parts;
  p.resize(total);
  p.time = 0;
  p.box.dim = dim;
  for (int k = 0; k < 3; ++k) {
    p.box.lo[k] = 0;
    p.box.len[k] = k < dim ? o.box[k] : 0;
    p.box.periodic[k] = k < dim;
  }
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (PetscInt a = 0; a < total; ++a) {
    PetscInt rest = a;
    for (int k = 0; k < dim; ++k) {
      const double cell = (double)(rest % o.n);
      rest /= o.n;
      double s;
      if (o.start == GlassStart::kRandom) s = u01(rng);
      else if (o.start == GlassStart::kLattice) s = (cell + 0.5) / (double)o.n;
      else s = (cell + 0.5 + 0.4 * (u01(rng) - 0.5)) / (double)o.n;
      p.x[3 * (size_t)a + k] = p.box.wrap(k, s * o.box[k]);
    }
    p.mass[a] = o.mass / (double)total;
  }

  // The relaxation: Y = (r, v) of an isothermal gas, F from the code's hydro.
  HydroOptions h = RelaxPhysics(o.kernel, o.eta);
  if (o.h_tol > 0) h.h_tol = o.h_tol;
  const StateLayout layout = StateLayout::Make(dim, false, false);
  PetscMPIInt size;
  PetscCallMPI(MPI_Comm_size(comm, &size));
  if (size > 1) {
    PetscCall(RelaxDistributed(comm, o, h, layout, parts, rep, monitor));
    PetscFunctionReturn(0);
  }
  Hydro hydro;
  PetscCall(hydro.Setup(h, p.box, p.mass, layout));
  const int bs = layout.bs;
  std::vector<double> y((size_t)total * bs, 0.0), f(y.size());
  for (PetscInt a = 0; a < total; ++a)
    for (int k = 0; k < dim; ++k) y[(size_t)a * bs + layout.r + k] = p.x[3 * (size_t)a + k];

  PetscInt step = 0;
  double rms = 0, mx = 0, mean = 0, vrms = 0;
  rep->stopped = "max_steps";
  for (;; ++step) {
    PetscCall(hydro.Rhs(y.data(), f.data()));
    Noise(hydro.last().rho, &rms, &mx, &mean);
    double v2 = 0;
    for (PetscInt a = 0; a < total; ++a)
      for (int k = 0; k < dim; ++k) v2 += y[(size_t)a * bs + layout.v + k] * y[(size_t)a * bs + layout.v + k];
    vrms = std::sqrt(v2 / (double)total);  // c_s = 1
    if (step == 0) rep->rho_rms_start = rms;
    if (monitor && o.monitor_every > 0 && step % o.monitor_every == 0) monitor(step, rms, vrms);
    if (const char *why = StopReason(o, step, rms, vrms)) {
      rep->stopped = why;
      break;
    }
    double hmin = hydro.last().h[0];
    for (double hh : hydro.last().h) hmin = std::min(hmin, hh);
    KickDampDrift(o, layout, p.box, dim, total, o.cfl * hmin, f.data(), y.data());  // dt = h / c_s, c_s = 1
  }
  for (PetscInt a = 0; a < total; ++a)
    for (int k = 0; k < dim; ++k) p.x[3 * (size_t)a + k] = p.box.wrap(k, y[(size_t)a * bs + layout.r + k]);
  rep->steps = step;
  rep->rho_rms = rms;
  rep->rho_max = mx;
  rep->v_rms = vrms;
  rep->mean_rho = mean;
  PetscFunctionReturn(0);
}

PetscErrorCode DensityNoise(const ParticleSet &parts, const char *kernel, double eta, double *rms,
                            double *max, double *mean) {
  PetscFunctionBeginUser;
  const int dim = parts.box.dim;
  const StateLayout layout = StateLayout::Make(dim, false, false);
  Hydro hydro;
  PetscCall(hydro.Setup(RelaxPhysics(kernel, eta), parts.box, parts.mass, layout));
  std::vector<double> y((size_t)parts.size() * layout.bs, 0.0);
  for (PetscInt a = 0; a < parts.size(); ++a)
    for (int k = 0; k < dim; ++k) y[(size_t)a * layout.bs + k] = parts.x[3 * (size_t)a + k];
  HydroAuxiliaries aux;
  PetscCall(hydro.Auxiliaries(y.data(), &aux));
  Noise(aux.rho, rms, max, mean);
  PetscFunctionReturn(0);
}

PetscErrorCode GlassForScene(const char *scene, int dim, PetscInt n, const std::string &file,
                             const char *kernel, double eta, ParticleSet *parts) {
  PetscFunctionBeginUser;
  if (!file.empty()) {
    PetscCall(SnapshotRead(file, true, parts));
    const Box &b = parts->box;
    bool unit = b.dim == dim;
    for (int k = 0; k < dim && unit; ++k)
      unit = b.periodic[k] && std::fabs(b.lo[k]) < 1e-12 && std::fabs(b.len[k] - 1) < 1e-12;
    PetscCheck(unit, PETSC_COMM_SELF, PETSC_ERR_ARG_WRONG,
               "%s: -scene_glass %s is not a periodic %d-D unit box (make one with `sphark relax "
               "-relax_dim %d -relax_n N -o FILE`)",
               scene, file.c_str(), dim, dim);
    const PetscInt total = parts->size();
    for (PetscInt a = 0; a < total; ++a) parts->mass[a] = 1.0 / (double)total;
    for (PetscInt a = 0; a < total; ++a) parts->id[a] = a + 1;
    parts->time = 0;
    PetscCall(PetscPrintf(PETSC_COMM_WORLD, "%s: glass of %" PetscInt_FMT " particles from %s\n",
                          scene, total, file.c_str()));
    PetscFunctionReturn(0);
  }
  GlassOptions o;
  o.dim = dim;
  o.n = n;
  std::snprintf(o.kernel, sizeof(o.kernel), "%s", kernel);
  o.eta = eta;
  GlassReport rep;
  PetscCall(RelaxGlass(o, parts, &rep));
  PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                        "%s: glass of %" PetscInt_FMT " particles relaxed in %" PetscInt_FMT
                        " steps (stopped by %s): rms density error %.3g (random start %.3g), rms "
                        "velocity %.2g c_s\n",
                        scene, parts->size(), rep.steps, rep.stopped.c_str(), rep.rho_rms,
                        rep.rho_rms_start, rep.v_rms));
  PetscFunctionReturn(0);
}

}  // namespace sphark
