// sphark/glass.hpp — glass initial conditions: equal-mass particles relaxed by damped SPH to a
// constant target density in a periodic box (src/scenes/glass.cpp; `sphark relax`).
//
// The relaxation is damped SPH, the usual way of making an SPH glass (reviewed by Price 2012,
// J. Comput. Phys. 231, 759; Diehl et al. 2015, PASA 32, e048 and Arth et al. 2019, WVTICs,
// arXiv:1907.11250, compare it with their weighted Voronoi tessellations): the particles feel
// the SPH pressure force of an isothermal gas, P = c_s^2 rho (the code's grad-h force, Price 2012
// eq. 35, the summation density with h = eta (m/rho)^(1/d) and no artificial dissipation), so
// every density excess pushes its particles apart; with equal masses m = rho0 V / N the resting
// states are sets of near-uniform density rho0 (a lattice is one). The velocity is damped every step,
//   v <- (1 - zeta) (v + a dt),  x <- x + v dt,  dt = C min_a h_a / c_s   (kick, damp, drift),
// so the kinetic energy the force releases is removed and the particles settle into a glass: an
// isotropic, disordered set of near-uniform density, without the lattice's preferred directions.
// Stopping: the rms relative density error sqrt(<(rho_a/<rho> - 1)^2>) below a tolerance, or
// the rms velocity below a tolerance (in units of c_s: the motion has died out), or a maximum
// number of steps.
#pragma once

#include <petscsys.h>

#include <cstdint>
#include <functional>
#include <string>

#include "sphark/particles.hpp"

namespace sphark {

enum class GlassStart { kRandom, kLattice, kJitter };

struct GlassOptions {
  int dim = 2;                       // -relax_dim
  PetscInt n = 32;                   // -relax_n: particles per side; N = n^dim in the unit box
  double box[3] = {1, 1, 1};         // -relax_box: side lengths (N = n^dim regardless: rho0 = M/V)
  double mass = 1;                   // total mass: rho0 = mass / volume
  GlassStart start = GlassStart::kRandom;  // -relax_start
  std::uint64_t seed = 1;            // -relax_seed
  char kernel[64] = "cubic";         // -sph_kernel: the kernel the glass is in equilibrium for
  double eta = 0;                    // -sph_eta (0: the code's default for the kernel)
  PetscInt max_steps = 2000;         // -relax_max_steps
  double rho_tol = 0;                // -relax_rho_tol: stop when the rms density error is below
  double v_tol = 1e-4;               // -relax_v_tol: stop when the rms velocity / c_s is below
  double damping = 0.1;              // -relax_damping zeta: velocity fraction removed per step
  double cfl = 0.3;                  // -relax_cfl C
  PetscInt monitor_every = 100;      // -relax_monitor: progress line every this many steps (0: none)
  double h_tol = 0;                  // the h solve's relative tolerance (0: the hydro's default)
};

struct GlassReport {
  PetscInt steps = 0;
  double rho_rms_start = 0, rho_rms = 0;  // rms of rho_a / <rho> - 1 at the start and the end
  double rho_max = 0;                     // max |rho_a / <rho> - 1| at the end
  double v_rms = 0;                       // rms |v| / c_s at the end
  double mean_rho = 0;                    // <rho> at the end (the kernel sum's bias on rho0)
  std::string stopped;                    // why it stopped ("rho_tol", "v_tol", "max_steps")
};

// Relaxes N = n^dim equal-mass particles in the periodic box [0, box) to a glass. Progress lines
// go through `monitor` (step, rms density error, rms velocity) when it is set.
PetscErrorCode RelaxGlass(const GlassOptions &opts, ParticleSet *parts, GlassReport *report,
                          const std::function<void(PetscInt, double, double)> &monitor = {});
// The same on the ranks of comm (collective; the same options on every rank): each rank relaxes
// the particles of its box of a recursive bisection with the distributed F (ghosts from the
// neighbouring ranks), the noise and the step from MPI reductions; every rank gets the whole
// set, in the same order as on one rank. On one rank it is the function above.
PetscErrorCode RelaxGlass(MPI_Comm comm, const GlassOptions &opts, ParticleSet *parts, GlassReport *report,
                          const std::function<void(PetscInt, double, double)> &monitor = {});

// The rms and max of rho_a / <rho> - 1 of a particle set with the code's summation density for
// the kernel and eta (0: default) given; <rho> is returned in *mean.
PetscErrorCode DensityNoise(const ParticleSet &parts, const char *kernel, double eta, double *rms,
                            double *max, double *mean);

// What the scenes with a glass option share (-scene_ic lattice|glass, -scene_glass FILE): the
// scene's particles in the periodic unit box of dimension dim with unit total mass, either from
// the relaxed file (its box must be the unit box of that dimension; its particle count is used
// whatever n says), or relaxed here from n^dim random particles with the run's kernel and eta.
// Reports what it did on stdout.
PetscErrorCode GlassForScene(const char *scene, int dim, PetscInt n, const std::string &file,
                             const char *kernel, double eta, ParticleSet *parts);

}  // namespace sphark
