// `sphark density`: the seed's exercise. Computes h_a = distance to the k-th nearest particle
// (a itself counted first) and rho_a = sum_b m_b W(r_ab, h_a) for one or more kernels, and
// writes a GADGET/SWIFT-layout HDF5 file with SmoothingLength, Density and Density_<kernel>.
// On several MPI ranks the search runs with ghosts (sphark/distributed_density.hpp) and the
// file is written collectively; its contents do not depend on the number of ranks.
#include <omp.h>
#include <petsctime.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <new>
#include <cmath>
#include <string>
#include <vector>

#include "app/cli.hpp"
#include "app/commands.hpp"
#include "parallel/gather.hpp"
#include "sphark/density_knn.hpp"
#include "sphark/distributed_density.hpp"
#include "sphark/initial_conditions.hpp"
#include "sphark/checkpoint.hpp"
#include "sphark/collective.hpp"
#include "sphark/kernel.hpp"
#include "sphark/particle_checks.hpp"
#include "sphark/snapshot.hpp"

namespace sphark {
namespace {

// Settings of the density command, one per option.
struct DensityOptions {
  char input[PETSC_MAX_PATH_LEN] = "";                  // -i: particle file, or empty
  char output[PETSC_MAX_PATH_LEN] = "density.hdf5";     // -o
  PetscInt ic = 0;                                      // -ic: index into kIcNames
  PetscInt n = 100000;                                  // -ic_n
  PetscInt dim = 3;                                     // -ic_dim
  PetscInt seed = 1;                                    // -ic_seed
  PlummerParameters plummer;                            // -ic_plummer_*
  PetscBool periodic = PETSC_TRUE;                      // -density_periodic (files only)
  PetscInt knn = 32;                                    // -density_knn
  std::vector<std::string> kernels = {"cubic", "tophat"};  // -density_kernels
};

const char *const kIcNames[] = {"plummer", "uniform", "lattice"};

PetscErrorCode ReadOptions(DensityOptions *o) {
  PetscFunctionBeginUser;
  const std::string kernel_help = "Kernels to compare, comma-separated; the first is the main one (" +
                                  Kernel::NamesJoined() + ")";
  char kernel_main[64] = "cubic";
  PetscBool kernel_main_set = PETSC_FALSE, kernels_set = PETSC_FALSE;
  char *names[16] = {nullptr};
  PetscInt nnames = 16;
  PetscOptionsBegin(PETSC_COMM_WORLD, nullptr, "sphark density: SPH density with h from the k nearest neighbours", "density");
  PetscCall(PetscOptionsString("-i", "Input particle file (GADGET/SWIFT HDF5, PartType0); empty: use -ic", "", o->input, o->input, sizeof(o->input), nullptr));
  PetscCall(PetscOptionsString("-o", "Output HDF5 file (GADGET/SWIFT layout)", "", o->output, o->output, sizeof(o->output), nullptr));
  PetscCall(PetscOptionsEList("-ic", "Built-in initial conditions (when no -i)", "", kIcNames, 3, kIcNames[o->ic], &o->ic, nullptr));
  PetscCall(PetscOptionsInt("-ic_n", "Number of particles (lattice: rounded to n^d)", "", o->n, &o->n, nullptr));
  PetscCall(PetscOptionsInt("-ic_dim", "Dimension of uniform and lattice sets (1, 2, 3; Plummer is 3-D)", "", o->dim, &o->dim, nullptr));
  PetscCall(PetscOptionsInt("-ic_seed", "Random seed of the plummer and uniform generators", "", o->seed, &o->seed, nullptr));
  PetscCall(PetscOptionsReal("-ic_plummer_a", "Plummer scale radius a", "", o->plummer.a, &o->plummer.a, nullptr));
  PetscCall(PetscOptionsReal("-ic_plummer_mass", "Plummer total mass M", "", o->plummer.mass, &o->plummer.mass, nullptr));
  PetscCall(PetscOptionsReal("-ic_plummer_rmax", "Plummer truncation radius", "", o->plummer.r_max, &o->plummer.r_max, nullptr));
  PetscCall(PetscOptionsBool("-density_periodic", "Treat an input file's box as periodic if it does not say", "", o->periodic, &o->periodic, nullptr));
  PetscCall(PetscOptionsInt("-density_knn", "k: h is the distance to the k-th nearest particle, the particle itself counted first", "", o->knn, &o->knn, nullptr));
  PetscCall(PetscOptionsString("-sph_kernel", ("Main kernel (" + Kernel::NamesJoined() + ")").c_str(), "", kernel_main, kernel_main, sizeof(kernel_main), &kernel_main_set));
  PetscCall(PetscOptionsStringArray("-density_kernels", kernel_help.c_str(), "", names, &nnames, &kernels_set));
  PetscOptionsEnd();

  if (kernels_set) {
    o->kernels.clear();
    for (PetscInt i = 0; i < nnames; ++i) {
      o->kernels.emplace_back(names[i]);
      PetscCall(PetscFree(names[i]));
    }
    PetscCheck(!o->kernels.empty(), PETSC_COMM_WORLD, PETSC_ERR_ARG_WRONG,
               "-density_kernels is empty; give one or more of %s", Kernel::NamesJoined().c_str());
    if (kernel_main_set && o->kernels[0] != kernel_main)
      o->kernels.insert(o->kernels.begin(), kernel_main);
  } else if (kernel_main_set) {
    o->kernels = {kernel_main};
    if (o->kernels[0] != "tophat") o->kernels.push_back("tophat");
  }
  // Validate the scalar settings now, before any work.
  PetscCheck(o->knn >= 2, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-density_knn %" PetscInt_FMT " is too small: h is the distance to the k-th nearest "
             "particle, itself counted first, so k must be at least 2",
             o->knn);
  Kernel probe;
  for (const std::string &name : o->kernels) PetscCall(Kernel::Create(name.c_str(), 3, &probe));
  PetscFunctionReturn(0);
}

PetscErrorCode LoadParticles(const DensityOptions &o, ParticleSet *parts) {
  PetscFunctionBeginUser;
  if (o.input[0]) {
    // Collective: every rank reads every row (on several ranks each then keeps its share,
    // DistributedKnnDensity).
    PetscInt64 n;
    PetscCall(SnapshotCount(PETSC_COMM_WORLD, o.input, &n));
    RowRange rows;
    rows.end = n;
    PetscCall(SnapshotRead(PETSC_COMM_WORLD, o.input, rows, o.periodic, parts));
    PetscCall(PetscPrintf(PETSC_COMM_WORLD, "Read %" PetscInt_FMT " particles (%d-D) from %s\n",
                          parts->size(), parts->box.dim, o.input));
    PetscFunctionReturn(0);
  }
  switch (o.ic) {
    case 0:
      PetscCheck(o.dim == 3, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
                 "The Plummer sphere is 3-D; drop -ic_dim %" PetscInt_FMT " or use -ic uniform", o.dim);
      PetscCall(GeneratePlummer(o.n, o.plummer, (std::uint64_t)o.seed, parts));
      break;
    case 1: PetscCall(GenerateUniform(o.n, (int)o.dim, (std::uint64_t)o.seed, parts)); break;
    default: PetscCall(GenerateLattice(o.n, (int)o.dim, parts)); break;
  }
  PetscCall(PetscPrintf(PETSC_COMM_WORLD, "Generated %" PetscInt_FMT " particles: %s, %d-D\n",
                        parts->size(), kIcNames[o.ic], parts->box.dim));
  PetscFunctionReturn(0);
}

double Quantile(std::vector<double> v, double q) {
  const size_t i = std::min(v.size() - 1, (size_t)(q * (v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + i, v.end());
  return v[i];
}

}  // namespace

PetscErrorCode RunDensityChecked();

// Out of memory is an error message, not an abort.
PetscErrorCode RunDensity() {
  try {
    return RunDensityChecked();
  } catch (const std::bad_alloc &) {
    std::fprintf(stderr, "sphark: error: out of memory: the particle set does not fit in this "
                         "machine's memory; use fewer particles (-ic_n)\n");
    return PETSC_ERR_MEM;
  }
}

PetscErrorCode RunDensityChecked() {
  PetscFunctionBeginUser;
  DensityOptions o;
  PetscCall(cli::CheckIntegerOptions());
  PetscCall(ReadOptions(&o));
  SnapshotInfo info;
  PetscCall(UnitSystemFromOptions(&info.units));
  info.run_name = "density";
  if (cli::HelpRequested()) PetscFunctionReturn(0);
  PetscCall(cli::CheckUnusedOptions());
  PetscMPIInt size;
  PetscCallMPI(MPI_Comm_size(PETSC_COMM_WORLD, &size));
  PetscCall(CollectiveCheck(PETSC_COMM_WORLD, [&]() { return CheckWritable(o.output); }));
  PetscCheck(o.input[0] || o.n >= 1, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE, "-ic_n must be positive");
  if (!o.input[0])  // positions, masses, IDs, h, the k-NN lists and one density per kernel
    PetscCall(CheckMemory((double)o.n * (56 + 24.0 * o.knn + 8.0 * o.kernels.size()), o.n, "-ic_n"));
  {
    const std::string folder = std::filesystem::path(o.output).parent_path().string();
    PetscCall(RemoveStaleTemporaries(folder.empty() ? "." : folder));
  }

  ParticleSet parts;
  PetscCall(LoadParticles(o, &parts));
  PetscCall(CheckParticleSet(parts, o.knn, o.input[0] ? o.input : "the generated set"));
  std::vector<Kernel> kernels(o.kernels.size());
  for (size_t s = 0; s < kernels.size(); ++s)
    PetscCall(Kernel::Create(o.kernels[s].c_str(), parts.box.dim, &kernels[s]));

  PetscLogDouble t0, t1;
  PetscCall(PetscTime(&t0));
  KnnDensityResult res;  // of every particle, in the one-rank order (the summary below)
  // The file's particles and fields: this rank's (all of them on one rank).
  const ParticleSet *own = &parts;
  const KnnDensityResult *own_res = &res;
  DistributedDensity dist;
  if (size == 1) {
    PetscCall(KnnDensity(parts, o.knn, kernels, &res));
  } else {
    PetscCall(DistributedKnnDensity(PETSC_COMM_WORLD, parts, o.knn, kernels, &dist));
    own = &dist.own;
    own_res = &dist.result;
    res = dist.result;
    PetscCall(GatherGlobalOrder(PETSC_COMM_WORLD, dist.gid, 1, &res.h));
    for (auto &rho : res.rho) PetscCall(GatherGlobalOrder(PETSC_COMM_WORLD, dist.gid, 1, &rho));
  }
  PetscCall(PetscTime(&t1));
  PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                        "k-NN (k = %" PetscInt_FMT ") and density with %zu kernel(s): %.3f s "
                        "(%.3f us per particle, %d threads)\n",
                        o.knn, kernels.size(), t1 - t0, 1e6 * (t1 - t0) / parts.size(),
                        omp_get_max_threads()));
  if (size > 1) {
    double in[2] = {(double)dist.ghosts, (double)dist.own.size()}, mx[2], sum[2];
    PetscCallMPI(MPI_Allreduce(in, mx, 2, MPI_DOUBLE, MPI_MAX, PETSC_COMM_WORLD));
    PetscCallMPI(MPI_Allreduce(in, sum, 2, MPI_DOUBLE, MPI_SUM, PETSC_COMM_WORLD));
    PetscCall(PetscPrintf(PETSC_COMM_WORLD,
                          "parallel: %d ranks, owned at most %.0f, ghosts %.0f in all (%.1f%% of the "
                          "particles, at most %.0f on one rank)\n",
                          size, mx[1], sum[0], 100 * sum[0] / std::max(sum[1], 1.0), mx[0]));
  }
  PetscCall(PetscPrintf(PETSC_COMM_WORLD, "h: min %.4g  median %.4g  max %.4g\n",
                        *std::min_element(res.h.begin(), res.h.end()), Quantile(res.h, 0.5),
                        *std::max_element(res.h.begin(), res.h.end())));
  const bool plummer = !o.input[0] && o.ic == 0;
  double centre[3];
  PlummerCentre(parts, centre);
  for (size_t s = 0; s < kernels.size(); ++s) {
    PetscCall(PetscPrintf(PETSC_COMM_WORLD, "rho[%s]: min %.4g  median %.4g  max %.4g", kernels[s].name(),
                          *std::min_element(res.rho[s].begin(), res.rho[s].end()),
                          Quantile(res.rho[s], 0.5),
                          *std::max_element(res.rho[s].begin(), res.rho[s].end())));
    if (plummer)
      PetscCall(PetscPrintf(PETSC_COMM_WORLD, "  median |rho/rho_exact - 1| inside r_half: %.4f",
                            PlummerMedianRelativeError(o.plummer, parts, res.rho[s].data(), centre)));
    PetscCall(PetscPrintf(PETSC_COMM_WORLD, "\n"));
  }

  // Output: SmoothingLength, Density (main kernel), Density_<kernel> for each kernel.
  // (Each rank hands its own particles; the file is in ID order whatever the rank count.)
  std::vector<SnapshotField> fields = {
      {"SmoothingLength", own_res->h.data(), 1, "Distance to the k-th nearest particle (itself first)", {0, 1, 0}},
      {"Density", own_res->rho[0].data(), 1, std::string("SPH density, kernel ") + kernels[0].name(), {1, -3, 0}}};
  for (size_t s = 0; s < kernels.size(); ++s)
    fields.push_back({std::string("Density_") + kernels[s].name(), own_res->rho[s].data(), 1,
                      std::string("SPH density, kernel ") + kernels[s].description(), {1, -3, 0}});
  std::string kernel_list;
  for (const auto &k : o.kernels) kernel_list += (kernel_list.empty() ? "" : ",") + k;
  SnapshotParameters params = {{"command", "density"},
                               {"density_knn", std::to_string(o.knn)},
                               {"density_kernels", kernel_list},
                               {"input", o.input}};
  if (!o.input[0]) {
    params.push_back({"ic", kIcNames[o.ic]});
    params.push_back({"ic_n", std::to_string(o.n)});
    params.push_back({"ic_seed", std::to_string(o.seed)});
  }
  for (const Kernel &kern : kernels)
    params.push_back({std::string("kernel_sigma_") + kern.name(), std::to_string(kern.sigma())});
  if (plummer) {
    params.push_back({"ic_plummer_a", std::to_string(o.plummer.a)});
    params.push_back({"ic_plummer_mass", std::to_string(o.plummer.mass)});
    params.push_back({"ic_plummer_rmax", std::to_string(o.plummer.r_max)});
  }
  PetscCall(SnapshotWrite(PETSC_COMM_WORLD, o.output, *own, fields, params, info));  // collective
  PetscCall(PetscPrintf(PETSC_COMM_WORLD, "Wrote %s\n", o.output));
  PetscFunctionReturn(0);
}

}  // namespace sphark
