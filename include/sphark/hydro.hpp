// sphark/hydro.hpp — the SPH equations of a compressible gas as one right-hand side F(t, Y).
//
// Density by summation with the adaptive smoothing length h_a = eta (m_a / rho_a)^(1/d) and the
// grad-h terms Omega_a (Springel & Hernquist 2002, MNRAS 333, 649; Price 2012, J. Comput.
// Phys. 231, 759, §3), or by the continuity equation; momentum and energy in the conservative
// grad-h form (Price 2012, eqs. 35 and 38); artificial viscosity in the signal-velocity form
// (Monaghan 1997, J. Comput. Phys. 136, 298) with an optional Balsara (1995) switch;
// artificial conductivity (Price 2008, J. Comput. Phys. 227, 10040). Kernel support radius h.
//
// F is a pure function of Y: every call recomputes h and all auxiliaries from Y alone. The
// neighbour structure (Verlet lists with a skin, include/sphark/verlet_list.hpp) is reused
// between calls while the skin criterion allows, which changes the cost and nothing else: every
// sum runs over the particles that a fresh search would find, in the same (index) order.
#pragma once

#include <petscsys.h>

#include <cstdint>
#include <string>
#include <vector>

#include "sphark/kernel.hpp"
#include "sphark/neighbours.hpp"
#include "sphark/state_layout.hpp"
#include "sphark/verlet_list.hpp"

namespace sphark {

enum class DensityMethod { kSummation, kContinuity };
enum class EquationOfState { kIdealGas, kIsothermal };
enum class ViscositySwitch { kNone, kBalsara, kCullenDehnen };
// The artificial conductivity's coefficient (-sph_ac_switch): constant, or SPHENIX's switch.
enum class ConductionSwitch { kNone, kSphenix };
// The SPH formulation (-sph_scheme): each has its folder in src/physics/schemes/.
enum class Scheme { kClassic, kIad };

// Physics settings (the -sph_* options).
struct HydroOptions {
  Scheme scheme = Scheme::kClassic;                    // -sph_scheme classic|iad
  PetscBool av_reconstruct = PETSC_FALSE;              // -sph_av_reconstruct (iad): limited
                                                       // linear reconstruction in the viscosity
  char kernel[64] = "cubic";                           // -sph_kernel
  double eta = 0;                                      // -sph_eta; 0: SWIFT's neighbour number
                                                       // (or from -sph_neighbours)
  double neighbours = 0;                               // -sph_neighbours N_H: eta = (N_H/V_d)^(1/d)
  DensityMethod density = DensityMethod::kSummation;   // -sph_density summation|continuity
  EquationOfState eos = EquationOfState::kIdealGas;    // -sph_eos ideal|isothermal
  double gamma = 5.0 / 3.0;                            // -sph_gamma (ideal gas)
  double cs = 1;                                       // -sph_cs (isothermal sound speed)
  double av_alpha = 1;                                 // -sph_av_alpha
  double av_beta = 2;                                  // -sph_av_beta
  ViscositySwitch av_switch = ViscositySwitch::kNone;  // -sph_av_switch none|balsara|cullen-dehnen
  // The time-dependent switch (cullen-dehnen; src/physics/schemes/viscosity_switch.hpp): alpha
  // per particle in Y (StateLayout::alpha), starting at av_alpha.
  double av_alpha_max = 2;                             // -sph_av_alpha_max
  double av_alpha_min = 0;                             // -sph_av_alpha_min
  double av_decay_length = 0.25;                       // -sph_av_decay_length l: rate l c / h
  double ac_alpha = 1;                                 // -sph_ac_alpha (0: off)
  // The conduction switch (sphenix; src/physics/schemes/conduction_switch.hpp): alpha_u per
  // particle in Y (StateLayout::alpha_u), starting at ac_alpha_min; ac_alpha is then unused.
  ConductionSwitch ac_switch = ConductionSwitch::kNone;  // -sph_ac_switch none|sphenix
  double ac_beta = 0.25;                               // -sph_ac_beta: the source's coefficient
  double ac_alpha_max = 1;                             // -sph_ac_alpha_max
  double ac_alpha_min = 0;                             // -sph_ac_alpha_min
  double cfl = 0.3;                                    // -sph_cfl: dt <= cfl min h / v_sig
  double h_tol = 1e-13;                                // -sph_h_tol: relative h convergence
  PetscInt h_max_iter = 100;                           // -sph_h_max_iter
  // Physical diffusion and cooling (include/sphark/implicit_physics.hpp): the terms an IMEX
  // method treats implicitly. 0 turns a term off (and it then costs nothing).
  double conductivity = 0;     // -sph_conductivity kappa: rho de/dt = div(kappa grad e)
  double viscosity = 0;        // -sph_viscosity nu: kinematic shear viscosity
  double cooling_rate = 0;     // -sph_cooling_rate lambda: de/dt = -lambda rho sgn(w)|w|^beta
  double cooling_beta = 1;     // -sph_cooling_beta beta, w = e - e_floor
  double cooling_floor = 0;    // -sph_cooling_floor e_floor
  double diffusion_cfl = 1;    // -sph_diffusion_cfl: explicit limit dt <= C / spectral bound
  PetscBool diffusion_correction = PETSC_TRUE;  // -sph_diffusion_correction: 2nd-moment fix
  PetscBool static_medium = PETSC_FALSE;  // -sph_static: no hydrodynamic forces, r fixed
  // -sph_implicit_geometry frozen|current: the implicit part's pairs, h and rho from the last
  // explicit evaluation (frozen), or from the positions of the state it is evaluated at.
  bool implicit_geometry_current = true;
  double neighbour_skin = 0.3;                         // -sph_neighbour_skin (x h; 0: rebuild every F)
};

// Reads the -sph_* options (listed by -help) into `opts`. dim sets the default eta.
PetscErrorCode HydroOptionsFromCommandLine(HydroOptions *opts);

// SWIFT's resolution eta = 1.2348 times the kernel's support-to-smoothing-length ratio
// H / (2 sigma) (Dehnen & Aly 2012, MNRAS 425, 1068, eq. 9 and Table 1), computed from the
// kernel's profile: 2.139, 2.195, 2.254 for the cubic spline in 1, 2, 3-D.
double DefaultEta(const Kernel &kernel);

// The eta of the options for this kernel: -sph_eta if given, else from -sph_neighbours (N_H =
// V_d eta^d particles inside the support on average, V_d the unit ball's volume: Dehnen & Aly
// 2012's neighbour number), else DefaultEta.
double EtaFor(const HydroOptions &opts, const Kernel &kernel);

// Per-particle quantities computed by F besides the derivatives (for output and diagnostics).
struct HydroAuxiliaries {
  std::vector<double> h, rho, omega, pressure, sound_speed, v_sig;
};

class Hydro {
 public:
  // Fixes the physics, box, particle masses and state layout. Allocates every work array.
  // allow_few: accept fewer than 2 particles (a rank's local set in a distributed run).
  PetscErrorCode Setup(const HydroOptions &opts, const Box &box, const std::vector<double> &mass,
                       const StateLayout &layout, bool allow_few = false);

  const StateLayout &layout() const { return layout_; }
  const HydroOptions &options() const { return opts_; }
  // A new -sph_cfl after Setup (-ts_type auto's multirate choice); nothing else changes.
  void SetCfl(double cfl) { opts_.cfl = cfl; }
  const Kernel &kernel() const { return kernel_; }
  double eta() const { return eta_; }
  PetscInt size() const { return n_; }
  const std::vector<double> &mass() const { return mass_; }

  // dY/dt = F(Y) for the local state y (n * bs values), written to f. Pure in y.
  PetscErrorCode Rhs(const double *y, double *f);

  // The derivatives of the active particles only (include/sphark/rate_classes.hpp for the
  // classes; src/physics/hydro_active.cpp): rows a in active[0..k) of f are written as Rhs
  // would write them at y (to the h tolerance: the h solves start from the last h), the other
  // rows are left as they are. The h and density of every particle in a pair with an active
  // one (its list) are solved from y as well, so the result is a function of y alone. The pair
  // work is O((k + its neighbours) x neighbours), not O(N): counted in `cost` if given. The
  // skin test and the position wrap still stream over all N positions (no pair work).
  struct ActiveCost {
    PetscInt solved = 0;         // particles whose h and rho were solved (active + neighbours)
    PetscInt density_pairs = 0;  // list entries visited by their h solves
    PetscInt force_pairs = 0;    // list entries visited by the force pass of the active ones
  };
  // With -sph_av_switch cullen-dehnen, d alpha/dt of an active particle needs the acceleration
  // of every neighbour: others_in_f says that the other rows of f hold them (their last update,
  // as SWIFT's time bins have them; the caller's responsibility); without it the switch is
  // refused.
  PetscErrorCode RhsActive(const double *y, const PetscInt *active, PetscInt k, double *f,
                           ActiveCost *cost = nullptr, bool others_in_f = false);

  // The Verlet list of particle a from the last evaluation (a superset of its pair partners,
  // sorted by index), for the time-step limiter of individual steps without an O(N) pass.
  const PetscInt *list_begin(PetscInt a) const { return verlet_.begin(a); }
  const PetscInt *list_end(PetscInt a) const { return verlet_.end(a); }
  // The radius within which list(a) holds every particle at the positions of the last
  // evaluation (VerletList::Coverage with a's and the largest displacement since the build).
  double list_coverage(PetscInt a) const { return verlet_.Coverage(a, disp_[a], d_max_); }
  // Calls fn(b) for every b != a with r_ab < radius at the positions of the last evaluation: a
  // query of the lists' tree, not the lists (radius may exceed what the lists cover).
  template <class Fn>
  void ForEachWithin(PetscInt a, double radius, Fn &&fn) const {
    const double r2 = radius * radius;
    verlet_.ForEachNear(a, radius, d_max_, [&](PetscInt b) {
      if (b != a && box_.distance2(&xw_[3 * (size_t)a], &xw_[3 * (size_t)b]) < r2) fn(b);
    });
  }
  // The same for the b that wanted(b) accepts, over the nodes of the lists' tree that keep
  // accepts (a keep may refuse a node only if it holds no wanted particle: the node minima of
  // ListTreeNodeMinimum over a per-particle value tell which).
  template <class Wanted, class Keep, class Fn>
  void ForEachWithinIf(PetscInt a, double radius, Wanted &&wanted, Keep &&keep, Fn &&fn) const {
    const double r2 = radius * radius;
    verlet_.ForEachNearIf(a, radius, disp_[a], d_max_, keep, [&](PetscInt b) {
      if (b != a && wanted(b) && box_.distance2(&xw_[3 * (size_t)a], &xw_[3 * (size_t)b]) < r2) fn(b);
    });
  }
  void ListTreeNodeMinimum(const int *value, std::vector<int> *node_min) const {
    verlet_.tree().NodeMinimum(value, node_min);
  }

  // --- Distributed evaluation (src/parallel/distributed_hydro.cpp drives it) ---------------
  // The local particles [0, n) are this rank's owned particles and ghost copies of other
  // ranks' particles, in global-index order (so every list, sorted by local index, is sorted by
  // global index and the sums run in the same order as on one rank). Ghosts' h, rho, Omega and
  // switch factors are not solved here: the caller copies them from their owners between the
  // phases (ghosted_aux(), ghosted_switch()). owned (k, ascending) lists the owned particles.
  //   GhostedDensity: skin test / lists over all local particles, h and rho of the owned ones
  //                   (with the continuity equation, of all: it reads rho from y);
  //   GhostedState:   once the ghosts' h, rho, Omega are in: lists re-covered if some h
  //                   outgrew them, the equation of state of all and the switch factors of
  //                   the owned;
  //   GhostedMatrices: once the ghosts' switch factors are in, -sph_scheme iad only (nothing
  //                   otherwise): the IAD matrices C_a (and with -sph_av_reconstruct the
  //                   velocity gradients) of the owned particles, the pressure and kernel
  //                   factors of all; the caller then copies the ghosts' matrices (and
  //                   gradients) from their owners (ghosted_iad_matrices(), _gradients());
  //   GhostedForces:  once the ghosts' switch factors (and IAD matrices) are in: the derivatives of the owned
  //                   rows of f (other rows untouched), without the switches' rates;
  //   GhostedSwitches: once the ghosts' rows of f hold their owners' accelerations (read by
  //                   -sph_av_switch cullen-dehnen): d alpha/dt and d alpha_u/dt of the owned
  //                   rows (nothing without an evolving switch).
  PetscErrorCode GhostedDensity(const double *y, const PetscInt *owned, PetscInt k);
  PetscErrorCode GhostedState(const double *y, const PetscInt *owned, PetscInt k);
  PetscErrorCode GhostedMatrices(const double *y, const PetscInt *owned, PetscInt k);
  PetscErrorCode GhostedForces(const double *y, const PetscInt *owned, PetscInt k, double *f);
  PetscErrorCode GhostedSwitches(const double *y, const PetscInt *owned, PetscInt k, double *f);
  // F on an active subset with ghosts (src/physics/hydro_active_ghosts.cpp): the phases of
  // RhsActive between the ghosts' exchanges.
  //   GhostedActiveMarks:   skin test / lists at y; mark[l] = 1 for the active particles and
  //                         the members of their lists (n values), 0 for the others;
  //   GhostedActiveDensity: h and rho of the owned particles set[0..k) (marked on any rank),
  //                         each Newton solve from its last h, the list distances stored;
  //   GhostedActiveState:   once the ghosts' h, rho, Omega are in: if the lists of set (the
  //                         marked particles) no longer cover their h, new lists and *rebuilt
  //                         (the caller marks again); else the equation of state of set and the
  //                         switch factors of owned (the solved ones).
  // Then GhostedForces and GhostedSwitches over the active particles.
  PetscErrorCode GhostedActiveMarks(const double *y, const PetscInt *active, PetscInt k, int *mark);
  PetscErrorCode GhostedActiveDensity(const double *y, const PetscInt *set, PetscInt k);
  PetscErrorCode GhostedActiveState(const double *y, const PetscInt *set, PetscInt nset,
                                    const PetscInt *owned, PetscInt nowned, bool *rebuilt);
  // After GhostedState: v_sig of the owned particles without the force pass (the CFL limit
  // at a state F was not evaluated at).
  PetscErrorCode GhostedSignalVelocities(const double *y, const PetscInt *owned, PetscInt k);
  HydroAuxiliaries &ghosted_aux() { return aux_; }
  std::vector<double> &ghosted_switch() { return balsara_; }
  // 9 values per local particle (a 3 x 3 matrix); empty without IAD (gradients: without
  // -sph_av_reconstruct).
  std::vector<double> &ghosted_iad_matrices() { return iad_c_; }
  std::vector<double> &ghosted_iad_gradients() { return iad_grad_v_; }
  // Starting radii for the next list build (after a new local set): h per local particle.
  void SetSmoothingLengthGuess(const std::vector<double> &h);

  // Density, h and the other auxiliaries at y, without the force pass.
  PetscErrorCode Auxiliaries(const double *y, HydroAuxiliaries *aux);

  // The CFL limit cfl * min_a h_a / v_sig,a at y.
  PetscErrorCode CflTimeStep(const double *y, double *dt);

  // Auxiliaries of the most recent Rhs/Auxiliaries call (its y), for monitors.
  const HydroAuxiliaries &last() const { return aux_; }

  // Why the smoothing length of particle a has no solution at the last evaluation's positions
  // (coincident particles, too small an eta, a box too small for the kernel), and what to change
  // (src/physics/hydro_diagnosis.cpp).
  std::string DiagnoseSmoothingLength(PetscInt a) const;

  // Number of Rhs calls so far (statistics only; never changes a result).
  PetscInt rhs_calls() const { return rhs_calls_; }
  // Number of (re)builds of the neighbour structure so far (statistics only).
  PetscInt rebuilds() const { return verlet_.builds(); }

  // Forgets the neighbour structure kept between calls (it is rebuilt at the next call): the
  // cost of the next call changes, its result does not.
  void ResetHistory();

  // The neighbour structure of the most recent Rhs/Auxiliaries/CflTimeStep evaluation, for
  // modules that add pair terms without a second search (e.g. the implicit physics):
  // gather(a) = {b : r_ab < h_a}, scatter(a) = {b : r_ab < h_b} (a itself included in both),
  // the positions wrapped into the box (3 per particle) and the box. The two lists are built
  // on the first request after an evaluation (a run that needs none builds none), sorted by
  // index.
  const NeighbourList &gather() const;
  const NeighbourList &scatter() const;
  const std::vector<double> &wrapped_positions() const { return xw_; }
  const Box &box() const { return box_; }
  // Number of neighbour-structure evaluations so far: changes whenever the structure above does.
  PetscInt geometry_count() const { return geometry_count_; }

 private:
  PetscErrorCode DensityPass(const double *y);
  PetscErrorCode PrepareNeighbours(const double *y);
  // The particles the per-particle and force passes run over: all (no set), or a subset
  // (RhsActive): pass_set_ for the equation of state and switches, force_set_ for the forces.
  PetscInt pass_count() const { return pass_set_ ? pass_n_ : n_; }
  PetscInt pass_particle(PetscInt i) const { return pass_set_ ? pass_set_[i] : i; }
  PetscInt force_count() const { return force_set_ ? force_n_ : n_; }
  PetscInt force_particle(PetscInt i) const { return force_set_ ? force_set_[i] : i; }
  const PetscInt *pass_set_ = nullptr, *force_set_ = nullptr;
  PetscInt pass_n_ = 0, force_n_ = 0;
  std::vector<PetscInt> active_set_;        // RhsActive: active particles and their neighbours
  std::vector<PetscInt> active_stamp_;      // generation at which a particle joined the set
  PetscInt active_generation_ = 0;
  PetscErrorCode RebuildNeighbours(bool have_h);
  // Continuity density: rho_a from Y, h_a = eta (m_a / rho_a)^(1/d), no grad-h term; a failure
  // or an h beyond a's list is noted in the thread's work (thread).
  void ContinuityDensity(const double *y, PetscInt a, int thread);
  // The errors the threads noted in a density pass, as PETSc errors; *uncovered when some h
  // outgrew its list.
  PetscErrorCode DensityPassResult(bool *uncovered) const;
  void SpaceFillingOrder();
  // ParticleState = EquationOfState (P, c, the pressure and kernel factors) then SwitchFactors
  // (the Balsara factor, times alpha with the time-dependent switch), each over the pass set.
  void ParticleState(const double *y);
  void EquationOfState(const double *y);
  void SwitchFactors(const double *y);
  PetscErrorCode SignalVelocities(const double *y);
  void BuildPairLists() const;
  // The h solve of one particle (src/physics/hydro_smoothing_length.cpp) and the force pass
  // (src/physics/hydro_forces.cpp) for this dimension and kernel, the profile a compile-time
  // template parameter (src/kernels/kernel_fixed.hpp); Setup binds them once.
  void BindSmoothingLength();
  void BindForcePass();
  template <int D, class Profile>
  PetscErrorCode SolveSmoothingLengthT(PetscInt a, int thread, double h_guess);
  // The schemes' force passes (src/physics/schemes/<scheme>/), one bound by BindForcePass.
  void BindClassic();
  template <int D, class Profile>
  void ClassicForcePassT(const double *y, double *f);
  // The IAD scheme (src/physics/schemes/iad/): the per-particle matrices before its force pass.
  void BindIad();
  void BindIadMatrix();
  template <int D, class Profile>
  PetscErrorCode IadMatrixPassT(const double *y);
  template <int D, class Profile>
  void IadForcePassT(const double *y, double *f);
  template <int D, class Profile>
  void BalsaraT(const double *y);
  // d alpha / dt of the time-dependent switch, after the force pass (it needs the
  // accelerations): src/physics/hydro_switch.cpp.
  void BindViscositySwitch();
  template <int D, class Profile>
  void ViscositySwitchT(const double *y, double *f);
  // d alpha_u / dt of the conductivity switch, after the force pass (it needs v_sig):
  // src/physics/hydro_conduction_switch.cpp.
  void BindConductionSwitch();
  template <int D, class Profile>
  void ConductionSwitchT(const double *y, double *f);
  void ListCandidates(PetscInt a, int thread, double radius);
  // |x_a - x_b| for the entries b of a's Verlet list: the ones the density pass computed
  // (list_r_, while it describes the current positions and lists), else computed into the
  // thread's scratch. The same bits either way.
  // (src/physics/hydro_work.hpp)
  template <int D>
  const double *ListR(PetscInt a, int thread);

  HydroOptions opts_;
  Box box_;
  StateLayout layout_;
  Kernel kernel_;
  PetscErrorCode (Hydro::*solve_)(PetscInt, int, double) = nullptr;
  void (Hydro::*force_)(const double *, double *) = nullptr;
  PetscErrorCode (Hydro::*prepare_)(const double *) = nullptr;  // the scheme's pass before force_
  void (Hydro::*balsara_pass_)(const double *) = nullptr;
  void (Hydro::*switch_pass_)(const double *, double *) = nullptr;
  void (Hydro::*conduction_switch_pass_)(const double *, double *) = nullptr;
  double eta_ = 0;
  double eta_d_ = 0;         // eta^d
  bool smooth_edge_ = false; // kernel C^1 at q = 1: the h solve may stop one step earlier
  double uniform_mass_ = 0;  // every particle's mass when all are equal (> 0), else 0
  PetscInt n_ = 0;
  PetscInt guess_k_ = 0;   // neighbours of the k-NN initial guess for h
  PetscInt rhs_calls_ = 0;
  PetscInt geometry_count_ = 0;
  std::vector<double> mass_;

  // The neighbour structure, kept between calls (see DensityPass).
  VerletList verlet_;
  bool h_valid_ = false;                    // aux_.h holds the h of the last call
  std::vector<double> radius_;              // list radii of a rebuild
  double skin_ = 0.2;                       // the skin of the current lists (x h)
  double step_move_ = 0;                    // largest move per call since the build, x h (skin choice)
  PetscInt calls_since_build_ = 0;

  // Work arrays, overwritten by every call.
  std::vector<double> xw_;                  // wrapped positions, 3 per particle
  std::vector<double> xraw_;                // the same unwrapped (Y's), for the skin test
  std::vector<double> disp_;                // displacement since the build, per particle
  double d_max_ = 0;                        // the largest
  HydroAuxiliaries aux_;
  std::vector<double> pfac_;                // P_a / (Omega_a rho_a^2)
  std::vector<double> balsara_;             // Balsara factor per particle (1 without switch);
                                            // alpha_a times it with the cullen-dehnen switch
  std::vector<double> ac_coef_;             // alpha_u per particle (-sph_ac_switch sphenix only)
  std::vector<double> energy_;              // specific internal energy used by F
  std::vector<double> inv_h_, dwscale_;     // 1/h_a and sigma / h_a^(d+1) (dW/dr = dwscale f')
  // -sph_scheme iad only (empty otherwise): C_a = tau_a^-1 and (with -sph_av_reconstruct) the
  // velocity gradient, 9 per particle; P_a / rho_a^2; sigma / h_a^d.
  std::vector<double> iad_c_, iad_grad_v_, iad_pfac_, iad_wscale_;
  mutable NeighbourList gather_;            // b with r_ab < h_a (a itself included), on request
  mutable NeighbourList scatter_;           // b with r_ab < h_b (transpose of gather_)
  mutable bool pair_lists_valid_ = false;
  std::vector<PetscInt> order_;             // particles along a space-filling curve
  std::vector<std::uint64_t> keys_;         // their Morton keys
  std::vector<double> rhs_state_;           // the Y of the last Rhs call (for CflTimeStep)
  bool rhs_state_valid_ = false;            // work arrays still describe rhs_state_
  bool aux_state_valid_ = false;            // aux_ (h, rho, Omega, P, c) is that of rhs_state_
  // The list distances of the last full density pass, entry by entry of the Verlet lists: the
  // passes after it read them instead of computing them again (list_r_valid_ while the
  // positions and lists are the pass's). store_list_r_: the h solve writes them there.
  UninitVector<double> list_r_;           // (written before read: no zero fill)
  bool list_r_valid_ = false, store_list_r_ = false;
  struct alignas(64) ThreadWork {  // one cache line apart: threads write their own only
    std::vector<PetscInt> cand;             // candidates of one particle from the tree
    std::vector<double> cand_r;             // their distances
    std::vector<double> list_r;             // distances to the particles of one Verlet list
    std::vector<double> work_r, work_m;     // distances and masses of those inside the work radius
    std::vector<double> term_f, term_d;     // their density-sum terms
    std::vector<PetscInt> pair_b;           // the force pass: one particle's pairs ...
    std::vector<double> pair_dx, pair_r;    // ... their separations (3 each) and distances
    std::vector<PetscInt> knn_index;        // k-NN buffers of a rebuild's radius estimate
    std::vector<double> knn_r2, scratch;
    bool uncovered = false;                 // some h outgrew its Verlet list
    int failed = 0;                         // h did not converge for some particle
    PetscInt failed_particle = -1;
  };
  std::vector<ThreadWork> work_;
  std::vector<PetscInt> ghosted_order_;     // GhostedDensity: owned particles along the curve
  bool ghosted_uncovered_ = false;          // GhostedDensity: some owned h outgrew its list
  // GhostedDensity stored the list distances of the owned particles in list_r_ (the passes
  // over them read them while the lists stand; a rebuild or a new density pass forgets them).
  bool ghosted_list_r_ = false;
  // While alive, the per-particle and force passes run over the owned particles (pass_set_,
  // force_set_) and read the list distances GhostedDensity stored, if it did.
  struct OwnedPasses {
    Hydro *hydro;
    OwnedPasses(Hydro *h, const PetscInt *owned, PetscInt k) : hydro(h) {
      h->pass_set_ = h->force_set_ = owned;
      h->pass_n_ = h->force_n_ = k;
      h->list_r_valid_ = h->ghosted_list_r_;
    }
    ~OwnedPasses() {
      hydro->pass_set_ = hydro->force_set_ = nullptr;
      hydro->list_r_valid_ = false;
    }
    OwnedPasses(const OwnedPasses &) = delete;
    OwnedPasses &operator=(const OwnedPasses &) = delete;
  };
};

}  // namespace sphark
