// `sphark relax`: a glass initial condition. N = n^d equal-mass particles in a periodic box,
// relaxed by damped SPH to a constant target density (include/sphark/glass.hpp), written as a
// GADGET/SWIFT-layout HDF5 snapshot that the scenes with a glass option read (-scene_glass
// FILE). Prints the density noise of the glass, of its random start and of the lattice of the
// same N in the same box, all with the summation density of the kernel and eta given. On
// several MPI ranks each relaxes its box of the particles (RelaxGlass on PETSC_COMM_WORLD) and
// the file is written collectively.
#include <petsctime.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "app/cli.hpp"
#include "app/commands.hpp"
#include "sphark/collective.hpp"
#include "sphark/glass.hpp"
#include "sphark/kernel.hpp"
#include "sphark/snapshot.hpp"

namespace sphark {
namespace {

const char *const kStartNames[] = {"random", "lattice", "jitter"};

struct RelaxCommandOptions {
  GlassOptions glass;
  char output[PETSC_MAX_PATH_LEN] = "glass.hdf5";
};

PetscErrorCode ReadOptions(RelaxCommandOptions *o) {
  PetscFunctionBeginUser;
  GlassOptions &g = o->glass;
  PetscInt dim = g.dim, start = (PetscInt)g.start, seed = (PetscInt)g.seed, nbox = 3;
  PetscReal box[3] = {g.box[0], g.box[1], g.box[2]};
  PetscBool box_set = PETSC_FALSE;
  const std::string kernel_help = "Kernel the glass is relaxed with (use the run's; " + Kernel::NamesJoined() + ")";
  PetscOptionsBegin(PETSC_COMM_WORLD, nullptr, "sphark relax: a glass by damped SPH with a constant target density", "relax");
  PetscCall(PetscOptionsString("-o", "Output HDF5 snapshot (GADGET/SWIFT layout)", "", o->output, o->output, sizeof(o->output), nullptr));
  PetscCall(PetscOptionsInt("-relax_dim", "Dimension (1, 2, 3)", "", dim, &dim, nullptr));
  PetscCall(PetscOptionsInt("-relax_n", "Particles per side: N = n^dim", "", g.n, &g.n, nullptr));
  PetscCall(PetscOptionsRealArray("-relax_box", "Box side lengths, comma-separated (periodic; default 1,1,1)", "", box, &nbox, &box_set));
  PetscCall(PetscOptionsEList("-relax_start", "Start: random positions, the lattice, or the lattice jittered by +-0.2 spacings", "", kStartNames, 3, kStartNames[start], &start, nullptr));
  PetscCall(PetscOptionsInt("-relax_seed", "Random seed of the start", "", seed, &seed, nullptr));
  PetscCall(PetscOptionsString("-sph_kernel", kernel_help.c_str(), "", g.kernel, g.kernel, sizeof(g.kernel), nullptr));
  PetscCall(PetscOptionsReal("-sph_eta", "h = eta (m/rho)^(1/d) (0: the kernel's default, as in sphark run)", "", g.eta, &g.eta, nullptr));
  PetscCall(PetscOptionsInt("-relax_max_steps", "Largest number of damped steps", "", g.max_steps, &g.max_steps, nullptr));
  PetscCall(PetscOptionsReal("-relax_rho_tol", "Stop when the rms of rho/<rho> - 1 is below this (0: off)", "", g.rho_tol, &g.rho_tol, nullptr));
  PetscCall(PetscOptionsReal("-relax_v_tol", "Stop when the rms velocity is below this many sound speeds (0: off)", "", g.v_tol, &g.v_tol, nullptr));
  PetscCall(PetscOptionsReal("-relax_damping", "Fraction of the velocity removed per step, in (0, 1)", "", g.damping, &g.damping, nullptr));
  PetscCall(PetscOptionsReal("-relax_cfl", "Step dt = C min h / c_s", "", g.cfl, &g.cfl, nullptr));
  PetscCall(PetscOptionsInt("-relax_monitor", "Print the progress every this many steps (0: never)", "", g.monitor_every, &g.monitor_every, nullptr));
  PetscOptionsEnd();
  PetscCheck(dim >= 1 && dim <= 3, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-relax_dim %" PetscInt_FMT " must be 1, 2 or 3", dim);
  PetscCheck(seed >= 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE, "-relax_seed must not be negative");
  if (box_set)
    PetscCheck(nbox == dim, PETSC_COMM_WORLD, PETSC_ERR_ARG_WRONG,
               "-relax_box has %" PetscInt_FMT " lengths; give %" PetscInt_FMT " (one per dimension)",
               nbox, dim);
  g.dim = (int)dim;
  g.start = (GlassStart)start;
  g.seed = (std::uint64_t)seed;
  for (int k = 0; k < 3; ++k) g.box[k] = box_set && k < nbox ? box[k] : 1.0;
  Kernel probe;
  PetscCall(Kernel::Create(g.kernel, g.dim, &probe));
  PetscFunctionReturn(0);
}

}  // namespace

PetscErrorCode RunRelax() {
  PetscFunctionBeginUser;
  RelaxCommandOptions o;
  PetscCall(cli::CheckIntegerOptions());
  PetscCall(ReadOptions(&o));
  if (cli::HelpRequested()) PetscFunctionReturn(0);
  PetscCall(cli::CheckUnusedOptions());
  // On several ranks each relaxes its box of the particles (F with ghosts, RelaxGlass on the
  // communicator) and the file is written collectively.
  PetscMPIInt size, rank;
  PetscCallMPI(MPI_Comm_size(PETSC_COMM_WORLD, &size));
  PetscCallMPI(MPI_Comm_rank(PETSC_COMM_WORLD, &rank));
  PetscCall(CollectiveCheck(PETSC_COMM_WORLD, [&]() { return CheckWritable(o.output); }));
  const GlassOptions &g = o.glass;
  double total = 1, volume = 1;
  for (int k = 0; k < g.dim; ++k) total *= (double)g.n, volume *= g.box[k];
  PetscCheck(total <= 5e7, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-relax_n %" PetscInt_FMT " makes %.3g particles in %d-D: too many for one machine; "
             "give a smaller -relax_n", g.n, total, g.dim);
  PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                        "Relaxing %.0f particles (%d-D, %s start, kernel %s) by damped SPH: "
                        "damping %g per step, CFL %g, at most %" PetscInt_FMT " steps\n",
                        total, g.dim, kStartNames[(int)g.start], g.kernel, g.damping, g.cfl,
                        g.max_steps));
  PetscLogDouble t0, t1;
  PetscCall(PetscTime(&t0));
  ParticleSet parts;
  GlassReport rep;
  PetscCall(RelaxGlass(PETSC_COMM_WORLD, g, &parts, &rep, [](PetscInt step, double rms, double vrms) {
    PetscPrintf(PETSC_COMM_WORLD, "  step %6" PetscInt_FMT ": rms(rho/<rho> - 1) %.4e, rms v %.3e c_s\n",
                step, rms, vrms);
  }));
  PetscCall(PetscTime(&t1));
  PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                        "Stopped by %s after %" PetscInt_FMT " steps (%.2f s): rms(rho/<rho> - 1) "
                        "%.4e (start %.4e), max %.4e, rms v %.3e c_s, <rho> / rho0 - 1 = %.3e\n",
                        rep.stopped.c_str(), rep.steps, t1 - t0, rep.rho_rms, rep.rho_rms_start,
                        rep.rho_max, rep.v_rms, rep.mean_rho * volume / g.mass - 1));
  {  // the lattice of the same N in the same box, for comparison
    GlassOptions lo = g;
    lo.start = GlassStart::kLattice;
    lo.max_steps = 0;
    lo.monitor_every = 0;
    ParticleSet lattice;
    GlassReport lrep;
    PetscCall(RelaxGlass(PETSC_COMM_WORLD, lo, &lattice, &lrep));
    PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                          "Density noise, glass / lattice of the same N: rms %.4e / %.4e, max "
                          "%.4e / %.4e\n",
                          rep.rho_rms, lrep.rho_rms, rep.rho_max, lrep.rho_max));
  }
  SnapshotParameters params = {{"command", "relax"},
                               {"relax_dim", std::to_string(g.dim)},
                               {"relax_n", std::to_string(g.n)},
                               {"relax_start", kStartNames[(int)g.start]},
                               {"relax_seed", std::to_string(g.seed)},
                               {"relax_steps", std::to_string(rep.steps)},
                               {"relax_stopped", rep.stopped},
                               {"relax_rho_rms", ExactText(rep.rho_rms)},
                               {"relax_v_rms", ExactText(rep.v_rms)},
                               {"sph_kernel", g.kernel},
                               {"sph_eta", ExactText(g.eta)}};
  SnapshotInfo info;
  info.run_name = "relax";
  if (size == 1) {
    PetscCall(SnapshotWrite(o.output, parts, {}, params, info));
  } else {  // every rank holds every particle: each writes an equal share, in ID order
    const PetscInt n = parts.size(), lo = n * rank / size, hi = n * (rank + 1) / size;
    ParticleSet share;
    share.box = parts.box;
    share.time = parts.time;
    share.x.assign(parts.x.begin() + 3 * lo, parts.x.begin() + 3 * hi);
    share.mass.assign(parts.mass.begin() + lo, parts.mass.begin() + hi);
    share.id.assign(parts.id.begin() + lo, parts.id.begin() + hi);
    PetscCall(SnapshotWrite(PETSC_COMM_WORLD, o.output, share, {}, params, info));
  }
  PetscCall(PetscPrintf(PETSC_COMM_WORLD, "Wrote %s\n", o.output));
  PetscFunctionReturn(0);
}

}  // namespace sphark
