// The -sph_* options of the hydrodynamics (listed by -help under "SPH hydrodynamics").
#include <cmath>
#include <string>
#include <utility>

#include "sphark/hydro.hpp"

namespace sphark {

PetscErrorCode HydroOptionsFromCommandLine(HydroOptions *o) {
  PetscFunctionBeginUser;
  const char *const density_names[] = {"summation", "continuity"};
  const char *const eos_names[] = {"ideal", "isothermal"};
  const char *const switch_names[] = {"none", "balsara", "cullen-dehnen"};
  const char *const scheme_names[] = {"classic", "iad"};
  PetscInt scheme = (PetscInt)o->scheme;
  PetscInt density = (PetscInt)o->density, eos = (PetscInt)o->eos, sw = (PetscInt)o->av_switch;
  const char *const ac_switch_names[] = {"none", "sphenix"};
  PetscInt ac_sw = (PetscInt)o->ac_switch;
  const std::string kernel_help = "Smoothing kernel (" + Kernel::NamesJoined() + ")";
  PetscOptionsBegin(PETSC_COMM_WORLD, nullptr, "SPH hydrodynamics", "sph");
  PetscCall(PetscOptionsEList("-sph_scheme", "SPH formulation: classic (grad-h SPH, Price 2012) or iad (integral-approach gradients, linearly exact, Garcia-Senz et al. 2012 / Rosswog 2015 / MAGMA2 2020; momentum and energy still conserved exactly)", "", scheme_names, 2, scheme_names[scheme], &scheme, nullptr));
  PetscCall(PetscOptionsBool("-sph_av_reconstruct", "iad: the viscosity acts on the velocities linearly reconstructed to the pair's midpoint with a van Leer slope limiter (Frontiere et al. 2017; Rosswog 2020): none in a linear flow", "", o->av_reconstruct, &o->av_reconstruct, nullptr));
  PetscCall(PetscOptionsString("-sph_kernel", kernel_help.c_str(), "", o->kernel, o->kernel, sizeof(o->kernel), nullptr));
  PetscCall(PetscOptionsReal("-sph_eta", "h = eta (m/rho)^(1/d), support radius; 0: from -sph_neighbours, else 1.2348 x the kernel's H/h (SWIFT's neighbour number)", "", o->eta, &o->eta, nullptr));
  PetscCall(PetscOptionsReal("-sph_neighbours", "Mean neighbour number N_H inside the support (Dehnen & Aly 2012): eta = (N_H / V_d)^(1/d) unless -sph_eta is given; 0: off", "", o->neighbours, &o->neighbours, nullptr));
  PetscCall(PetscOptionsEList("-sph_density", "Density: summation (with grad-h terms) or continuity equation", "", density_names, 2, density_names[density], &density, nullptr));
  PetscCall(PetscOptionsEList("-sph_eos", "Equation of state", "", eos_names, 2, eos_names[eos], &eos, nullptr));
  PetscCall(PetscOptionsReal("-sph_gamma", "Adiabatic index of the ideal gas", "", o->gamma, &o->gamma, nullptr));
  PetscCall(PetscOptionsReal("-sph_cs", "Sound speed of the isothermal gas", "", o->cs, &o->cs, nullptr));
  PetscCall(PetscOptionsReal("-sph_av_alpha", "Artificial viscosity alpha (Monaghan 1997 signal-velocity form)", "", o->av_alpha, &o->av_alpha, nullptr));
  PetscCall(PetscOptionsReal("-sph_av_beta", "Artificial viscosity beta in v_sig = c_a + c_b - beta w_ab", "", o->av_beta, &o->av_beta, nullptr));
  PetscCall(PetscOptionsEList("-sph_av_switch", "Viscosity switch: none, balsara, or cullen-dehnen (alpha per particle in Y, Cullen & Dehnen 2010 shock indicator with SPHENIX's decay, times the Balsara factor; -sph_av_alpha is then alpha at t = 0)", "", switch_names, 3, switch_names[sw], &sw, nullptr));
  PetscCall(PetscOptionsReal("-sph_av_alpha_max", "cullen-dehnen: the largest viscosity alpha", "", o->av_alpha_max, &o->av_alpha_max, nullptr));
  PetscCall(PetscOptionsReal("-sph_av_alpha_min", "cullen-dehnen: the smallest viscosity alpha (its value in smooth flow)", "", o->av_alpha_min, &o->av_alpha_min, nullptr));
  PetscCall(PetscOptionsReal("-sph_av_decay_length", "cullen-dehnen: alpha decays at the rate l c / h (h the support radius)", "", o->av_decay_length, &o->av_decay_length, nullptr));
  PetscCall(PetscOptionsReal("-sph_ac_alpha", "Artificial conductivity alpha_u (Price 2008); 0 turns it off", "", o->ac_alpha, &o->ac_alpha, nullptr));
  PetscCall(PetscOptionsEList("-sph_ac_switch", "Conductivity switch: none (constant -sph_ac_alpha) or sphenix (alpha_u per particle in Y, raised by the Laplacian of e and decaying at v_sig / h, limited where the viscosity acts: Price 2008, Borrow et al. 2022; starts at -sph_ac_alpha_min)", "", ac_switch_names, 2, ac_switch_names[ac_sw], &ac_sw, nullptr));
  PetscCall(PetscOptionsReal("-sph_ac_beta", "sphenix: the coefficient of the source beta h Laplacian(e) / sqrt(e)", "", o->ac_beta, &o->ac_beta, nullptr));
  PetscCall(PetscOptionsReal("-sph_ac_alpha_max", "sphenix: the largest conductivity alpha_u", "", o->ac_alpha_max, &o->ac_alpha_max, nullptr));
  PetscCall(PetscOptionsReal("-sph_ac_alpha_min", "sphenix: the smallest conductivity alpha_u (its value at t = 0 and in smooth flow)", "", o->ac_alpha_min, &o->ac_alpha_min, nullptr));
  PetscCall(PetscOptionsReal("-sph_cfl", "CFL number C: dt <= C min_a h_a / v_sig,a (h the support radius)", "", o->cfl, &o->cfl, nullptr));
  PetscCall(PetscOptionsReal("-sph_h_tol", "Relative tolerance of the smoothing-length solve", "", o->h_tol, &o->h_tol, nullptr));
  PetscCall(PetscOptionsInt("-sph_h_max_iter", "Iterations allowed for the smoothing-length solve", "", o->h_max_iter, &o->h_max_iter, nullptr));
  PetscCall(PetscOptionsReal("-sph_conductivity", "Heat conduction kappa, rho de/dt = div(kappa grad e) (Cleary & Monaghan 1999); 0: off", "", o->conductivity, &o->conductivity, nullptr));
  PetscCall(PetscOptionsReal("-sph_viscosity", "Kinematic shear viscosity nu (Morris, Fox & Zhu 1997), with its heating; 0: off", "", o->viscosity, &o->viscosity, nullptr));
  PetscCall(PetscOptionsReal("-sph_cooling_rate", "Cooling lambda: de/dt = -lambda rho sgn(w)|w|^beta, w = e - e_floor; 0: off", "", o->cooling_rate, &o->cooling_rate, nullptr));
  PetscCall(PetscOptionsReal("-sph_cooling_beta", "Cooling exponent beta (1: linear relaxation to the floor)", "", o->cooling_beta, &o->cooling_beta, nullptr));
  PetscCall(PetscOptionsReal("-sph_cooling_floor", "Floor e_floor of the specific internal energy the gas cools (or heats) to", "", o->cooling_floor, &o->cooling_floor, nullptr));
  PetscCall(PetscOptionsReal("-sph_diffusion_cfl", "Explicit treatment only: dt <= C / (Gershgorin bound of the diffusion/cooling Jacobian)", "", o->diffusion_cfl, &o->diffusion_cfl, nullptr));
  PetscCall(PetscOptionsBool("-sph_diffusion_correction", "Divide the conduction/viscosity pair terms by the mean discrete second moment (removes the lattice-sum bias)", "", o->diffusion_correction, &o->diffusion_correction, nullptr));
  {
    const char *const geometry_names[] = {"frozen", "current"};
    PetscInt geometry = o->implicit_geometry_current ? 1 : 0;
    PetscCall(PetscOptionsEList("-sph_implicit_geometry", "Implicit physics' pairs, h, rho: from the last explicit evaluation (frozen) or from the evaluated state's positions (current: pure in Y, a density pass per new positions)", "", geometry_names, 2, geometry_names[geometry], &geometry, nullptr));
    o->implicit_geometry_current = geometry == 1;
  }
  PetscCall(PetscOptionsBool("-sph_static", "Static medium: no hydrodynamic forces, particles fixed (only diffusion and cooling act)", "", o->static_medium, &o->static_medium, nullptr));
  PetscCall(PetscOptionsReal("-sph_neighbour_skin", "Verlet-list skin as a fraction of h: lists of radius (1 + skin) h are reused until a particle may have moved into them (0: rebuild at every evaluation)", "", o->neighbour_skin, &o->neighbour_skin, nullptr));
  PetscOptionsEnd();
  o->scheme = (Scheme)scheme;
  o->density = (DensityMethod)density;
  o->eos = (EquationOfState)eos;
  o->av_switch = (ViscositySwitch)sw;
  o->ac_switch = (ConductionSwitch)ac_sw;

  Kernel probe;
  PetscCall(Kernel::Create(o->kernel, 1, &probe));
  const std::pair<const char *, double> reals[] = {
      {"-sph_eta", o->eta}, {"-sph_neighbours", o->neighbours}, {"-sph_gamma", o->gamma}, {"-sph_cs", o->cs},
      {"-sph_av_alpha", o->av_alpha}, {"-sph_av_beta", o->av_beta},
      {"-sph_av_alpha_max", o->av_alpha_max}, {"-sph_av_alpha_min", o->av_alpha_min},
      {"-sph_av_decay_length", o->av_decay_length}, {"-sph_ac_alpha", o->ac_alpha},
      {"-sph_ac_beta", o->ac_beta}, {"-sph_ac_alpha_max", o->ac_alpha_max},
      {"-sph_ac_alpha_min", o->ac_alpha_min},
      {"-sph_cfl", o->cfl}, {"-sph_h_tol", o->h_tol}, {"-sph_conductivity", o->conductivity},
      {"-sph_viscosity", o->viscosity}, {"-sph_cooling_rate", o->cooling_rate},
      {"-sph_cooling_beta", o->cooling_beta}, {"-sph_cooling_floor", o->cooling_floor},
      {"-sph_diffusion_cfl", o->diffusion_cfl}, {"-sph_neighbour_skin", o->neighbour_skin}};
  for (const auto &[name, value] : reals)
    PetscCheck(std::isfinite(value), PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
               "%s %g: give a finite number", name, value);
  PetscCheck(o->gamma > 1, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-sph_gamma %g: the adiabatic index must be greater than 1", o->gamma);
  PetscCheck(o->cs > 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-sph_cs %g: the isothermal sound speed must be positive", o->cs);
  PetscCheck(o->eta >= 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-sph_eta %g must be positive (or 0 for the default)", o->eta);
  PetscCheck(o->neighbours >= 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-sph_neighbours %g must be positive (or 0: off)", o->neighbours);
  PetscCheck(!o->av_reconstruct || o->scheme == Scheme::kIad, PETSC_COMM_WORLD, PETSC_ERR_ARG_INCOMP,
             "-sph_av_reconstruct needs the linearly exact gradients of -sph_scheme iad");
  PetscCheck(o->av_alpha >= 0 && o->av_beta >= 0 && o->ac_alpha >= 0, PETSC_COMM_WORLD,
             PETSC_ERR_ARG_OUTOFRANGE, "-sph_av_alpha, -sph_av_beta and -sph_ac_alpha must be >= 0");
  PetscCheck(o->av_alpha_min >= 0 && o->av_alpha_min <= o->av_alpha_max, PETSC_COMM_WORLD,
             PETSC_ERR_ARG_OUTOFRANGE,
             "-sph_av_alpha_min %g and -sph_av_alpha_max %g: need 0 <= min <= max", o->av_alpha_min,
             o->av_alpha_max);
  PetscCheck(o->ac_beta >= 0 && o->ac_alpha_min >= 0 && o->ac_alpha_min <= o->ac_alpha_max,
             PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-sph_ac_beta %g, -sph_ac_alpha_min %g, -sph_ac_alpha_max %g: need beta >= 0 and "
             "0 <= min <= max", o->ac_beta, o->ac_alpha_min, o->ac_alpha_max);
  PetscCheck(o->ac_switch == ConductionSwitch::kNone || o->eos == EquationOfState::kIdealGas,
             PETSC_COMM_WORLD, PETSC_ERR_ARG_INCOMP,
             "-sph_ac_switch sphenix acts on the internal energy: it needs -sph_eos ideal");
  PetscCheck(o->av_decay_length > 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-sph_av_decay_length %g must be positive", o->av_decay_length);
  PetscCheck(o->cfl > 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-sph_cfl %g must be positive", o->cfl);
  PetscCheck(o->h_tol > 0 && o->h_tol < 1e-2, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-sph_h_tol %g must be in (0, 1e-2)", o->h_tol);
  PetscCheck(o->conductivity >= 0 && o->viscosity >= 0 && o->cooling_rate >= 0, PETSC_COMM_WORLD,
             PETSC_ERR_ARG_OUTOFRANGE,
             "-sph_conductivity %g, -sph_viscosity %g and -sph_cooling_rate %g must be >= 0",
             o->conductivity, o->viscosity, o->cooling_rate);
  PetscCheck(o->cooling_beta >= 1, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-sph_cooling_beta %g must be >= 1 (below 1 the rate's derivative is infinite at the "
             "floor, which no Newton solve can use)", o->cooling_beta);
  PetscCheck(o->cooling_floor >= 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-sph_cooling_floor %g must be >= 0", o->cooling_floor);
  PetscCheck(o->diffusion_cfl > 0, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-sph_diffusion_cfl %g must be positive", o->diffusion_cfl);
  PetscCheck(!((o->conductivity > 0 || o->cooling_rate > 0) && o->eos != EquationOfState::kIdealGas),
             PETSC_COMM_WORLD, PETSC_ERR_ARG_INCOMP,
             "-sph_conductivity and -sph_cooling_rate act on the internal energy: they need "
             "-sph_eos ideal");
  PetscCheck(o->neighbour_skin >= 0 && o->neighbour_skin <= 2, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-sph_neighbour_skin %g must be in [0, 2] (a fraction of h)", o->neighbour_skin);
  PetscCheck(o->h_max_iter >= 1, PETSC_COMM_WORLD, PETSC_ERR_ARG_OUTOFRANGE,
             "-sph_h_max_iter must be at least 1");
  PetscFunctionReturn(0);
}

}  // namespace sphark
